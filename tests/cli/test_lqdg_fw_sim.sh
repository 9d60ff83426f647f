#!/usr/bin/env bash
# lqdg-fw --sim-rig end to end (ctest "cli_lqdg_fw_sim"): the firmware binary, its real-time
# loop thread and its console, flying the SIL's rig over the in-memory bus on this CAN-less
# host, and its option checks.
#   usage: test_lqdg_fw_sim.sh <lqdg-fw> <config/rig.toml> <scratch directory>
# The flight: held at roll 10, pitch -8 degrees; --arm-after arms it; the rig is released at
# hover speed; 3 s after the release the AHRS falls silent. Checked: it armed, was released,
# levelled within 1.5 degree from 1.5 s after the release (the loop's status lines, twice a
# second), went ARMED -> FAILSAFE (ahrs_stale), the in-memory bus dropped nothing, and the
# summary has the simulated rig's block.
# Real time on a shared machine: the copy of the config widens the timing limits to 0.25 s (as
# the VM flight does), and a flight with more than 5 % of its steps overrun is flown again; a
# second slow one reports the test skipped (77) with the figure.
set -u
FW=${1:?lqdg-fw}
CONFIG=${2:?config/rig.toml}
WORK=${3:?scratch directory}
mkdir -p "$WORK"
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"

# Option checks first (no flight).
"$FW" --sim-rig --can vcan0 --no-lcm --duration 0.1 >/dev/null 2>"$WORK/err"; rc=$?
check "--sim-rig with --can is refused" test "$rc" -ne 0
check "... saying the two exclude each other" grep -qi "excludes" "$WORK/err"
"$FW" --sim-initial roll:10 --no-lcm --duration 0.1 >/dev/null 2>"$WORK/err"; rc=$?
check "--sim-initial without --sim-rig is refused" test "$rc" -ne 0
"$FW" --sim-rig --sim-initial tilt:3 --no-lcm --duration 0.1 >/dev/null 2>"$WORK/err"; rc=$?
check "--sim-initial tilt:3 exits 2" test "$rc" -eq 2
check "... showing the form" grep -q "expected AXIS:DEGREES" "$WORK/err"
"$FW" --sim-rig --sim-initial roll:120 --no-lcm --duration 0.1 >/dev/null 2>"$WORK/err"; rc=$?
check "--sim-initial roll:120 exits 2" test "$rc" -eq 2
"$FW" --sim-rig --sim-ahrs-stop -1 --no-lcm --duration 0.1 >/dev/null 2>"$WORK/err"; rc=$?
check "--sim-ahrs-stop -1 is refused" test "$rc" -ne 0
"$FW" --help >"$WORK/help" 2>&1
check "--help names --sim-rig" grep -q -- "--sim-rig" "$WORK/help"

sed -e 's/^loop_late_s = [0-9.]*/loop_late_s = 0.25/' \
    -e 's/^ahrs_timeout_s = [0-9.]*/ahrs_timeout_s = 0.25/' \
    -e 's/^esc_timeout_s = [0-9.]*/esc_timeout_s = 0.25/' \
    -e 's/^ahrs_max_age_s = [0-9.]*/ahrs_max_age_s = 0.25/' "$CONFIG" >"$WORK/rig.toml"

fly() {  # one flight; sets verdict (pass, slow, fail)
  "$FW" --config "$WORK/rig.toml" --sim-rig --no-lcm --rt-priority 0 --no-mlock \
    --sim-initial roll:10 --sim-initial pitch:-8 --sim-ahrs-stop 3 --arm-after 0.3 \
    --status-period 0.5 --duration 7.5 >"$WORK/summary.json" 2>"$WORK/log"
  fw_rc=$?
  steps=$(sed -n 's/.*"steps": \([0-9]*\).*/\1/p' "$WORK/summary.json")
  overruns=$(sed -n 's/.*"overruns": \([0-9]*\), "max_lateness.*/\1/p' "$WORK/summary.json")
  if [[ -n $steps && -n $overruns ]] && ((overruns * 20 > steps)); then
    verdict=slow why="the loop overran in $overruns of $steps steps"
    return
  fi
  verdict=judged
}
for attempt in 1 2; do
  fly
  [[ $verdict == slow ]] || break
  echo "flight $attempt not judged: $why"
done
if [[ $verdict == slow ]]; then
  echo "SKIPPED: this machine did not keep real time in two flights ($why)"
  exit 77
fi
echo "--- log"; grep -v ' lqdg roll ' "$WORK/log"
echo "--- summary"; cat "$WORK/summary.json"
check "the sim flight exits 0" test "$fw_rc" -eq 0
check "it armed" grep -q '"armed": true' "$WORK/summary.json"
check "the rig was released" grep -q '"sim_rig": {"released": true' "$WORK/summary.json"
check "the in-memory bus dropped nothing" grep -q '"bus_dropped": 0' "$WORK/summary.json"
check "the summary says the bus is the simulated one" grep -q '"bus": "sim"' "$WORK/summary.json"
check "the AHRS went silent" grep -q '"ahrs_silent": true' "$WORK/summary.json"
check "ARMED -> FAILSAFE (ahrs_stale)" grep -q 'ARMED -> FAILSAFE (ahrs_stale)' "$WORK/log"
release=$(sed -n 's/^lqdg-fw: *\([0-9.]*\) s  sim rig: rotors at hover speed.*/\1/p' "$WORK/log")
check "the log has the release" test -n "$release"
# Levelled: the status lines while ARMED, 1.5 s after the release and before the AHRS stops.
level() {
  awk -v a="${release:-1e9}" '
    $4 == "ARMED" && $6 == "roll" && $2 >= a + 1.5 && $2 < a + 3 {
      r = $7 < 0 ? -$7 : $7; p = $9 < 0 ? -$9 : $9; if (p > r) r = p; if (r > m) m = r; n++ }
    END { printf "level hold: max |roll|,|pitch| %.3f deg over %d status lines\n", m, n
          exit !(n >= 2 && m < 1.5) }' "$WORK/log"
}
check "levelled within 1.5 degree" level
finish
