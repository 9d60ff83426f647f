#!/usr/bin/env bash
# Instructions per call of the flight path, counted by callgrind: the figure that does not
# depend on how busy the (shared, virtual) machine is.
#   tools/count-loop-instructions.sh            # release preset, 20000 calls each
#   N=50000 PRESET=dev tools/count-loop-instructions.sh
# Counts, inside one non-inlined function each (benchmarks/loop_count.cpp):
#   loop        one full loop step in double (AHRS sample in -> 4 ESC commands + telemetry out)
#   loop-float  the same in float (the Cortex-M4F scalar)
#   controller  one axis controller step (update + integrate)
#   mixer       one mixer allocation
# The loop figures have the harness that stamps each input (mode "inputs") subtracted.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
preset="${PRESET:-release}"
n="${N:-20000}"
if ! command -v valgrind >/dev/null || ! command -v callgrind_annotate >/dev/null; then
  echo "count-loop-instructions: needs valgrind (Debian: apt-get install valgrind)" >&2
  exit 2
fi
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" --target lqdg-loop-count >/dev/null
bin="build/$preset/bin/lqdg-loop-count"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# Instructions (Ir) collected inside lqdg_count_* for one mode.
count() {
  local what="$1" out="$tmp/$1.out"
  valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect='*lqdg_count_*' \
    "$bin" "$what" "$n" >"$tmp/$what.log" 2>&1 || {
    cat "$tmp/$what.log" >&2
    exit 1
  }
  callgrind_annotate "$out" 2>/dev/null | awk '/PROGRAM TOTALS/ { gsub(",", "", $1); print $1; exit }'
}

per_call() { awk -v a="$1" -v b="${2:-0}" -v n="$n" 'BEGIN { printf "%.0f", (a - b) / n }'; }

loop=$(count loop)
inputs=$(count inputs)
loopf=$(count loop-float)
inputsf=$(count inputs-float)
ctl=$(count controller)
mix=$(count mixer)
echo "instructions per call (callgrind, preset $preset, $n calls each):"
printf '  %-28s %6s\n' "loop step, double" "$(per_call "$loop" "$inputs")"
printf '  %-28s %6s\n' "loop step, float" "$(per_call "$loopf" "$inputsf")"
printf '  %-28s %6s\n' "axis controller step" "$(per_call "$ctl")"
printf '  %-28s %6s\n' "mixer allocation" "$(per_call "$mix")"
