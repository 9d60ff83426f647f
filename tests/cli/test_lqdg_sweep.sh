#!/usr/bin/env bash
# End-to-end tests of lqdg-sweep's command line (registered as ctest "cli_lqdg_sweep"): every
# numeric flag refuses NaN, the infinities, values out of its range and (integers) fractions
# with exit 2 and the flag's name, --help states each range, and a small sweep flies on the
# number of threads asked for. The sweep's numbers are tests/sil/test_sweep.cpp's.
#   usage: test_lqdg_sweep.sh <lqdg-sweep> <scratch directory>
set -u
BIN=${1:?lqdg-sweep binary}
WORK=${2:?scratch directory}
rm -rf "$WORK"
mkdir -p "$WORK"
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"

refused() {  # refused FLAG VALUE: exit 2, the flag named on stderr, nothing written
  local out="$WORK/refused"
  rm -rf "$out"
  "$BIN" "$1" "$2" --draws 1 --no-plots -q --out "$out" >"$WORK/r.out" 2>"$WORK/r.err"
  local rc=$?
  [[ $rc -eq 2 ]] && grep -qF -- "$1" "$WORK/r.err" && [[ ! -e "$out" ]]
}
for v in nan NaN inf -inf 1e999 0 -1 10001; do
  for f in --settle-s --overshoot-pct --sse-mrad; do check "$f $v refused" refused "$f" "$v"; done
done
for v in nan inf -1 10001 abc; do check "--peak-mrad $v refused" refused --peak-mrad "$v"; done
for v in 0 1000001 1.5 1e3 nan -3; do check "--draws $v refused" refused --draws "$v"; done
for v in 1025 -1 0.5 inf; do check "--threads $v refused" refused --threads "$v"; done
for v in 1001 -1 2.5; do check "--worst $v refused" refused --worst "$v"; done
for v in -1 1.5 nan 9223372036854775808; do check "--seed $v refused" refused --seed "$v"; done

"$BIN" --help >"$WORK/help" 2>&1
rc=$?
check "--help exits 0" test "$rc" -eq 0
check "--help: --draws range" grep -qE -- '--draws .*\[1, 1000000\]' "$WORK/help"
check "--help: --threads range" grep -qE -- '--threads .*\[0, 1024\]' "$WORK/help"
check "--help: --settle-s range and unit" grep -qE -- '--settle-s .*\(0, 10000\] s' "$WORK/help"
check "--help: --peak-mrad range" grep -qE -- '--peak-mrad .*\[0, 10000\] mrad' "$WORK/help"

# A small sweep on two threads: both fly (run.json), the bytes are the one-thread run's.
"$BIN" --draws 2 --controller lqdg,lqr --threads 2 --settle-s 3 --no-plots -q --out "$WORK/t2"
rc2=$?
"$BIN" --draws 2 --controller lqdg,lqr --threads 1 --settle-s 3 --no-plots -q --out "$WORK/t1"
rc1=$?
check "sweeps exit 0" test "$rc1" -eq 0 -a "$rc2" -eq 0
check "run.json: two worker threads" grep -qE '"threads": 2\b' "$WORK/t2/run.json"
check "run.json: one worker thread" grep -qE '"threads": 1\b' "$WORK/t1/run.json"
check "same sweep.json for 1 and 2 threads" cmp -s "$WORK/t1/sweep.json" "$WORK/t2/sweep.json"

finish
