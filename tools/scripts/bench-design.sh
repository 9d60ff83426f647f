#!/usr/bin/env bash
# Gain-synthesis benchmark, side by side with scipy on the same machine:
#   lqdg-bench (release preset) for one rig axis: ZOH + discrete Riccati + all checks, and
#   tools/python/time_scipy_reference.py: scipy's solve_discrete_are on the same roll-axis game.
# Absolute times on shared VMs are noise; the ratio of the two, run back to back, is the figure.
# Needs the venv made by tools/scripts/make-reference-data.sh for the scipy half (skipped without it).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
cmake --preset release >/dev/null
cmake --build --preset release --target lqdg-bench
build/release/bin/lqdg-bench --benchmark_repetitions="${REPS:-5}" \
  --benchmark_report_aggregates_only=true "$@"
if [[ -x .venv/bin/python ]]; then
  echo "--- scipy, same machine (µs per call):"
  .venv/bin/python tools/python/time_scipy_reference.py
else
  echo "--- scipy half skipped: run tools/scripts/make-reference-data.sh once to create .venv" >&2
fi
