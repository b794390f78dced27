#!/usr/bin/env bash
# The explorer end to end: the real binary under a private tmux server, driven as a person
# at a keyboard (the project's driver, tests/e2e/drive.sh). Usage: tui.sh PATH-TO-CCMT
set -u
bin=$1
root=$(cd "$(dirname "$0")/../.." && pwd)
. "$root/tests/e2e/drive.sh"

status_file=$(mktemp)
# A cache of the test's own, so that the first start builds its map.
export XDG_CACHE_HOME=$(mktemp -d)
# tmux 3.3 sometimes marks a pane dead without its exit status; a wrapper shell writes the
# status to a file instead, and the test waits for that. The shell then lingers, so that the
# terminal's state after ccmt (alternate screen, cursor) can be read from a live pane.
fresh() { # a new session: the last one stays (dead) for its screen
  drive_tmux kill-session -t "$drive_target" 2>/dev/null
  rm -f "$status_file"
}
start() { # start ARGS...: ccmt ARGS in a 120x40 terminal
  fresh
  drive_start 120 40 sh -c '"$0" "$@"; echo $? > "$CCMT_STATUS_FILE"; sleep 30' "$bin" "$@"
}
exit_status() { # exit_status SECONDS: prints the status once ccmt has exited
  local deadline=$(( $(drive_now) + $1 ))
  until [ -s "$status_file" ]; do
    (( $(drive_now) < deadline )) || drive_fail "ccmt still running after $1 s"
    sleep 0.1
  done
  cat "$status_file"
}
export CCMT_STATUS_FILE=$status_file

echo "1. no argument: the embedded paper baseline, built and run at start"
start
drive_wait 'Collision \(Top Event\)' 60
drive_wait 'results current' 60
drive_wait 'Sequence tree · 129 nodes · K=2 ε=1e-8'

echo "2. open a node and read its ranges and brake state"
# Ranked by path probability, the second depth-1 node, [4 1 1 125 1 1 2], then its first child.
drive_keys s
drive_wait 'ranked by path'
drive_keys g j j l j
drive_wait 'Cell \[4 1 1 123 1 1 2\]  · 2 steps to Collision'
drive_wait 'Fwd Vel\. +\[12, 16\) m/s'
drive_wait 'x-Pos +\[488, 492\) m'
drive_wait 'Brake State +Minor Brake Fault'
drive_wait 'Controller mode at the centre: Light brake'

echo "2b. the uncertainty band of the paper's error factors on the chart"
drive_keys 3 u
drive_wait '5–95 % band of 200 samples' 60
drive_keys 1

echo "3. pin the design, change the truncation and see the tree change"
drive_keys P
drive_wait 'pinned as the reference'
drive_keys BTab G l
drive_wait 'truncation +1e-7'
drive_wait 'Sequence tree · 106 nodes · K=2 ε=1e-7'
drive_absent 'Sequence tree · 129 nodes'
drive_wait 'results current'

drive_wait 'modified: truncation 1e-7'
drive_wait 'reference 129 nodes'

echo "3b. the chart: the legend, the reference and the cursor at 120 columns"
drive_keys Tab 3
drive_wait 'current: '
drive_wait 'reference: '
drive_wait 'cursor k = '
drive_keys h
drive_wait 'cursor k = [0-9]+ '
drive_keys 1

echo "3c. search the steps that change a component"
drive_keys /
drive_type 'change:'
drive_keys Enter
drive_wait 'match 1 of [0-9]+'
drive_wait '↯'

echo "4. quit: unsaved edits are asked about"
drive_keys q
drive_wait 'unsaved edits'
drive_keys y
[ "$(exit_status 5)" = 0 ] || drive_fail "exit status $(cat "$status_file")"
drive_restored

echo "5. a panic restores the terminal"
fresh
drive_start 120 40 env CCMT_TEST_PANIC=1 sh -c '"$0" "$@"; echo $? > "$CCMT_STATUS_FILE"; sleep 30' "$bin"
status=$(exit_status 10)
[ "$status" = 101 ] || drive_fail "a panic exits with 101, not $status"
drive_restored
drive_wait 'forced panic'

echo "6. a terminal too small says so, and a resize redraws"
start
drive_wait 'results current' 60
drive_resize 60 20
drive_wait 'needs at least 80×24'
drive_resize 120 40
drive_wait 'Sequence tree'
drive_keys C-c
[ "$(exit_status 5)" = 0 ] || drive_fail "exit status $(cat "$status_file")"
drive_restored

echo "7. the risk views on the drift: weights, importance, confirmation, BPA step by step"
start tui "$root/scenarios/drift-analytic.toml"
drive_wait 'results current' 60
drive_wait 'weight: from the initial state, within 90 s'
drive_wait '\[8 1\]  P=0\.5  path=0\.5  weight=0\.9836'
drive_keys 4
drive_wait 'Governor: Nominal → Degraded' 60
drive_keys 5
drive_wait 'Depth 1: the cells that enter End of track in one step'
drive_keys Space
drive_wait 'Depth 2: one step before each of the 4 kept cells of depth 1'
drive_keys 1 v
drive_wait '✓ \[8 1\]' 60
drive_wait 'confirmed by the simulator' 60
drive_keys q
[ "$(exit_status 5)" = 0 ] || drive_fail "exit status $(cat "$status_file")"
drive_restored

rm -rf "$status_file" "$XDG_CACHE_HOME"
echo "all explorer checks passed"
