#!/usr/bin/env bash
# ctest "ident_weights": the rule lqdg-ident --weights scale writes (the design weights x
# (I_config / I_identified)^2) on a hand-made config, and the claim behind it checked with an
# independent scipy design; test_weights.py says what is checked (pytest runs it as well).
#   usage: test_ident_weights.sh
# Python as test_log_mcap.sh: $LQDG_PYTHON (a failure if it lacks the packages), else
# <repo>/.venv/bin/python, else exit 77 (skipped).
set -u
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
PY=${LQDG_PYTHON:-$REPO/.venv/bin/python}
if ! [ -x "$PY" ] || ! "$PY" -c 'import numpy, scipy, control, tomlkit' 2>/dev/null; then
  why="no Python with numpy, scipy, control, tomlkit ($PY)"
  [ -n "${LQDG_PYTHON:-}" ] && { echo "FAIL: $why, although LQDG_PYTHON names it"; exit 1; }
  echo "SKIPPED: $why: source tools/scripts/venv.sh, or set LQDG_PYTHON"
  exit 77
fi
PYTHONPATH="$REPO/tools/python${PYTHONPATH:+:$PYTHONPATH}" exec "$PY" "$REPO/tests/ident/test_weights.py"
