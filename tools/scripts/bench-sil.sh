#!/usr/bin/env bash
# The SIL's speed in fast mode: real-time factor (simulated seconds per wall second) of
# lqdg-sil flying the default scenario with LQIR-DG for DURATION simulated seconds, REPS times
# (release preset unless PRESET), the median printed; then, if valgrind is there, the instructions per
# simulated control step (callgrind, inside one 10 s flight: plant, AHRS model, ESCs, bus,
# DroneCAN, the loop, recording; not the start-up or the CSV writing).
#   tools/scripts/bench-sil.sh                  # 60 s flights, 5 repetitions
#   DURATION=600 REPS=3 tools/scripts/bench-sil.sh
#   PRESET=ci tools/scripts/bench-sil.sh        # another build
# Absolute speeds on shared VMs are noise; compare runs side by side, or the instruction count.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
duration="${DURATION:-60}"
reps="${REPS:-5}"
preset="${PRESET:-release}"
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" --target lqdg-sil >/dev/null
bin="build/$preset/bin/lqdg-sil"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
factors=()
for ((i = 0; i < reps; ++i)); do
  "$bin" --no-lcm --no-plots -q --controller lqdg --duration "$duration" --out "$tmp/run"
  factors+=("$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["runs"]["lqdg"]["realtime_factor"])' "$tmp/run/run.json")")
done
printf '%s\n' "${factors[@]}" | sort -g | awk -v d="$duration" '
  { f[NR] = $1 } END { printf "real-time factor, %d runs of %g s: median %.0fx (min %.0fx, max %.0fx)\n", NR, d, f[int((NR + 1) / 2)], f[1], f[NR] }'
if command -v valgrind >/dev/null; then
  valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" --toggle-collect='*run_scenario*' \
    "$bin" --no-lcm --no-plots -q --controller lqdg --duration 10 --out "$tmp/cg" >/dev/null 2>&1
  total=$(callgrind_annotate "$tmp/cg.out" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1; exit }')
  steps=$(python3 -c 'import json,sys; print(round(json.load(open(sys.argv[1]))["runs"]["lqdg"]["sim_seconds"] / 0.002))' "$tmp/cg/run.json")
  awk -v t="$total" -v s="$steps" 'BEGIN { printf "instructions per control step inside the flight (10 s + pre-roll, %d steps): %.0f\n", s, t / s }'
fi
