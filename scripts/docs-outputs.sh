#!/usr/bin/env bash
# Regenerates or checks the command output shown in README.md and docs/*.md, so that no shown
# output can go stale.
#
#   scripts/docs-outputs.sh --write [--bin PATH] [--fast] [FILE...]   rewrite the blocks
#   scripts/docs-outputs.sh --check [--bin PATH] [--slow] [FILE...]   compare; exit 1 with a diff
#
# A block of shown output is a fenced block right after a marker line naming the command that
# makes it (docs/cli.md, "Shown output"):
#
#   <!-- output: ccmt run scenarios/paper-baseline.toml | head -8 -->
#   <!-- output slow: ccmt map scenarios/agv-refined.toml --no-cache -->
#
# The command is one line of bash. It runs from a scratch directory in which scenarios/,
# tests/, assets/ and bench/ are the repository's, with `ccmt` on PATH the binary given
# (default target/release/ccmt) and a map cache of its own (fresh for each run of this script,
# shared by its blocks). The block is its standard output with trailing spaces and trailing
# empty lines removed; the exit status does not matter. An excerpt is a pipe in the command.
#
# `slow` marks a command that takes more than a few seconds with the release binary: --check
# skips those (and lists them) unless given --slow; --write writes them unless given --fast.
#
# Wall-clock and machine figures are written as measured, and blanked on both sides before
# --check compares, so that only they may differ; --write leaves a block alone when nothing but
# they changed. What is blanked (MASKS below): the map's
# build time in the `Map` line of `run` (", 1.43 s (14.2 KiB)"), the BPA's time at the end of
# its line (", 0.003 s"), the `Seconds`, `Samples per second` and `Threads` lines of `map`,
# `map --shard` and `merge`, and the seconds column of `refine`'s rounds.
#
# Exit status: 0 when every block checked is current (or was written), 1 when one differs, 2 on
# a usage error or a marker without its block.
set -u

MASKS=(
  -e 's/^(Map .*, )[0-9]+(\.[0-9]+)? s \(/\1# s (/'
  -e 's/^(BPA .*, )[0-9]+(\.[0-9]+)? s$/\1# s/'
  -e 's/^(Seconds +)[0-9.]+$/\1#/'
  -e 's/^(Samples per second +)[0-9.]+$/\1#/'
  -e 's/^(Threads +)[0-9]+$/\1#/'
  -e 's/^( *[0-9]+ +.*[^ ] +[0-9]+ +[0-9]+ +)[0-9]+\.[0-9]+( )/\1#\2/'
)

usage() {
  sed -n '5,6p' "$0" | sed 's/^# *//' >&2
  exit 2
}

mode=
slow=
bin=
files=()
while [ $# -gt 0 ]; do
  case "$1" in
    --write | --check) mode=${1#--} ;;
    --slow) slow=yes ;;
    --fast) slow=no ;;
    --bin) [ $# -ge 2 ] || usage; bin=$2; shift ;;
    --bin=*) bin=${1#--bin=} ;;
    -h | --help) usage ;;
    -*) echo "docs-outputs: unknown option $1" >&2; usage ;;
    *) files+=("$1") ;;
  esac
  shift
done
[ -n "$mode" ] || usage
if [ -z "$slow" ]; then
  if [ "$mode" = write ]; then slow=yes; else slow=no; fi
fi

root=$(cd "$(dirname "$0")/.." && pwd)
bin=${bin:-$root/target/release/ccmt}
case "$bin" in /*) ;; *) bin=$PWD/$bin ;; esac
if [ ! -x "$bin" ]; then
  echo "docs-outputs: no executable ccmt at $bin (build it, or give --bin PATH)" >&2
  exit 2
fi
cd "$root"
if [ ${#files[@]} -eq 0 ]; then
  files=(README.md docs/*.md)
fi

scratch=$(mktemp -d "${TMPDIR:-/tmp}/ccmt-docs.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/bin" "$scratch/work" "$scratch/cache"
ln -s "$bin" "$scratch/bin/ccmt"
for d in scenarios tests assets bench; do
  ln -s "$root/$d" "$scratch/work/$d"
done

# No command may hang the check: each gets 15 minutes where coreutils' timeout is at hand.
limit=
if command -v timeout > /dev/null 2>&1; then limit="timeout 900"; fi

# Standard output of one command, tidied as the blocks hold it.
run_block() {
  (
    cd "$scratch/work" || exit 1
    PATH="$scratch/bin:$PATH" XDG_CACHE_HOME="$scratch/cache" NO_COLOR=1 \
      $limit bash -c "$1" < /dev/null 2> "$scratch/stderr"
  ) | sed -e 's/[[:space:]]*$//' | sed -e ':a' -e '/^\n*$/{$d;N;ba' -e '}'
}

masked() { sed -E "${MASKS[@]}" "$1"; }

status=0
skipped=()
checked=0
for file in "${files[@]}"; do
  # One line per block: the marker's line, the fences' lines, slow or not, the command.
  blocks=$(awk '
    pending {
      if ($0 ~ /^```/) { open = NR } else { printf "ERROR\t%d\n", pending }
      pending = 0; next
    }
    open && /^```[[:space:]]*$/ { printf "%d\t%d\t%d\t%s\t%s\n", marker, open, NR, slow, cmd; open = 0; next }
    /^<!-- output( slow)?: .* -->[[:space:]]*$/ {
      slow = ($0 ~ /^<!-- output slow:/) ? "slow" : "fast"
      cmd = $0; sub(/^<!-- output( slow)?: /, "", cmd); sub(/ -->[[:space:]]*$/, "", cmd)
      marker = NR; pending = NR
    }
  ' "$file")
  [ -n "$blocks" ] || continue
  new="$scratch/new.md"
  : > "$new"
  copied=0
  while IFS=$'\t' read -r marker open close speed cmd; do
    if [ "$marker" = ERROR ]; then
      echo "docs-outputs: $file:$open: an output marker must be followed by a fenced block" >&2
      exit 2
    fi
    sed -n "$((open + 1)),$((close - 1))p" "$file" > "$scratch/old"
    if [ "$speed" = slow ] && [ "$slow" = no ]; then
      skipped+=("$file:$marker: $cmd")
      continue
    fi
    run_block "$cmd" > "$scratch/out"
    checked=$((checked + 1))
    if [ "$mode" = check ]; then
      masked "$scratch/old" > "$scratch/old.masked"
      masked "$scratch/out" > "$scratch/out.masked"
      if ! cmp -s "$scratch/old.masked" "$scratch/out.masked"; then
        status=1
        echo "docs-outputs: $file:$marker: the block differs from what \`$cmd\` prints now:"
        diff -u --label "$file:$((open + 1)) (shown)" --label "$cmd (now)" \
          "$scratch/old.masked" "$scratch/out.masked"
        if [ -s "$scratch/stderr" ]; then
          echo "its standard error:"
          head -20 "$scratch/stderr"
        fi
      fi
    else
      # A block that differs only in its blanked figures is left as it is, so that a rewrite
      # changes no more than the output that changed.
      sed -n "$((copied + 1)),${open}p" "$file" >> "$new"
      if cmp -s <(masked "$scratch/old") <(masked "$scratch/out"); then
        cat "$scratch/old" >> "$new"
      else
        cat "$scratch/out" >> "$new"
        echo "wrote $file:$marker: $cmd"
      fi
      copied=$((close - 1))
    fi
  done <<< "$blocks"
  if [ "$mode" = write ]; then
    sed -n "$((copied + 1)),\$p" "$file" >> "$new"
    if ! cmp -s "$new" "$file"; then
      cat "$new" > "$file"
    fi
  fi
done

if [ ${#skipped[@]} -gt 0 ]; then
  echo "docs-outputs: skipped ${#skipped[@]} slow block(s) (--slow runs them):"
  printf '  %s\n' "${skipped[@]}"
fi
if [ "$mode" = check ] && [ $status -eq 0 ]; then
  echo "docs-outputs: $checked block(s) current"
fi
exit $status
