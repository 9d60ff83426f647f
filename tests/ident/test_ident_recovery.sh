#!/usr/bin/env bash
# ctest "ident_sil_recovery": tools/scripts/ident-validate.sh --quick (two perturbed rigs,
# half-length flights): their inertias within 3 % and rotor time constants within 10 % of the
# true values, and the default scenario flown with gains from the identified config: both with
# the config's weights and with the weights lqdg-ident writes by default (x (I_cfg/I_id)^2,
# keeping the designed closed loop), each closer to the nominal flight's metrics than the
# config's gains on the true rig, and the default one within 1 percentage point of the
# redesign from the true values (a perfect identification). The recovery is checked by
# lqdg_ident.silcheck against the [plant] the SIL flew, not against numbers kept here.
#   usage: test_ident_recovery.sh <lqdg-sil> <scratch directory>
# Exit 77 (skipped) without a Python with lqdg-ident's packages ($LQDG_PYTHON or .venv; a
# failure when $LQDG_PYTHON names one without them: tests/support/python.sh).
set -u
SIL=${1:?lqdg-sil}
WORK=${2:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=../support/python.sh
source "$REPO/tests/support/python.sh"
require_python "$REPO" numpy scipy matplotlib tomlkit
rm -rf "$WORK"
export PYTHONPATH="$REPO/tools/python${PYTHONPATH:+:$PYTHONPATH}"
"$PY" -m lqdg_ident.silcheck --sil "$SIL" --out "$WORK" --quick
rc=$?
[ $rc -eq 0 ] || { echo "FAIL: silcheck exits $rc (log: $WORK/silcheck.log)"; tail -20 "$WORK/silcheck.log"; }
# the closed loop ran for every case and both redesigns moved toward the nominal metrics; the
# scaled weights are in the merged config lqdg-ident wrote
"$PY" - "$WORK/recovery.json" <<'PY' || rc=1
import json, sys
res = json.load(open(sys.argv[1]))
bad = []
for e in res:
    c = e.get("closed_loop")
    if c is None:
        bad.append(f"{e['case']}: no closed-loop flights")
        continue
    for k, what in (("distance_redesigned", "weights kept"), ("distance_scaled", "weights scaled")):
        ok = c[k] < c["distance_mismatched"]
        print(f"{e['case']}: {what} {100 * c[k]:.1f} % vs the config's gains "
              f"{100 * c['distance_mismatched']:.1f} %: {'closer' if ok else 'NOT closer'}")
        if not ok:
            bad.append(f"{e['case']}: {what}")
    # the identified config (weights scaled) flies as the config built from the true values
    gap = abs(c["distance_scaled"] - c["distance_true"])
    print(f"{e['case']}: identified {100 * c['distance_scaled']:.1f} % vs true values "
          f"{100 * c['distance_true']:.1f} %: {'within' if gap <= 0.01 else 'NOT within'} 1 point")
    if not gap <= 0.01:
        bad.append(f"{e['case']}: identified vs true-values redesign {100 * gap:.2f} points apart")
    if set(c.get("weights", {})) != {"roll", "pitch", "yaw"}:
        bad.append(f"{e['case']}: lqdg-ident scaled the weights of {sorted(c.get('weights', {}))}")
print("redesign closer to nominal:", "all" if not bad else f"not for {bad}")
sys.exit(1 if bad or len(res) != 2 else 0)
PY
exit $rc
