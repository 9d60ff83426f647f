#!/usr/bin/env bash
# ctest "ident_sil_recovery": tools/scripts/ident-validate.sh --quick (two perturbed rigs,
# half-length flights): their inertias within 3 % and rotor time constants within 10 % of the
# true values, and the default scenario flown with gains from the identified config. The
# recovery is checked by lqdg_ident.silcheck against the [plant] the SIL flew, not against
# numbers kept here.
#   usage: test_ident_recovery.sh <lqdg-sil> <scratch directory>
# Exit 77 (skipped) without a Python with lqdg-ident's packages ($LQDG_PYTHON or .venv).
set -u
SIL=${1:?lqdg-sil}
WORK=${2:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
PY=${LQDG_PYTHON:-$REPO/.venv/bin/python}
if ! [ -x "$PY" ] || ! "$PY" -c 'import numpy, scipy, matplotlib, tomlkit' 2>/dev/null; then
  echo "SKIPPED: no Python with numpy, scipy, matplotlib, tomlkit ($PY): source tools/scripts/venv.sh, or set LQDG_PYTHON"
  exit 77
fi
rm -rf "$WORK"
export PYTHONPATH="$REPO/tools/python${PYTHONPATH:+:$PYTHONPATH}"
"$PY" -m lqdg_ident.silcheck --sil "$SIL" --out "$WORK" --quick
rc=$?
[ $rc -eq 0 ] || { echo "FAIL: silcheck exits $rc (log: $WORK/silcheck.log)"; tail -20 "$WORK/silcheck.log"; }
# the closed loop ran for every case and the redesign moved toward the nominal metrics
"$PY" - "$WORK/recovery.json" <<'PY' || rc=1
import json, sys
res = json.load(open(sys.argv[1]))
bad = [e["case"] for e in res if "closed_loop" not in e
       or not e["closed_loop"]["distance_redesigned"] < e["closed_loop"]["distance_mismatched"]]
print("redesign closer to nominal:", "all" if not bad else f"not for {bad}")
sys.exit(1 if bad or len(res) != 2 else 0)
PY
exit $rc
