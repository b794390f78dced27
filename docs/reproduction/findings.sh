#!/usr/bin/env bash
# Re-states the paper's two findings with refined, confirmed models (docs/reproduction.md,
# "The paper's findings with a converged, confirmed model"). Writes everything into OUT:
# the refined scenarios, the refinement rounds, the fault part of P(Collision) within the last
# K steps, the trees at the paper's depths and the Monte Carlo figures of the continuous model.
#
#   docs/reproduction/findings.sh OUT [CCMT]
#
# CCMT defaults to target/release/ccmt. One to two hours on a 2-core machine, most of it in
# the time-gap refinements, the Monte Carlo runs and the confirmations.
set -euo pipefail
out=${1:?usage: findings.sh OUT [CCMT]}
here=$(cd "$(dirname "$0")/../.." && pwd)
ccmt=${2:-$here/target/release/ccmt}
mkdir -p "$out"
cd "$out"

# The six designs: the paper's two contingency designs with fixed clearances, with time-gap
# clearances, and with a later-braking follower (gap gain 0.4 and 0.6 /s instead of 0.2 /s).
cp "$here"/scenarios/paper-{baseline,modified}{,-timegap}.toml .
for gain in 0.4 0.6; do
  for s in paper-baseline paper-modified; do
    sed "s/^follow_gap_gain = 0.2 /follow_gap_gain = $gain /" "$s.toml" > "$s-gain$gain.toml"
    grep -q "^follow_gap_gain = $gain " "$s-gain$gain.toml"
  done
done

designs=(paper-baseline paper-modified paper-baseline-timegap paper-modified-timegap
  paper-baseline-gain0.4 paper-modified-gain0.4 paper-baseline-gain0.6 paper-modified-gain0.6)

for s in "${designs[@]}"; do
  # Refinement, at most nine rounds of splitting (exit 1 when the budget stops it: the
  # time-gap designs; the last round's scenario is written then too).
  "$ccmt" refine "$s.toml" -o "$s-refined.toml" -q --max-rounds 10 --max-seconds 3600 \
    > "$s-refine.txt" || true
  # The continuous model: P(Collision within 60 s) by biased Monte Carlo.
  "$ccmt" simulate "$s.toml" --runs 20000 --bias 1e4 --horizon 60 -q > "$s-montecarlo.txt"
  # The fault part of P(Collision within 60 s) entering within the last K steps (exact, from
  # the backward products; ε = 1 keeps the trees empty and cheap).
  for k in 2 3 6 9 12 15 20; do
    "$ccmt" run "$s-refined.toml" --depth "$k" --truncation 1 --format json --top 0 \
      --no-importance -q -o "$s-refined-k$k.json"
  done
done

# The paper's trees (depth 2 as in the 1.3 s design, 3 as in the 2 s design, ε = 1e-8) on the
# paper's cells and on the refined ones, fault-event sequences only, confirmed by simulation.
for s in "${designs[@]}"; do
  for cells in "" -refined; do
    for k in 2 3; do
      "$ccmt" run "$s$cells.toml" --depth "$k" --truncation 1e-8 --with-events --confirm 2000 \
        --format json --top 0 --no-importance -q -o "$s$cells-tree$k.json"
    done
  done
done
# A depth at which the later-braking follower's fault sequences appear.
for s in paper-baseline-gain0.4 paper-modified-gain0.4 paper-baseline-gain0.6 paper-modified-gain0.6; do
  "$ccmt" run "$s-refined.toml" --depth 6 --truncation 1e-8 --with-events --confirm 2000 \
    --format json --top 0 --no-importance -q -o "$s-refined-tree6.json"
done
echo "wrote $out"
