#!/usr/bin/env bash
# ctest "ident_weights": the rule lqdg-ident --weights scale writes (the design weights x
# (I_config / I_identified)^2) on a hand-made config, and the claim behind it checked with an
# independent scipy design; test_weights.py says what is checked (pytest runs it as well).
#   usage: test_ident_weights.sh
# Python by tests/support/python.sh: $LQDG_PYTHON (a failure if it lacks the packages), else
# <repo>/.venv/bin/python, else exit 77 (skipped).
set -u
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=../support/python.sh
source "$REPO/tests/support/python.sh"
require_python "$REPO" numpy scipy control tomlkit
PYTHONPATH="$REPO/tools/python${PYTHONPATH:+:$PYTHONPATH}" exec "$PY" "$REPO/tests/ident/test_weights.py"
