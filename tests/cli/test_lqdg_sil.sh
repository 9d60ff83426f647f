#!/usr/bin/env bash
# End-to-end tests of the lqdg-sil executable (registered as ctest "cli_lqdg_sil").
#   usage: test_lqdg_sil.sh <lqdg-sil> <scratch directory>
# The flights' numbers are checked in tests/sil/test_sil.cpp; this checks the program: defaults,
# options, outputs, plots, errors and exit status. Every check runs; fails at the end if any did.
set -u
BIN=${1:?lqdg-sil binary}
WORK=${2:?scratch directory}
rm -rf "$WORK"
mkdir -p "$WORK"
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"
nolcm=()
if "$BIN" --help 2>&1 | grep -q -- '--no-lcm'; then nolcm=(--no-lcm); fi

# The default scenario, all three controllers, short.
out=$(cd "$WORK" && "$BIN" "${nolcm[@]}" --duration 6 2>"$WORK/err"); rc=$?
check "default scenario exits 0" test "$rc" -eq 0
check "prints the scenario" grep -qF 'scenario level-hold-disturbance' <<<"$out"
check "comparison table has every controller" \
  bash -c 'grep -qE "^lqdg +roll" <<<"$1" && grep -qE "^lqir +roll" <<<"$1" && grep -qE "^lqr +roll" <<<"$1"' _ "$out"
check "reports the real-time factor" grep -qE 'x real time' <<<"$out"
for c in lqdg lqir lqr; do
  check "$c.csv written in ./sil-out" test -s "$WORK/sil-out/$c.csv"
done
check "metrics.json written" test -s "$WORK/sil-out/metrics.json"
check "run.json written" grep -qF '"realtime_factor"' "$WORK/sil-out/run.json"
check "metrics.json has only controllers at the top" \
  bash -c 'grep -E "^  \"" "$1" | grep -vqE "^  \"(lqdg|lqir|lqr)\"" && exit 1 || exit 0' _ "$WORK/sil-out/metrics.json"
check "metrics.json has the documented keys" \
  grep -qF '"steady_state_error_rad"' "$WORK/sil-out/metrics.json"
check "CSV header" bash -c 'head -1 "$1" | grep -q "^t,roll,pitch,yaw,p,q,r,"' _ "$WORK/sil-out/lqdg.csv"
check "CSV has 6 s of 2 ms rows" test "$(($(wc -l <"$WORK/sil-out/lqdg.csv") - 1))" -eq 3001
py=python3
[[ -x /usr/bin/python3 ]] && py=/usr/bin/python3
if "$py" -c 'import matplotlib' 2>/dev/null; then
  for p in attitude rotors compare; do
    check "$p.png is a PNG" bash -c 'head -c 8 "$1" | od -An -tx1 | grep -q "89 50 4e 47"' _ "$WORK/sil-out/$p.png"
  done
else
  echo "skip plots: python3-matplotlib is not installed"
fi

# Command-line scenario pieces, one controller, another directory, no plots.
out=$("$BIN" "${nolcm[@]}" --controller lqdg --initial pitch:5 --setpoint roll:3@1 \
  --disturbance roll:impulse:0.01@2:0.01 --duration 3 --seed 4 --out "$WORK/one" --no-plots -q 2>&1); rc=$?
check "CLI scenario exits 0" test "$rc" -eq 0
check "--quiet prints nothing" test -z "$out"
check "only lqdg.csv" bash -c 'test -s "$1/lqdg.csv" && test ! -e "$1/lqr.csv" && test ! -e "$1/attitude.png"' _ "$WORK/one"
check "setpoint column follows --setpoint" \
  bash -c 'awk -F, "NR == 2002 { exit !(\$14 > 0.0523 && \$14 < 0.0524) }" "$1"' _ "$WORK/one/lqdg.csv"

# Each shipped scenario flies whole (12 s simulated, well under a second of wall time).
for s in setpoint-steps sine-disturbance random-disturbance; do
  "$BIN" "${nolcm[@]}" --scenario "$(dirname "$0")/../../sil/scenarios/$s.toml" \
    --controller lqdg --no-plots -q --out "$WORK/$s"; rc=$?
  check "shipped scenario $s flies" test "$rc" -eq 0
done
# Cut short so that an event would never be flown: refused with the event and the reason.
"$BIN" "${nolcm[@]}" --scenario "$(dirname "$0")/../../sil/scenarios/random-disturbance.toml" \
  --duration 2 --controller lqdg --no-plots -q --out "$WORK/cut" 2>"$WORK/cut.err"; rc=$?
check "an event after --duration: exit 2" test "$rc" -eq 2
check "an event after --duration: named" \
  grep -qF 'disturbance[3].t_s: starts at 6 s, not before the end of the flight' "$WORK/cut.err"

# Errors: exit 2 with the reason.
"$BIN" "${nolcm[@]}" --initial tilt:5 --out "$WORK/x" >/dev/null 2>"$WORK/err"; rc=$?
check "bad --initial: exit 2" test "$rc" -eq 2
check "bad --initial: says why" grep -qF 'expected AXIS:DEGREES' "$WORK/err"
"$BIN" "${nolcm[@]}" --disturbance pitch:kick:1@1 --out "$WORK/x" >/dev/null 2>"$WORK/err"; rc=$?
check "bad --disturbance: exit 2" test "$rc" -eq 2
"$BIN" "${nolcm[@]}" --scenario "$WORK/none.toml" --out "$WORK/x" >/dev/null 2>"$WORK/err"; rc=$?
check "missing scenario: exit 2" test "$rc" -eq 2
check "missing scenario: named" grep -qF 'none.toml: cannot read scenario file: no such file' "$WORK/err"
printf '[rig]\nixx = 1\n' >"$WORK/bad.toml"
"$BIN" "${nolcm[@]}" --config "$WORK/bad.toml" --out "$WORK/x" >/dev/null 2>"$WORK/err"; rc=$?
check "bad config: exit 2" test "$rc" -eq 2
"$BIN" "${nolcm[@]}" --controller pid --out "$WORK/x" >/dev/null 2>"$WORK/err"; rc=$?
check "bad controller: exit 2" test "$rc" -eq 2
"$BIN" --help >"$WORK/help" 2>&1; rc=$?
check "--help exits 0" test "$rc" -eq 0
check "--help lists --disturbance" grep -qF -- '--disturbance' "$WORK/help"

finish
