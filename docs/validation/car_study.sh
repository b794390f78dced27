#!/usr/bin/env bash
# The car against biased Monte Carlo: for each start cell of the paper's partition (u, x
# indices, 1-based) and each refinement r (u and x cells r times finer, 16 x 16 points per
# cell as committed), P(Collision within K steps) from `ccmt forward`, started uniformly over
# the fine cells that tile the coarse one; and from `ccmt simulate` started uniformly in the
# coarse cell, with failure bias F. E.g.
#   docs/validation/car_study.sh "4:100 4:115 3:120 4:122" "1 2 4" 30 20000 1e4
# Prints CSV: design,start,r,chain,mc,mc_low,mc_high,mc_hits. Needs a release build and jq.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
ccmt=${CCMT:-$here/target/release/ccmt}
starts=$1 refinements=$2 steps=$3 runs=$4 bias=$5
designs=${DESIGNS:-paper-baseline}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "design,start,r,chain,mc,mc_low,mc_high,mc_hits"
for design in $designs; do
  base=$here/scenarios/$design.toml
  horizon=$(python3 -c "print($steps * 2 / 3)")
  for start in $starts; do
    IFS=: read -r ju jx <<<"$start"
    cell="[$ju 1 1 $jx 1 1 1]"
    mc=$("$ccmt" --quiet simulate "$base" --runs "$runs" --seed 1 --bias "$bias" \
        --horizon "$horizon" --start-cell "$cell" --every "$steps" --format json |
      jq -r '.times[-1].top_events.Collision | [.estimate, .low, .high, .hits] | @csv')
    for r in $refinements; do
      file=$tmp/car.toml
      # u is the first [[variables]] table, x the fourth: their `cells = ` lines in order.
      awk -v r="$r" '
        /^cells = / { n++; if (n == 1) { print "cells = " 5 * r; next } if (n == 4) { print "cells = " 150 * r; next } }
        /^\[initial\]/ { skip = 1; next }
        skip && /^\[/ { skip = 0 }
        skip { next }
        { print }' "$base" >"$file"
      total=$((r * r))
      for du in $(seq 1 "$r"); do
        for dx in $(seq 1 "$r"); do
          printf '\n[[initial]]\ncell = [%d, 1, 1, %d, 1, 1]\ncomponents = { brake = "Normal" }\nprobability = "1/%d"\n' \
            $(((ju - 1) * r + du)) $(((jx - 1) * r + dx)) "$total" >>"$file"
        done
      done
      chain=$("$ccmt" --quiet forward "$file" --steps "$steps" --format json | jq -r '.steps[-1].top_event')
      echo "$design,\"$cell\",$r,$chain,$mc"
    done
  done
done
