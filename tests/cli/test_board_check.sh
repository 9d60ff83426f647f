#!/usr/bin/env bash
# tools/board-check (ctest "cli_board_check"): its option checks, and a 3 s run of cyclictest
# beside lqdg-fw --sim-rig on this machine: both distributions and the ratio are printed, the
# exit code says measured (0 within the goal, 1 over it; which one is this machine's business,
# so either passes here). No real-time privilege or no cyclictest: skipped (77).
#   usage: test_board_check.sh <tools/board-check> <lqdg-fw> <scratch directory>
set -u
BC=${1:?board-check}
FW=${2:?lqdg-fw}
WORK=${3:?scratch directory}
mkdir -p "$WORK"
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"

bash "$BC" --duration 0 --fw "$FW" >/dev/null 2>"$WORK/err"; rc=$?
check "--duration 0 exits 2" test "$rc" -eq 2
check "... naming the range" grep -q '1..3600' "$WORK/err"
bash "$BC" --priority 100 --fw "$FW" >/dev/null 2>"$WORK/err"; rc=$?
check "--priority 100 exits 2" test "$rc" -eq 2
bash "$BC" --goal -1 --fw "$FW" >/dev/null 2>"$WORK/err"; rc=$?
check "--goal -1 exits 2" test "$rc" -eq 2
bash "$BC" --bogus >/dev/null 2>"$WORK/err"; rc=$?
check "an unknown option exits 2" test "$rc" -eq 2
bash "$BC" --fw /nonexistent/lqdg-fw --duration 1 >/dev/null 2>"$WORK/err"; rc=$?
check "a missing lqdg-fw exits 3" test "$rc" -eq 3
bash "$BC" --help >"$WORK/help"; rc=$?
check "--help exits 0 and lists the exit codes" bash -c "test $rc -eq 0 && grep -q 'Exit codes' '$WORK/help'"

if ! command -v cyclictest >/dev/null || ((EUID != 0)); then
  echo "SKIPPED: the side-by-side run needs cyclictest (rt-tests) and root for SCHED_FIFO"
  finish || exit 1
  exit 77
fi
bash "$BC" --fw "$FW" --duration 3 --out "$WORK/out" >"$WORK/report" 2>&1; rc=$?
cat "$WORK/report"
check "measured (exit 0 or 1)" test "$rc" -le 1
check "the report has cyclictest's distribution" \
  grep -Eq '^cyclictest +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[1-9][0-9]*$' "$WORK/report"
check "the report has the loop's distribution" \
  grep -Eq '^lqdg-fw loop +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[1-9][0-9]* \(overruns [0-9]+\)$' "$WORK/report"
check "and the ratios" grep -Eq '^ratio loop / cyclictest +([0-9.]+|-) +([0-9.]+|-)' "$WORK/report"
check "cyclictest ran at the loop's period (2000 µs)" grep -q -- '-i 2000 -D 3' "$WORK/report"
check "both at the same priority" grep -q -- '--rt-priority 80 ' "$WORK/report"
finish
