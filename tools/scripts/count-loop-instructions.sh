#!/usr/bin/env bash
# Instructions per call of the flight path, counted by callgrind: the figure that does not
# depend on how busy the (shared, virtual) machine is.
#   tools/scripts/count-loop-instructions.sh            # release preset, 20000 calls each
#   N=50000 PRESET=dev tools/scripts/count-loop-instructions.sh
# Counts, inside one non-inlined function each (benchmarks/loop_count.cpp):
#   loop        one full loop step in double (AHRS sample in -> 4 ESC commands + telemetry out)
#   loop-float  the same in float (the Cortex-M4F scalar)
#   controller  one axis controller step (update + integrate)
#   mixer       one mixer allocation
# The loop figures have the harness that stamps each input (mode "inputs") subtracted.
set -euo pipefail
who=count-loop-instructions
target=lqdg-loop-count
# shellcheck source=tools/scripts/callgrind-count.sh
source "$(dirname "${BASH_SOURCE[0]}")/callgrind-count.sh"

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
