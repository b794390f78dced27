#!/usr/bin/env bash
# Captures the screens of the README's tour from the real binary under tmux, so that the
# pictures stay true: `scripts/tour.sh` writes docs/tour/*.txt. Needs tmux.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cargo build --release --quiet
bin=$root/target/release/ccmt
out=$root/docs/tour
mkdir -p "$out"
. "$root/tests/e2e/drive.sh"

capture() { drive_screen | sed -e 's/[[:space:]]*$//' > "$out/$1.txt"; echo "wrote docs/tour/$1.txt"; }

drive_start 170 44 env NO_COLOR=1 "$bin"
drive_wait 'results current' 60
capture 1-start
# The first sequence of the tree, opened, with its detail.
drive_keys j l j
sleep 0.3
capture 2-tree-and-detail
drive_keys 2
sleep 0.3
capture 3-grid
drive_keys 3
sleep 0.3
capture 4-chart
drive_keys 1 BTab G l
drive_wait 'results current' 30
sleep 0.3
capture 5-truncation-edited
drive_keys '?'
sleep 0.3
capture 6-help
drive_keys Escape q y

# The README shows the top of the opened-node screen between its tour markers.
python3 - "$root/README.md" "$out/2-tree-and-detail.txt" <<'PY'
import sys
readme, capture = sys.argv[1], sys.argv[2]
text = open(readme, encoding="utf-8").read()
lines = open(capture, encoding="utf-8").read().splitlines()[:22]
begin = text.index("<!-- tour:begin")
begin = text.index("\n", begin) + 1
end = text.index("<!-- tour:end -->")
text = text[:begin] + "```\n" + "\n".join(lines) + "\n```\n" + text[end:]
open(readme, "w", encoding="utf-8").write(text)
print("updated the README's excerpt")
PY
