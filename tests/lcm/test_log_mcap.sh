#!/usr/bin/env bash
# lqdg-log mcap and the pandas reader on the log lqdg-log record wrote in lcm_log_record (ctest
# "lcm_log_mcap"; issue 14): check_log_mcap.py says what is checked.
#   usage: test_log_mcap.sh <generated Python types dir> <lcm_log_record's scratch directory>
#          <scratch directory>
# Python as test_log_csv.sh: $LQDG_PYTHON (a failure if it lacks the packages), else
# <repo>/.venv/bin/python, else exit 77 (skipped).
set -u
TYPES=${1:?types dir}
REC=${2:?lcm_log_record scratch directory}
WORK=${3:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
PY=${LQDG_PYTHON:-$REPO/.venv/bin/python}
if ! [ -x "$PY" ] || ! "$PY" -c 'import lcm, pandas, mcap' 2>/dev/null; then
  why="no Python with the PyPI packages lcm, pandas, mcap ($PY)"
  [ -n "${LQDG_PYTHON:-}" ] && { echo "FAIL: $why, although LQDG_PYTHON names it"; exit 1; }
  echo "SKIPPED: $why: run tools/scripts/venv.sh, or set LQDG_PYTHON"
  exit 77
fi
[ -s "$REC/flight.lcmlog" ] || { echo "FAIL: no recorded log in $REC (lcm_log_record did not run?)"; exit 1; }
rm -rf "$WORK" && mkdir -p "$WORK"
PYTHONPATH="$REPO/tools/python" exec "$PY" "$REPO/tests/lcm/check_log_mcap.py" \
  "$REC/flight.lcmlog" "$TYPES" "$WORK"
