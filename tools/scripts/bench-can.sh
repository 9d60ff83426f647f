#!/usr/bin/env bash
# DroneCAN benchmark: lqdg-bench's Solution reassembly/decode and RawCommand encode benchmarks
# (frames per second, release preset), then the instruction counts of the same code under
# callgrind beside libcanard's (tools/scripts/count-can-instructions.sh; skipped with a note when
# valgrind is missing). Absolute times on shared VMs are noise; the counts are the stable figure.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
cmake --preset release >/dev/null
cmake --build --preset release --target lqdg-bench lqdg-can-count
build/release/bin/lqdg-bench --benchmark_filter='Solution|RawCommand' \
  --benchmark_repetitions="${REPS:-5}" --benchmark_report_aggregates_only=true "$@"
if command -v valgrind >/dev/null; then
  tools/scripts/count-can-instructions.sh
else
  echo "--- instruction counts skipped: install valgrind for tools/scripts/count-can-instructions.sh" >&2
fi
