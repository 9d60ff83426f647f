#!/usr/bin/env bash
# tools/python/lqdg_log.py csv on a recorded SIL log (ctest "lcm_log_csv"; issue 14): the log
# lcm_sil_log_join recorded (two --realtime flights, lqdg and lqr) becomes one CSV per flight
# that must equal, byte for byte, the CSV lqdg-sil wrote for that flight (the same columns and
# the same %.9g numbers). Then the tool's refusals: a missing log, a directory, a log cut before
# the release (exit 1 with the reason each time, and no CSV for a flight that never armed).
#   usage: test_log_csv.sh <generated Python types dir> <lcm_sil_log_join's scratch directory>
#          <scratch directory>
# Python: $LQDG_PYTHON, else <repo>/.venv/bin/python (source tools/scripts/venv.sh to make it);
# it needs the PyPI lcm package (tools/python/requirements.txt). Exit 77 (skipped) without it.
set -u
TYPES=${1:?types dir}
REC=${2:?lcm_sil_log_join scratch directory}
WORK=${3:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
TOOL="$REPO/tools/python/lqdg_log.py"
PY=${LQDG_PYTHON:-$REPO/.venv/bin/python}
if ! [ -x "$PY" ] || ! "$PY" -c 'import lcm' 2>/dev/null; then
  echo "SKIPPED: no Python with the PyPI lcm package ($PY): source tools/scripts/venv.sh, or set LQDG_PYTHON"
  exit 77
fi
[ -s "$REC/flight.lcmlog" ] || { echo "FAIL: no recorded log in $REC (lcm_sil_log_join did not run?)"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
status=0
fail() { echo "FAIL $*"; status=1; }

out=$("$PY" "$TOOL" csv "$REC/flight.lcmlog" --types "$TYPES" --out "$WORK/csv" 2>&1) ||
  fail "lqdg_log.py csv exited $?: $out"
echo "$out"
for c in lqdg lqr; do
  if cmp -s "$REC/sil/$c.csv" "$WORK/csv/$c.csv"; then
    echo "ok   $c.csv from the log equals lqdg-sil's ($(($(wc -l <"$REC/sil/$c.csv") - 1)) rows)"
  else
    fail "$c.csv from the log differs from lqdg-sil's:"
    diff "$REC/sil/$c.csv" "$WORK/csv/$c.csv" 2>&1 | head -5
  fi
done

expect_refusal() {  # <what> <text the message must contain> <log>
  local what=$1 says=$2 log=$3 msg rc
  msg=$("$PY" "$TOOL" csv "$log" --types "$TYPES" --out "$WORK/refused" 2>&1)
  rc=$?
  if [ $rc -eq 1 ] && [[ $msg == *"$says"* ]]; then echo "ok   $what: exit 1, \"$says\""
  else fail "$what: exit $rc, message: $msg"; fi
}
expect_refusal "missing log" "No such file" "$WORK/nonexistent.lcmlog"
expect_refusal "a directory" "is not a regular file" "$WORK"
head -c 100000 "$REC/flight.lcmlog" >"$WORK/cut.lcmlog"  # the first flight's pre-roll only
expect_refusal "log cut before the release" "never armed" "$WORK/cut.lcmlog"
[ -e "$WORK/refused/lqdg.csv" ] && fail "a CSV was written for a flight that never armed"
[ $status -eq 0 ] && echo "PASS"
exit $status
