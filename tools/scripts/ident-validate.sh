#!/usr/bin/env bash
# The SIL validation of lqdg-ident (docs/identification.md, "Validation on the SIL"): flies the
# identification excitation against rigs whose inertias (up to 30 %), rotor time constant (0.5x
# to 2x), bearing friction, ESC full scale or thrust/drag coefficients differ from the config,
# identifies them, checks the true values come back (inertia / coefficient scale within 3 %,
# rotor time constant within 10 %), and flies the default scenario with gains designed from the
# identified config. Writes DIR/recovery.md (the table of docs/identification.md) and
# DIR/recovery.json; every case's flights, patch, merged config and report under DIR/case<N>.
#   usage: tools/scripts/ident-validate.sh [--quick] [--out DIR] [--sil PATH] [--design PATH]
# With lqdg-design (default build/ci/bin/lqdg-design, if built) each case is also flown with
# the game's R_d re-chosen as the config prescribes (twice the smallest admissible).
# --quick is what ctest "ident_sil_recovery" runs in CI (two cases, half-length flights,
# about 15 s); the full table takes about 1 minute on a free core.
# Exit status: 0 every case recovered; 1 a case was not; 2 bad usage.
set -eu
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
out="$repo/out/ident-validate"
sil="$repo/build/ci/bin/lqdg-sil"
design="$repo/build/ci/bin/lqdg-design"
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) args+=(--quick) ;;
    --out) out=${2:?--out DIR}; shift ;;
    --sil) sil=${2:?--sil PATH}; shift ;;
    --design) design=${2:?--design PATH}; shift ;;
    -h|--help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "ident-validate.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done
[ -x "$sil" ] || { echo "ident-validate.sh: no lqdg-sil at $sil (cmake --build --preset ci --target lqdg-sil, or --sil)" >&2; exit 2; }
# shellcheck source=venv.sh
source "$repo/tools/scripts/venv.sh"
export PYTHONPATH="$repo/tools/python${PYTHONPATH:+:$PYTHONPATH}"
[ -x "$design" ] && args+=(--design "$design")
exec "$py" -m lqdg_ident.silcheck --sil "$sil" --out "$out" "${args[@]}"
