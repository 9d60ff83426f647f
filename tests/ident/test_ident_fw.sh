#!/usr/bin/env bash
# The identification flight on the firmware's command path (ctest "ident_fw"; issue 14):
# lqdg-fw --sim-rig (the SIL's rig inside the firmware, in real time) takes authenticated
# commands from `lqdg-cmd hold --arm --excite ...`, which streams the chirps as setpoints at
# 50 Hz from the first answer that reports ARMED; a recorder writes the LCM log, and lqdg-ident
# identifies the rig from it (the ESCs' rpm, the measured rates). Inside a private network
# namespace. Checks: the excitation ran to its end while ARMED, every command was accepted,
# lqdg-ident identifies all three axes and predicts the flight (fit >= 80 %), and the inertias
# come back within 10 % (the real-time loop on a shared CI machine has late steps that the
# model's fixed step does not have; docs/identification.md). Then lqdg-cmd's refusals of an
# excitation out of range (exit 2, before anything is sent).
#   usage: test_ident_fw.sh <lqdg-fw> <lqdg-cmd> <lqdg-lcm-logcheck> <types dir> <scratch>
# Exit 77 (skipped) without a network namespace or a Python with lqdg-ident's packages (a
# failure when $LQDG_PYTHON names one without them: tests/support/python.sh).
set -u
FW=${1:?lqdg-fw}
CMD=${2:?lqdg-cmd}
CHECK=${3:?lqdg-lcm-logcheck}
TYPES=${4:?types dir}
WORK=${5:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=../support/python.sh
source "$REPO/tests/support/python.sh"
require_python "$REPO" numpy scipy matplotlib tomlkit lcm
if why=$(unshare -n true 2>&1); then ns=(unshare -n)
elif unshare -rn true 2>/dev/null; then ns=(unshare -rn)
else echo "SKIPPED: cannot make a network namespace (${why:-failed})"; exit 77
fi
rm -rf "$WORK"
mkdir -p "$WORK/state"
status=0
fail() { echo "FAIL $*"; status=1; }
# refusals first: nothing is sent, no firmware needed
for bad in "roll:chirp:2:0.1-3@1:10|f1_hz: at 3 Hz a 2 deg chirp slews at 37.6991 deg/s" \
           "roll:prbs:2:0.1@1:10|bit_s: 0.1 s is shorter than the 0.2 s" \
           "roll:chirp:12:0.1-0.2@1:10|amplitude_deg: must be in (0, 10] deg" \
           "tilt:chirp:2:0.1-1@1|expected AXIS:chirp:AMPLITUDE_DEG:F0-F1@START"; do
  arg=${bad%%|*} want=${bad#*|}
  "$CMD" --insecure --lcm-url 'udpm://239.255.76.67:7667?ttl=0' hold --excite "$arg" >"$WORK/out" 2>&1
  rc=$?
  { [ $rc -eq 2 ] && grep -qF -- "$want" "$WORK/out"; } || { fail "--excite $arg: exit $rc"; cat "$WORK/out"; }
done
"$CMD" --insecure hold --rate 10 --excite roll:chirp:2:0.1-1.5@1:10 >"$WORK/out" 2>&1
grep -qF "a 1.5 Hz chirp needs at least 30 setpoints per second (--rate 10)" "$WORK/out" ||
  { fail "--rate 10 with a 1.5 Hz chirp"; cat "$WORK/out"; }
# a loaded machine makes late steps and late AHRS samples without RT priority: FAILSAFE only
# beyond 0.2 s (0.5 s for the ESCs)
sed -e 's/^loop_late_s = 0.01 /loop_late_s = 0.2  /' -e 's/^ahrs_timeout_s = 0.02 /ahrs_timeout_s = 0.2  /' \
    -e 's/^esc_timeout_s = 0.1 /esc_timeout_s = 0.5 /' \
    "$REPO/config/rig.toml" >"$WORK/rig.toml"
[ "$(grep -c '^loop_late_s = 0.2 \|^ahrs_timeout_s = 0.2 \|^esc_timeout_s = 0.5 ' "$WORK/rig.toml")" = 3 ] ||
  { echo "FAIL: cannot relax the failsafe times"; exit 1; }
"$CMD" keygen --out "$WORK/key" >/dev/null 2>&1 || { echo "FAIL: keygen"; exit 1; }
URL='udpm://239.255.76.67:7667?ttl=0'
export FW CMD CHECK WORK URL
"${ns[@]}" bash -c '
  set -u
  ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 90
  "$CHECK" record --url "$URL" --out "$WORK/fw.lcmlog" --timeout-s 60 --ready "$WORK/ready" \
      >"$WORK/record.out" 2>&1 &
  rec=$!
  for _ in $(seq 200); do [ -e "$WORK/ready" ] && break; sleep 0.05; done
  "$FW" --sim-rig --config "$WORK/rig.toml" --key-file "$WORK/key" --counter-file "$WORK/counters" \
      --lcm-url "$URL" --no-mlock --rt-priority 0 --duration 21 --status-period 0 >"$WORK/fw.out" 2>&1 &
  fw=$!
  sleep 1
  "$CMD" --key-file "$WORK/key" --state-dir "$WORK/state" --lcm-url "$URL" hold --arm \
      --duration 18 --status-period 5 --config "$WORK/rig.toml" \
      --excite roll:chirp:2:0.1-1.5@0.5:12 --excite pitch:chirp:2:0.12-1.4@0.5:12 \
      --excite yaw:chirp:2:0.15-1.3@0.5:12 >"$WORK/cmd.out" 2>&1
  cmd_rc=$?
  wait $fw; fw_rc=$?
  wait $rec; rec_rc=$?
  echo "lqdg-cmd (exit $cmd_rc):"; sed "s/^/  /" "$WORK/cmd.out"
  echo "lqdg-fw (exit $fw_rc):"; grep -v "^{" "$WORK/fw.out" | sed "s/^/  /"
  echo "recorder (exit $rec_rc):"; sed "s/^/  /" "$WORK/record.out"
  [ $cmd_rc -eq 0 ] && [ $fw_rc -eq 0 ] && [ $rec_rc -eq 0 ]
'
rc=$?
[ $rc -eq 0 ] || { echo "FAIL: the flight (exit $rc)"; exit 1; }
grep -qF "excitation done after" "$WORK/cmd.out" || fail "the excitation did not run to its end"
grep -qF "disarm: accepted: disarm_command" "$WORK/cmd.out" || fail "the flight did not end ARMED"
export PYTHONPATH="$REPO/tools/python${PYTHONPATH:+:$PYTHONPATH}"
"$PY" -m lqdg_ident "$WORK/fw.lcmlog" --config "$WORK/rig.toml" --types "$TYPES" \
    --json "$WORK/r.json" 2>"$WORK/ident.err"
rc=$?
sed 's/^/  /' "$WORK/ident.err"
[ $rc -eq 0 ] || fail "lqdg-ident exits $rc"
"$PY" - "$WORK" <<'PY' || status=1
import json, sys, tomllib, pathlib
w = pathlib.Path(sys.argv[1])
cfg = tomllib.loads((w / "rig.toml").read_text())
fw = json.loads([l for l in (w / "fw.out").read_text().splitlines() if l.startswith("{")][-1])
r = json.loads((w / "r.json").read_text())
bad = []
c = fw["commands"]
if c["refused"] or c["accepted_by_kind"].get("setpoint", 0) < 500:
    bad.append(f"commands: {c}")
if len(r["axes"]) != 3:
    bad.append(f"not identified: {r['not_identified']}")
for row, k in zip(r["axes"], ("ixx", "iyy", "izz")):
    err = row["inertia"] / cfg["rig"][k] - 1
    print(f"{row['axis']}: inertia {100 * err:+.2f} %, fit rate {row['fit_rate_pct']:.1f} %")
    if abs(err) > 0.10 or row["fit_rate_pct"] < 80:
        bad.append(f"{row['axis']} not recovered")
for b in bad:
    print("FAIL", b)
sys.exit(1 if bad else 0)
PY
exit $status
