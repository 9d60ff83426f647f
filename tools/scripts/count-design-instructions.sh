#!/usr/bin/env bash
# Instructions per gain synthesis of one rig axis, counted by callgrind (the figure that does not
# depend on how busy the shared, virtual machine is), and of its parts.
#   tools/scripts/count-design-instructions.sh            # release preset, 2000 calls each
#   N=5000 PRESET=ci tools/scripts/count-design-instructions.sh
# Counts, inside one non-inlined function each (benchmarks/design_count.cpp), for the roll-axis
# LQIR-DG game of the shipped configuration at the 2 ms loop period:
#   design        ZOH + discrete Riccati solve + every check, double (BM_DesignRollGame)
#   design-float  the same in float (the Cortex-M4F scalar)
#   zoh           the exact zero-order hold alone
#   solve         the discrete solve and its checks alone
#   eig           the eigenvalues of the two 3x3 closed loops (the old stability check's core)
#   stable        the two stability decisions as the solver makes them (Jury's test); only
#                 counted when the executable has the mode
set -euo pipefail
who=count-design-instructions
target=lqdg-design-count
N="${N:-2000}"
# shellcheck source=tools/scripts/callgrind-count.sh
source "$(dirname "${BASH_SOURCE[0]}")/callgrind-count.sh"
per_call() { awk -v a="$1" -v n="$n" 'BEGIN { printf "%.0f", a / n }'; }

echo "instructions per call (callgrind, preset $preset, $n calls each):"
printf '  %-44s %7s\n' "roll-axis game synthesis, double" "$(per_call "$(count design)")"
printf '  %-44s %7s\n' "roll-axis game synthesis, float" "$(per_call "$(count design-float)")"
printf '  %-44s %7s\n' "  ZOH (discretize_problem)" "$(per_call "$(count zoh)")"
printf '  %-44s %7s\n' "  discrete solve + checks" "$(per_call "$(count solve)")"
printf '  %-44s %7s\n' "  eigenvalues of the two closed loops" "$(per_call "$(count eig)")"
if "$bin" stable 1 >/dev/null 2>&1; then
  printf '  %-44s %7s\n' "  Jury stability test of the two loops" "$(per_call "$(count stable)")"
fi
