#!/usr/bin/env bash
# Regenerate the reference data of the C++ tests with pinned SciPy / python-control / slycot
# in <repo>/.venv:
#   tests/data/riccati_reference.json  Riccati solutions (tools/python/make_riccati_reference.py)
#   tests/data/loop_reference.json     controller gains and closed-loop responses of the
#                                      shipped config (tools/python/make_loop_reference.py)
#   tests/data/expm_reference.json     matrix exponentials and ZOH blocks (tools/python/make_expm_reference.py)
# Idempotent: the virtualenv is created only if missing and pip runs only when a pinned
# version is not already installed.  Extra arguments go to make_riccati_reference.py
# (e.g. --seed N).
set -euo pipefail

# The pinned versions (tools/python/requirements.txt) are those the committed JSON was
# generated with (its header records them too).
# shellcheck source=tools/scripts/venv.sh
source "$(dirname "${BASH_SOURCE[0]}")/venv.sh"
out="$repo/tests/data/riccati_reference.json"

# tiny matrices: a threaded BLAS only slows the run down (results are the same)
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
mkdir -p "$(dirname "$out")"
"$py" "$repo/tools/python/make_riccati_reference.py" --out "$out" "$@"
"$py" "$repo/tools/python/make_loop_reference.py"
"$py" "$repo/tools/python/make_expm_reference.py" --out "$repo/tests/data/expm_reference.json"
