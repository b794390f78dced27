#!/usr/bin/env bash
# What splitting a map build into shards costs, on one machine: the single build, then for each
# N the N shards run one after the other (`ccmt map --shard I/N`) and `ccmt merge`, REPEATS
# times; medians of the wall-clock seconds of whole processes (start-up, scenario, simulation,
# writing), for docs/scaling.md:
#   scripts/shard-bench.sh BIN SCENARIO [REPEATS=5] [SHARDS="1 2 4 8"] [THREADS=2]
# Columns: N; the single build; the sum of the N shards (the work a cluster does); the slowest
# shard (the wall clock of the array when every task runs at once, queueing aside); the merge;
# the shard files together and the largest; the cache entry the merge wrote.
set -euo pipefail
bin=$(realpath "$1")
scenario=$2
repeats=${3:-5}
shards=${4:-1 2 4 8}
threads=${5:-2}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.3f", b - a }'; }
median() { sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else printf "%.3f\n", (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

for ((r = 0; r < repeats; r++)); do
  t=$(now)
  "$bin" --quiet --no-cache --threads "$threads" map "$scenario" >/dev/null
  echo "$(since "$t")" >>"$tmp/single"
  echo >&2 "repeat $((r + 1)): single build $(tail -n 1 "$tmp/single") s"
  for n in $shards; do
    dir=$tmp/shards-$n
    rm -rf "$dir" "$tmp/cache"
    sum=0 max=0
    for ((i = 0; i < n; i++)); do
      t=$(now)
      "$bin" --quiet --threads "$threads" map "$scenario" --shard "$i/$n" -o "$dir" >/dev/null
      s=$(since "$t")
      sum=$(awk -v a="$sum" -v b="$s" 'BEGIN { print a + b }')
      max=$(awk -v a="$max" -v b="$s" 'BEGIN { print (b > a) ? b : a }')
    done
    t=$(now)
    "$bin" --quiet --cache-dir "$tmp/cache" merge "$dir" >/dev/null
    merge=$(since "$t")
    echo "$sum" >>"$tmp/sum-$n"
    echo "$max" >>"$tmp/max-$n"
    echo "$merge" >>"$tmp/merge-$n"
    du -cb "$dir"/*.ccmtshard | tail -n 1 | cut -f 1 >"$tmp/bytes-$n"
    du -b "$dir"/*.ccmtshard | cut -f 1 | sort -n | tail -n 1 >"$tmp/largest-$n"
    du -b "$tmp"/cache/*.map | cut -f 1 >"$tmp/entry-$n"
    echo >&2 "repeat $((r + 1)): $n shards: sum $sum s, slowest $max s, merge $merge s"
  done
done
echo "| N | single build (s) | N shards, sum (s) | slowest shard (s) | merge (s) | shard files | largest shard | cache entry |"
echo "|---:|---:|---:|---:|---:|---:|---:|---:|"
single=$(median <"$tmp/single")
for n in $shards; do
  echo "| $n | $single | $(median <"$tmp/sum-$n") | $(median <"$tmp/max-$n") | $(median <"$tmp/merge-$n") | $(cat "$tmp/bytes-$n") B | $(cat "$tmp/largest-$n") B | $(cat "$tmp/entry-$n") B |"
done
