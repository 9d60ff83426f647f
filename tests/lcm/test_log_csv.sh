#!/usr/bin/env bash
# lqdg-log csv and summary (the Python package tools/python/lqdg_log, pip-installed by
# tools/scripts/venv.sh) on a recorded SIL log (ctest "lcm_log_csv"; issue 14): the log
# lqdg-log record wrote in lcm_log_record (two --realtime flights, lqdg and lqr) becomes one CSV per flight
# that must equal, byte for byte, the CSV lqdg-sil wrote for that flight (the same columns and
# the same %.9g numbers), both from this checkout's sources (python -m lqdg_log with the build's
# generated types) and from the installed `lqdg-log` command with the types its package carries.
# Then the tool's refusals: a missing log, a directory, a log cut before the release (exit 1
# with the reason each time, and no CSV for a flight that never armed). summary: the flights,
# their controllers and counts; a copy of the log with one telemetry message taken out is
# reported (1 step missing, 1 published message not in the log, exit 1), and csv refuses it
# naming the step. A copy without the truth channel (what a real rig's log holds) gives CSVs
# with the truth columns empty that tools/python/plot_sil.py still plots.
#   usage: test_log_csv.sh <generated Python types dir> <lcm_log_record's scratch directory>
#          <scratch directory>
# Python: $LQDG_PYTHON (tools/quickstart test sets it: then a Python without the packages is a
# failure), else <repo>/.venv/bin/python; exit 77 (skipped) if neither has the PyPI packages.
set -u
TYPES=${1:?types dir}
REC=${2:?lcm_log_record scratch directory}
WORK=${3:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=../support/python.sh
source "$REPO/tests/support/python.sh"
require_python "$REPO" lcm pandas mcap
export PYTHONPATH="$REPO/tools/python"  # this checkout's lqdg_log, not the installed copy
TOOL=(-m lqdg_log)
[ -s "$REC/flight.lcmlog" ] || { echo "FAIL: no recorded log in $REC (lcm_log_record did not run?)"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
status=0
fail() { echo "FAIL $*"; status=1; }

same_as_sil() {  # <what> <directory of CSVs>
  for c in lqdg lqr; do
    if cmp -s "$REC/sil/$c.csv" "$2/$c.csv"; then
      echo "ok   $1: $c.csv equals lqdg-sil's ($(($(wc -l <"$REC/sil/$c.csv") - 1)) rows)"
    else
      fail "$1: $c.csv differs from lqdg-sil's:"
      diff "$REC/sil/$c.csv" "$2/$c.csv" 2>&1 | head -5
    fi
  done
}
out=$("$PY" "${TOOL[@]}" csv "$REC/flight.lcmlog" --types "$TYPES" --out "$WORK/csv" 2>&1) ||
  fail "lqdg-log csv exited $?: $out"
echo "$out"
same_as_sil "python -m lqdg_log csv" "$WORK/csv"
# The installed command, with the types generated into its package (the venv's bin).
INSTALLED="$(dirname "$PY")/lqdg-log"
if [ -x "$INSTALLED" ]; then
  out=$(env -u PYTHONPATH "$INSTALLED" csv "$REC/flight.lcmlog" --out "$WORK/csv-installed" 2>&1) ||
    fail "the installed lqdg-log csv exited $?: $out (stale? rerun tools/scripts/venv.sh)"
  same_as_sil "installed lqdg-log csv" "$WORK/csv-installed"
elif [ -n "${LQDG_PYTHON:-}" ]; then
  fail "no lqdg-log beside $PY: tools/scripts/venv.sh installs it"
else
  echo "note: no installed lqdg-log beside $PY (tools/scripts/venv.sh installs it)"
fi

expect_refusal() {  # <what> <text the message must contain> <log>
  local what=$1 says=$2 log=$3 msg rc
  msg=$("$PY" "${TOOL[@]}" csv "$log" --types "$TYPES" --out "$WORK/refused" 2>&1)
  rc=$?
  if [ $rc -eq 1 ] && [[ $msg == *"$says"* ]]; then echo "ok   $what: exit 1, \"$says\""
  else fail "$what: exit $rc, message: $msg"; fi
}
expect_refusal "missing log" "No such file" "$WORK/nonexistent.lcmlog"
expect_refusal "a directory" "is not a regular file" "$WORK"
head -c 100000 "$REC/flight.lcmlog" >"$WORK/cut.lcmlog"  # the first flight's pre-roll only
expect_refusal "log cut before the release" "never armed" "$WORK/cut.lcmlog"
[ -e "$WORK/refused/lqdg.csv" ] && fail "a CSV was written for a flight that never armed"
msg=$("$PY" "${TOOL[@]}" summary "$WORK/cut.lcmlog" --types "$TYPES" 2>&1); rc=$?
if [ $rc -eq 1 ] && [[ $msg == *"are not a whole LCM record"* ]]; then
  echo "ok   summary of the cut log: exit 1, the torn last record named"
else fail "summary of the cut log: exit $rc: $msg"; fi
# summary: what the log holds, counted independently of lqdg-sil's own numbers: per flight as
# many truth records as lqdg-sil's CSV has rows, no step missing, nothing lost after publishing.
if sum=$("$PY" "${TOOL[@]}" summary "$REC/flight.lcmlog" --types "$TYPES" --json 2>&1); then
  rows_lqdg=$(($(wc -l <"$REC/sil/lqdg.csv") - 1)); rows_lqr=$(($(wc -l <"$REC/sil/lqr.csv") - 1))
  if check=$(printf '%s' "$sum" | "$PY" -c '
import json, sys
r = json.load(sys.stdin); want = {"lqdg": int(sys.argv[1]), "lqr": int(sys.argv[2])}
f = r["flights"]
assert [x["controllers"] for x in f] == [["lqdg"], ["lqr"]], [x["controllers"] for x in f]
for x in f:
    c = x["controllers"][0]
    assert x["truth"] == want[c], (c, x["truth"], want[c])
    assert x["first_step"] == 0 and x["last_step"] == x["telemetry"] - 1, x
    assert x["missing_steps"] == 0 and x["truth_missing_steps"] == 0 and x["duplicate_steps"] == 0, x
    assert x["dropped_records"] == 0 and x["events"].get("transition", 0) >= 2, x
assert r["not_in_log"] == 0 and r["publisher"]["records_dropped"] == 0, r
assert r["flights"][0]["flight_id"] < r["flights"][1]["flight_id"]
print("flights", len(f), "truth", [x["truth"] for x in f], "telemetry", [x["telemetry"] for x in f])
' "$rows_lqdg" "$rows_lqr" 2>&1); then echo "ok   summary: $check"
  else fail "summary --json does not describe the flights: $check"; fi
else
  fail "summary of the complete log exited non-zero: $sum"
fi
# A log with one telemetry message taken out (flight 1, step 1200): summary and csv say so.
"$PY" - "$REC/flight.lcmlog" "$WORK/gap.lcmlog" "$TYPES" <<'PY' || fail "could not write the log with a gap"
import sys
sys.path.insert(0, sys.argv[3])
import lcm, lqdg_lcm
src, dst = lcm.EventLog(sys.argv[1], "r"), lcm.EventLog(sys.argv[2], "w", overwrite=True)
first = None
for e in src:
    if e.channel == "LQDG_TELEMETRY":
        m = lqdg_lcm.telemetry_t.decode(e.data)
        first = first or m.flight_id
        if m.flight_id == first and m.step == 1200:
            continue
    dst.write_event(e.timestamp, e.channel, e.data)
dst.close()
PY
msg=$("$PY" "${TOOL[@]}" summary "$WORK/gap.lcmlog" --types "$TYPES" 2>&1); rc=$?
if [ $rc -eq 1 ] && [[ $msg == *"1 missing"* ]] && [[ $msg == *"1 published messages not in the log"* ]]; then
  echo "ok   summary of a log missing one step: exit 1, 1 missing, 1 not in the log"
else fail "summary of a log missing one step: exit $rc: $msg"; fi
expect_refusal "csv of a log missing one step" "1 telemetry steps missing (first 1200)" "$WORK/gap.lcmlog"
# A real rig's log has no truth: the CSVs keep every column, the truth ones empty, and
# plot_sil.py (run by Debian's python3 with python3-matplotlib, as lqdg-sil runs it) plots them.
"$PY" - "$REC/flight.lcmlog" "$WORK/notruth.lcmlog" <<'PY' || fail "could not write the log without truth"
import sys, lcm
src, dst = lcm.EventLog(sys.argv[1], "r"), lcm.EventLog(sys.argv[2], "w", overwrite=True)
for e in src:
    if e.channel != "LQDG_SIL_TRUTH":
        dst.write_event(e.timestamp, e.channel, e.data)
dst.close()
PY
out=$("$PY" "${TOOL[@]}" csv "$WORK/notruth.lcmlog" --types "$TYPES" --out "$WORK/notruth" 2>&1) ||
  fail "csv of a log without truth exited $?: $out"
if check=$("$PY" - "$REC/sil/lqdg.csv" "$WORK/notruth/lqdg.csv" <<'PY' 2>&1
import sys, pandas as pd
sil, rec = pd.read_csv(sys.argv[1]), pd.read_csv(sys.argv[2])
assert list(rec.columns) == list(sil.columns), "columns differ"
truth = ["roll", "pitch", "yaw", "p", "q", "r", "omega1", "omega2", "omega3", "omega4",
         "d_roll", "d_pitch", "d_yaw"]
assert rec[truth].isna().all().all(), "truth columns not empty"
other = [c for c in sil.columns if c not in truth]
pd.testing.assert_frame_equal(rec[other], sil[other])
print(len(rec), "rows, truth columns empty, the others equal lqdg-sil's")
PY
); then echo "ok   csv of a log without truth: $check"; else fail "csv of a log without truth: $check"; fi
if command -v /usr/bin/python3 >/dev/null && /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  if out=$(/usr/bin/python3 "$REPO/tools/python/plot_sil.py" "$WORK/notruth" --title recorded 2>&1) &&
     [ -s "$WORK/notruth/attitude.png" ] && [ -s "$WORK/notruth/rotors.png" ]; then
    echo "ok   plot_sil.py plots the recorded flights without truth"
  else fail "plot_sil.py on the CSVs without truth: $out"; fi
else
  echo "note: no Debian python3-matplotlib: plot_sil.py not tried"
fi
[ $status -eq 0 ] && echo "PASS"
exit $status
