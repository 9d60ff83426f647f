#!/usr/bin/env bash
# Flight-path benchmark: lqdg-bench's loop, controller and mixer benchmarks (release preset),
# then the instruction counts of the same code under callgrind
# (tools/scripts/count-loop-instructions.sh; skipped with a note when valgrind is missing).
# Absolute times on shared VMs are noise; the instruction counts are the stable figure.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
cmake --preset release >/dev/null
cmake --build --preset release --target lqdg-bench lqdg-loop-count
build/release/bin/lqdg-bench --benchmark_filter='Loop|Controller|Mixer' \
  --benchmark_repetitions="${REPS:-5}" --benchmark_report_aggregates_only=true "$@"
if command -v valgrind >/dev/null; then
  tools/scripts/count-loop-instructions.sh
else
  echo "--- instruction counts skipped: install valgrind for tools/scripts/count-loop-instructions.sh" >&2
fi
