#!/usr/bin/env bash
# Writes every report of every shipped scenario (check, map, run in all four formats, forward
# in three, the three model exports, a short Monte Carlo) into a folder, with the wall-clock
# figures blanked, so that two builds of ccmt can be compared byte for byte:
#   scripts/reports-snapshot.sh BIN OUTDIR   (then: diff -r OLD NEW)
set -euo pipefail
bin=$(realpath "$1")
out=$2
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
cd "$root"
# Wall-clock figures and thread counts differ from run to run; nothing else may.
blank() { sed -E -e 's/("(seconds|samples_per_second|threads)": ?)[0-9.e+-]+/\1_/g' \
                 -e 's/^(Seconds|Samples per second|Threads) +.*/\1 _/' \
                 -e 's/, [0-9.]+ s( \(|$)/, _ s\1/'; }
cache=$(mktemp -d)
trap 'rm -rf "$cache"' EXIT
for s in paper-baseline paper-modified holdup-tank drift-analytic agv-refined; do
  f=scenarios/$s.toml
  c=(--cache-dir "$cache" --quiet)
  "$bin" check "$f" > "$out/$s.check.txt"
  "$bin" "${c[@]}" map "$f" | blank > "$out/$s.map.txt"
  "$bin" "${c[@]}" map "$f" --format json | blank > "$out/$s.map.json"
  for fmt in text json csv dot; do
    "$bin" "${c[@]}" run "$f" --format "$fmt" | blank > "$out/$s.run.$fmt" || echo "$s run $fmt: exit $?" >> "$out/exits"
  done
  steps=90; [ "$s" = holdup-tank ] && steps=600
  for fmt in text json csv; do
    "$bin" "${c[@]}" forward "$f" --steps "$steps" --every 10 --format "$fmt" | blank > "$out/$s.forward.$fmt"
  done
  "$bin" "${c[@]}" export "$f" --format umb --output "$out/$s.umb"
  "$bin" "${c[@]}" export "$f" --format drn --output "$out/$s.drn"
  "$bin" "${c[@]}" export "$f" --format prism --output "$out/$s.prism"
done
"$bin" simulate scenarios/holdup-tank.toml --runs 2000 --seed 7 --format json | blank > "$out/holdup-tank.simulate.json"
"$bin" simulate scenarios/paper-baseline.toml --runs 200 --seed 7 --bias 1e4 | blank > "$out/paper-baseline.simulate.txt"
echo "wrote $(ls "$out" | wc -l) files to $out"
