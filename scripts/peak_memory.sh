#!/usr/bin/env bash
# Peak resident memory of a full `flockform run` (all outputs) at 2,000 and
# 32,000 steps of the same scene (issue 11: the longer run must peak within
# 1.2x of the shorter). Needs GNU time (/usr/bin/time). Usage:
#   cargo build --release && scripts/peak_memory.sh [path/to/flockform]
set -euo pipefail
bin="${1:-target/release/flockform}"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
scene() { # $1 = time limit, s (dt 0.05 s)
  cat <<TOML
name = "memory"
description = "15 agents on a 390 m open run: they never arrive, so every step is simulated"
time_limit = $1
stall_time = 1000000.0
[world]
min = [-200.0, -10.0]
max = [200.0, 10.0]
[start]
position = [-195.0, 0.0]
[goal]
position = [195.0, 0.0]
TOML
}
declare -A peak
for steps in 2000 32000; do
  scene "$((steps / 20)).0" > "$dir/s$steps.toml"
  /usr/bin/time -f "%M" -o "$dir/t$steps" "$bin" run "$dir/s$steps.toml" --out "$dir/out$steps" >/dev/null 2>&1
  peak[$steps]=$(tail -1 "$dir/t$steps")
  echo "$steps steps: peak RSS ${peak[$steps]} KiB, outputs $(du -sk "$dir/out$steps" | cut -f1) KiB"
done
awk -v a="${peak[2000]}" -v b="${peak[32000]}" 'BEGIN { printf "ratio 32,000 / 2,000 steps: %.3f\n", b / a }'
