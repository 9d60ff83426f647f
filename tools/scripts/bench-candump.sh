#!/usr/bin/env bash
# lqdg-candump's throughput: lines per second of a realistic rig log (the 2 ms loop's bus:
# ahrs.Solution and RawCommand every 2 ms, four esc.Status every 20 ms, NodeStatus every
# second; tools/python/make_candump_bench_log.py) decoded to JSON on one core (taskset -c 0
# when available), output to /dev/null, REPS runs of SECONDS of log; the median is printed,
# with the peak RSS of the last run.
#   tools/scripts/bench-candump.sh                 # 120 s of log (432,720 lines), 5 runs
#   SECONDS_OF_LOG=600 REPS=3 tools/scripts/bench-candump.sh
#   PRESET=ci tools/scripts/bench-candump.sh       # another build (release by default)
#   BIN=/path/to/lqdg-candump tools/scripts/bench-candump.sh   # an existing binary
# Absolute speeds on shared VMs are noise; compare two binaries side by side in one run of the
# machine (BIN=... twice).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
log_s="${SECONDS_OF_LOG:-120}"
reps="${REPS:-5}"
preset="${PRESET:-release}"
if [[ -z "${BIN:-}" ]]; then
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" --target lqdg-candump >/dev/null
  BIN="build/$preset/bin/lqdg-candump"
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 tools/python/make_candump_bench_log.py "$log_s" >"$tmp/rig.log"
lines=$(wc -l <"$tmp/rig.log")
pin=()
command -v taskset >/dev/null && pin=(taskset -c 0)
rates=()
for ((i = 0; i < reps; ++i)); do
  start=$(date +%s.%N)
  "${pin[@]}" "$BIN" -q "$tmp/rig.log" >/dev/null
  end=$(date +%s.%N)
  rates+=("$(awk -v n="$lines" -v a="$start" -v b="$end" 'BEGIN { printf "%.0f", n / (b - a) }')")
done
rss=$( { /usr/bin/time -f '%M' "$BIN" -q "$tmp/rig.log" >/dev/null; } 2>&1 | tail -1)
printf '%s\n' "${rates[@]}" | sort -g | awk -v n="$lines" -v r="$rss" -v bin="$BIN" '
  { f[NR] = $1 } END { printf "%s: %d lines, %d runs: median %.0f lines/s (min %.0f, max %.0f); peak RSS %d KiB\n", bin, n, NR, f[int((NR + 1) / 2)], f[1], f[NR], r }'
