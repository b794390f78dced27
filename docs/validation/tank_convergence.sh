#!/usr/bin/env bash
# The convergence study of the holdup tank's chain: P(dry-out), P(overflow), P(either) by
# 100, 200, ..., 1000 h from `ccmt forward` for each (level cells, dt in hours, points per
# cell) given on the command line, e.g.
#   docs/validation/tank_convergence.sh 60:1/6:8 120:1/12:8 120:1/6:8 60:1/12:8
# Prints one CSV row per combination and time: cells,dt,points,t,dry-out,overflow,either.
# Needs a release build (cargo build --release) and jq; CCMT overrides the binary.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
ccmt=${CCMT:-$here/target/release/ccmt}
base=$here/scenarios/holdup-tank.toml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "cells,dt,points,t,dry-out,overflow,either"
for combo in "$@"; do
  IFS=: read -r cells dt points <<<"$combo"
  file=$tmp/tank.toml
  sed -e "s|^dt = .*|dt = \"$dt\"|" \
      -e "s|^cells = [0-9]*|cells = $cells|" \
      -e "s|^points = .*|points = { level = $points }|" "$base" >"$file"
  steps=$(python3 -c "from fractions import Fraction as F; print(int(1000 / F('$dt')))")
  every=$(python3 -c "from fractions import Fraction as F; print(int(100 / F('$dt')))")
  "$ccmt" --quiet forward "$file" --steps "$steps" --format json |
    jq -r --arg c "$cells" --arg d "$dt" --arg p "$points" --argjson e "$every" \
      '.steps[] | select(.k > 0 and .k % $e == 0) |
       [$c, $d, $p, (.time | round), .top_events["dry-out"], .top_events.overflow, .top_events.either] | @csv' |
    tr -d '"'
done
