#!/usr/bin/env bash
# The firmware's programs on a host without CAN (registered as ctest "cli_lqdg_fw"):
#   usage: test_lqdg_fw.sh <lqdg-fw> <lqdg-rig-sim> <lqdg-cmd> <scratch directory>
# They must refuse, with the reason and a distinct exit status, whatever they cannot do: no
# SocketCAN here (or no such interface on a machine with CAN), a bad config, a bad option.
# Flying is checked in the VM (vm_flight).
set -u
FW=${1:?lqdg-fw}
RIG=${2:?lqdg-rig-sim}
CMD=${3:?lqdg-cmd}
WORK=${4:?scratch directory}
mkdir -p "$WORK"
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"
no_can() { grep -qE "no SocketCAN|no network interface 'lqdgnone0'" "$1"; }

"$FW" --help >"$WORK/help" 2>&1; rc=$?
check "lqdg-fw --help exits 0" test "$rc" -eq 0
check "lqdg-fw --help names --can and --arm-after" grep -q -- "--arm-after" "$WORK/help"

"$FW" --no-lcm --can lqdgnone0 >"$WORK/out" 2>"$WORK/err"; rc=$?
check "lqdg-fw without the interface exits 3" test "$rc" -eq 3
check "lqdg-fw says why it cannot open the bus" no_can "$WORK/err"

printf '[loop]\nperiod_s = -1\n' >"$WORK/bad.toml"
"$FW" --no-lcm --config "$WORK/bad.toml" >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw with a bad config exits 2" test "$rc" -eq 2
check "lqdg-fw names the config problem" grep -q "lqdg-fw: " "$WORK/err"

"$FW" --no-lcm --controller pid >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw --controller pid exits 2" test "$rc" -eq 2
check "lqdg-fw lists the controllers" grep -q "expected lqdg, lqir, lqr or none" "$WORK/err"

"$FW" --lcm-url 'bogus://nowhere' --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw with an unusable LCM URL exits 3" test "$rc" -eq 3
check "lqdg-fw names the URL" grep -q "bogus://nowhere" "$WORK/err"

"$RIG" --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-rig-sim without the interface exits 3" test "$rc" -eq 3
check "lqdg-rig-sim says why" no_can "$WORK/err"
"$RIG" --initial tilt:3 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-rig-sim --initial tilt:3 exits 2" test "$rc" -eq 2
check "lqdg-rig-sim shows the form" grep -q "expected AXIS:DEGREES, e.g. roll:10" "$WORK/err"

"$CMD" --lcm-url memq:// arm; rc=$?
check "lqdg-cmd arm publishes (memq)" test "$rc" -eq 0
"$CMD" --lcm-url memq:// setpoint roll:5 pitch:-2.5; rc=$?
check "lqdg-cmd setpoint publishes (memq)" test "$rc" -eq 0
"$CMD" --lcm-url memq:// setpoint roll:five 2>"$WORK/err"; rc=$?
check "lqdg-cmd setpoint roll:five exits 2" test "$rc" -eq 2
check "lqdg-cmd says what a setpoint looks like" grep -q "roll:DEG" "$WORK/err"
"$CMD" --lcm-url memq:// controller pid 2>"$WORK/err"; rc=$?
check "lqdg-cmd controller pid exits 2" test "$rc" -eq 2
"$CMD" --lcm-url memq:// 2>/dev/null; rc=$?
check "lqdg-cmd without a command fails" test "$rc" -ne 0

finish
