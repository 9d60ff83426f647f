#!/usr/bin/env bash
# lqdg-log mcap and the pandas reader on the log lqdg-log record wrote in lcm_log_record (ctest
# "lcm_log_mcap"; issue 14): check_log_mcap.py says what is checked.
#   usage: test_log_mcap.sh <generated Python types dir> <lcm_log_record's scratch directory>
#          <scratch directory>
# Python by tests/support/python.sh: $LQDG_PYTHON (a failure if it lacks the packages), else
# <repo>/.venv/bin/python, else exit 77 (skipped).
set -u
TYPES=${1:?types dir}
REC=${2:?lcm_log_record scratch directory}
WORK=${3:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=../support/python.sh
source "$REPO/tests/support/python.sh"
require_python "$REPO" lcm pandas mcap
[ -s "$REC/flight.lcmlog" ] || { echo "FAIL: no recorded log in $REC (lcm_log_record did not run?)"; exit 1; }
rm -rf "$WORK" && mkdir -p "$WORK"
PYTHONPATH="$REPO/tools/python" exec "$PY" "$REPO/tests/lcm/check_log_mcap.py" \
  "$REC/flight.lcmlog" "$TYPES" "$WORK"
