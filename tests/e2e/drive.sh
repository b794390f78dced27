# shellcheck shell=bash
# Drives a terminal program in a private tmux server, as a person at a keyboard would: start it
# in a terminal of a given size, send keys, wait for text on the screen, resize. Sourced by the
# explorer's end-to-end test (tests/e2e/tui.sh) and the tour (scripts/tour.sh).
#
# Each script that sources it gets its own tmux server (a socket of its own, removed on exit),
# so it never touches a user's tmux sessions. tmux 3.3 sometimes leaves an exited pane's process
# unreaped for seconds, so `pane_dead` is not trusted: callers that need the exit status have the
# pane's shell write it to a file (see tui.sh).

drive_socket=${DRIVE_SOCKET:-ccmt-drive-$$}
drive_target=main

drive_tmux() { tmux -L "$drive_socket" "$@"; }

# Whole seconds on a clock that only goes forward (/proc/uptime; bash's SECONDS and `date`
# follow the wall clock, which a virtual machine may step by seconds at a time, and a wait's
# deadline then passes early).
drive_now() {
  local up
  if read -r up _ 2>/dev/null </proc/uptime; then echo "${up%.*}"; else echo "$SECONDS"; fi
}

drive_fail() { # drive_fail MESSAGE: prints the message and the screen, then exits 1
  echo "drive: FAIL: $*" >&2
  echo "--- screen ---" >&2
  drive_screen >&2
  echo "--------------" >&2
  exit 1
}

drive_screen() { drive_tmux capture-pane -p -t "$drive_target" 2>/dev/null; }

drive_start() { # drive_start COLUMNS ROWS COMMAND [ARGS...]: a fresh session running COMMAND
  local cols=$1 rows=$2
  shift 2
  drive_tmux kill-session -t "$drive_target" 2>/dev/null || true # none yet
  drive_tmux -f /dev/null new-session -d -s "$drive_target" -x "$cols" -y "$rows" "$@" ||
    drive_fail "tmux could not start: $*"
  # Keep the pane (and its last screen) after the program exits, for the checks that follow.
  drive_tmux set-option -t "$drive_target" remain-on-exit on >/dev/null
}

drive_wait() { # drive_wait REGEX [SECONDS]: until an extended regex matches the screen
  local pattern=$1 limit=${2:-10}
  local deadline=$(($(drive_now) + limit))
  until drive_screen | grep -Eq -- "$pattern"; do
    (($(drive_now) < deadline)) || drive_fail "no match for /$pattern/ within $limit s"
    sleep 0.1
  done
}

drive_absent() { # drive_absent REGEX [SECONDS]: until the regex no longer matches the screen
  local pattern=$1 limit=${2:-10}
  local deadline=$(($(drive_now) + limit))
  while drive_screen | grep -Eq -- "$pattern"; do
    (($(drive_now) < deadline)) || drive_fail "/$pattern/ still on the screen after $limit s"
    sleep 0.1
  done
}

drive_keys() { # drive_keys KEY...: tmux key names (j, Enter, BTab, C-c), one at a time
  local key
  for key in "$@"; do
    drive_tmux send-keys -t "$drive_target" "$key"
    sleep 0.15 # one event loop turn, so each key is handled before the next arrives
  done
}

drive_type() { # drive_type TEXT: literal text
  drive_tmux send-keys -t "$drive_target" -l -- "$1"
  sleep 0.15
}

drive_resize() { # drive_resize COLUMNS ROWS
  drive_tmux resize-window -t "$drive_target" -x "$1" -y "$2"
  sleep 0.2
}

drive_restored() { # the program left the alternate screen and showed the cursor again
  local alternate cursor dead
  alternate=$(drive_tmux display-message -p -t "$drive_target" '#{alternate_on}')
  [ "$alternate" = 0 ] || drive_fail "still in the alternate screen"
  # A dead pane reports no cursor; the cursor is checked while the pane's shell still runs.
  dead=$(drive_tmux display-message -p -t "$drive_target" '#{pane_dead}')
  if [ "$dead" = 0 ]; then
    cursor=$(drive_tmux display-message -p -t "$drive_target" '#{cursor_flag}')
    [ "$cursor" = 1 ] || drive_fail "the cursor is still hidden"
  fi
}

drive_stop() { drive_tmux kill-server 2>/dev/null; }
trap drive_stop EXIT
