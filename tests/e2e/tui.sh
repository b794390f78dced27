#!/usr/bin/env bash
# The explorer end to end: the real binary under a private tmux server, driven as a person
# at a keyboard (../shared/tools/tui-drive.sh). Usage: tui.sh PATH-TO-CCMT
set -u
bin=$1
root=$(cd "$(dirname "$0")/../.." && pwd)
. "$root/../shared/tools/tui-drive.sh"

status_file=$(mktemp)
# A cache of the test's own, so that the first start builds its map.
export XDG_CACHE_HOME=$(mktemp -d)
# tmux 3.3 sometimes marks a pane dead without its exit status; a wrapper shell writes the
# status to a file instead, and the test waits for that.
fresh() { # a new session: the last one stays (dead) for its screen
  tmux kill-session -t "$TUI_SESSION" 2>/dev/null
  rm -f "$status_file"
}
start() { # start ARGS...: ccmt ARGS in a 120x40 terminal
  fresh
  tui_start 120 40 sh -c '"$0" "$@"; echo $? > "$CCMT_STATUS_FILE"' "$bin" "$@"
}
exit_status() { # exit_status SECONDS: prints the status once ccmt has exited
  local deadline=$(( $(date +%s) + $1 ))
  until [ -s "$status_file" ]; do
    (( $(date +%s) < deadline )) || tui_fail "ccmt still running after $1 s"
    sleep 0.1
  done
  cat "$status_file"
}
export CCMT_STATUS_FILE=$status_file

echo "1. no argument: the embedded paper baseline, built and run at start"
start
tui_wait 'Collision \(Top Event\)' 60
tui_wait 'results current' 60
tui_wait 'Sequence tree · 129 nodes · K=2 ε=1e-8'

echo "2. open a node and read its ranges and brake state"
# The second depth-1 node, [4 1 1 125 1 1 2], then its first child.
tui_keys j l j
tui_wait 'Cell \[4 1 1 123 1 1 2\]  · 2 steps to Collision'
tui_wait 'Fwd Vel\. +\[12, 16\) m/s'
tui_wait 'x-Pos +\[488, 492\) m'
tui_wait 'Brake State +Minor Brake Fault'
tui_wait 'Controller mode at the centre: Light brake'

echo "3. change the truncation and see the tree change"
tui_keys BTab G l
tui_wait 'truncation +1e-7'
tui_wait 'Sequence tree · 106 nodes · K=2 ε=1e-7'
tui_absent '129 nodes'
tui_wait 'results current'

echo "4. quit: unsaved edits are asked about"
tui_keys q
tui_wait 'unsaved edits'
tui_keys y
[ "$(exit_status 5)" = 0 ] || tui_fail "exit status $(cat "$status_file")"
tui_restored

echo "5. a panic restores the terminal"
fresh
tui_start 120 40 env CCMT_TEST_PANIC=1 sh -c '"$0" "$@"; echo $? > "$CCMT_STATUS_FILE"' "$bin"
status=$(exit_status 10)
[ "$status" = 101 ] || tui_fail "a panic exits with 101, not $status"
tui_restored
tui_wait 'forced panic'

echo "6. a terminal too small says so, and a resize redraws"
start
tui_wait 'results current' 60
tui_resize 60 20
tui_wait 'needs at least 80×24'
tui_resize 120 40
tui_wait 'Sequence tree'
tui_keys C-c
[ "$(exit_status 5)" = 0 ] || tui_fail "exit status $(cat "$status_file")"
tui_restored

rm -rf "$status_file" "$XDG_CACHE_HOME"
echo "all explorer checks passed"
