#!/usr/bin/env bash
# Rebuilds docs/RESULTS.md's tables from the plans in experiments/: runs
# each plan (resuming: runs already in target/experiments/NAME are kept)
# and replaces the text between
#   <!-- sweep: experiments/NAME.toml -->   and   <!-- /sweep -->
# with that sweep's table.md, in place. Every plan must be cited, and every
# citation must name a plan.
#
#   scripts/results.sh                 # full seeds, RESULTS.md rewritten
#   scripts/results.sh --smoke [DIR]   # every plan on 2 seeds into DIR (a
#                                      # scratch folder); RESULTS.md untouched
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${FLOCKFORM:-target/release/flockform}
[ -x "$bin" ] || cargo build --release -p flockform-cli
results=docs/RESULTS.md
plans=$(ls experiments/*.toml)
cited=$(grep -oE '<!-- sweep: experiments/[^ ]+\.toml -->' "$results" | sed -E 's/<!-- sweep: (.*) -->/\1/' | sort -u)
for p in $plans; do
  grep -qx "$p" <<<"$cited" || { echo "results.sh: $p is cited nowhere in $results" >&2; exit 1; }
done
for p in $cited; do
  [ -f "$p" ] || { echo "results.sh: $results cites $p, which does not exist" >&2; exit 1; }
done
if [ "${1:-}" = --smoke ]; then
  out=${2:-$(mktemp -d)}
  for p in $plans; do
    n=$(basename "$p" .toml)
    "$bin" sweep "$p" --seeds 2 --out "$out/$n" >/dev/null || { echo "results.sh: $p failed on 2 seeds" >&2; exit 1; }
    [ -s "$out/$n/table.md" ] || { echo "results.sh: $p wrote no table" >&2; exit 1; }
    echo "results.sh: $p ok on 2 seeds"
  done
  exit 0
fi
for p in $plans; do
  n=$(basename "$p" .toml)
  echo "results.sh: $p"
  "$bin" sweep "$p" --out "target/experiments/$n" >/dev/null
done
tmp=$(mktemp)
awk '
  /<!-- sweep: experiments\/[^ ]+\.toml -->/ {
    print
    plan = $0; sub(/.*<!-- sweep: experiments\//, "", plan); sub(/\.toml -->.*/, "", plan)
    file = "target/experiments/" plan "/table.md"
    while ((getline line < file) > 0) print line
    close(file)
    skip = 1
    next
  }
  /<!-- \/sweep -->/ { skip = 0 }
  !skip { print }
' "$results" > "$tmp"
mv "$tmp" "$results"
echo "results.sh: rewrote the tables of $results"
