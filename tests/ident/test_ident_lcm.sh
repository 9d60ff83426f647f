#!/usr/bin/env bash
# lqdg-ident on an LCM log (ctest "ident_lcm"; issue 14): a --realtime SIL identification
# flight (12 s, chirps on every axis) is recorded from multicast inside a private network
# namespace (as lcm_sil_log_join does), and lqdg-ident reads the log through lqdg_log's reader
# with the rotor speeds the ESCs report (telemetry_t.esc_rpm, 50 Hz, integer rpm), not the
# SIL's truth. The inertias and the rotor time constant must come back within 3 % / 10 %.
#   usage: test_ident_lcm.sh <lqdg-lcm-logcheck> <lqdg-sil> <generated Python types dir> <scratch>
# Exit 77 (skipped) without a network namespace or a Python with lqdg-ident's packages (a
# failure when $LQDG_PYTHON names one without them: tests/support/python.sh).
set -u
CHECK=${1:?lqdg-lcm-logcheck}
SIL=${2:?lqdg-sil}
TYPES=${3:?types dir}
WORK=${4:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=../support/python.sh
source "$REPO/tests/support/python.sh"
require_python "$REPO" numpy scipy matplotlib tomlkit lcm
if ! command -v unshare >/dev/null || ! command -v ip >/dev/null; then
  echo "SKIPPED: needs unshare (util-linux) and ip (iproute2)"; exit 77
fi
if why=$(unshare -n true 2>&1); then ns=(unshare -n)
elif unshare -rn true 2>/dev/null; then ns=(unshare -rn)
else echo "SKIPPED: cannot make a network namespace (${why:-failed})"; exit 77
fi
rm -rf "$WORK"
mkdir -p "$WORK/sil"
printf '[scenario]\nname = "ident"\nduration_s = 12.0\n' >"$WORK/ident.toml"
URL='udpm://239.255.76.67:7667?ttl=0'
export CHECK SIL WORK URL
"${ns[@]}" bash -c '
  set -u
  ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 90
  "$CHECK" record --url "$URL" --out "$WORK/flight.lcmlog" --timeout-s 60 --ready "$WORK/ready" \
      >"$WORK/record.out" 2>&1 &
  rec=$!
  for _ in $(seq 200); do [ -e "$WORK/ready" ] && break; sleep 0.05; done
  [ -e "$WORK/ready" ] || { echo "recorder never ready"; kill $rec; exit 91; }
  "$SIL" --realtime --controller lqdg --duration 12 --no-plots -q --lcm-url "$URL" \
      --scenario "$WORK/ident.toml" --out "$WORK/sil" \
      --excitation roll:chirp:2:0.1-1.5@0.5:11 --excitation pitch:chirp:2:0.12-1.4@0.5:11 \
      --excitation yaw:chirp:2:0.15-1.3@0.5:11 >"$WORK/sil.out" 2>&1
  sil_rc=$?
  wait $rec
  rec_rc=$?
  echo "lqdg-sil (exit $sil_rc):"; sed "s/^/  /" "$WORK/sil.out"
  echo "recorder (exit $rec_rc):"; sed "s/^/  /" "$WORK/record.out"
  [ $sil_rc -eq 0 ] && [ $rec_rc -eq 0 ]
'
rc=$?
case $rc in
  0) ;;
  90) echo "FAIL: could not set up loopback multicast in the namespace"; exit 1 ;;
  *) echo "FAIL: recording (exit $rc)"; exit 1 ;;
esac
export PYTHONPATH="$REPO/tools/python${PYTHONPATH:+:$PYTHONPATH}"
"$PY" -m lqdg_ident "$WORK/flight.lcmlog" --types "$TYPES" --json "$WORK/r.json" \
    --write-config "$WORK/patch.toml" 2>"$WORK/ident.err"
rc=$?
sed 's/^/  /' "$WORK/ident.err"
[ $rc -eq 0 ] || { echo "FAIL: lqdg-ident on the log exits $rc"; exit 1; }
"$PY" - "$WORK" "$REPO/config/rig.toml" <<'PY'
import json, sys, tomllib, pathlib
w = pathlib.Path(sys.argv[1])
cfg = tomllib.loads(pathlib.Path(sys.argv[2]).read_text())
r = json.loads((w / "r.json").read_text())
bad = []
if not r["rotors"]["measured"]:
    bad.append("the ESC rpm reports were not used")
for row, k in zip(r["axes"], ("ixx", "iyy", "izz")):
    err = row["inertia"] / cfg["rig"][k] - 1
    terr = row["rotor_tau_s"] / cfg["design"]["rotor_tau_s"] - 1
    print(f"{row['axis']}: inertia {100 * err:+.2f} %, rotor tau {100 * terr:+.2f} %")
    if abs(err) > 0.03 or abs(terr) > 0.10:
        bad.append(f"{row['axis']} not recovered")
if len(r["axes"]) != 3:
    bad.append(f"axes {r['not_identified']}")
for b in bad:
    print("FAIL", b)
sys.exit(1 if bad else 0)
PY
