# Sourced by the test scripts that run the project's Python (lqdg_log, lqdg_ident):
#   source "$REPO/tests/support/python.sh"; require_python "$REPO" numpy scipy ...
# sets PY to $LQDG_PYTHON, else <repo>/.venv/bin/python (tools/scripts/venv.sh makes it), and
# checks that it imports the modules named. Without them the test is skipped (exit 77), or
# failed (exit 1) when LQDG_PYTHON names that Python: tools/quickstart test sets it, and there a
# missing package is a broken venv, not a reason to skip.
require_python() {  # require_python <repo> <module>...
  local repo=$1
  shift
  PY=${LQDG_PYTHON:-$repo/.venv/bin/python}
  local list
  list=$(IFS=,; echo "$*")
  if ! [ -x "$PY" ] || ! "$PY" -c "import $list" 2>/dev/null; then
    local why="no Python with ${list//,/, } ($PY)"
    [ -n "${LQDG_PYTHON:-}" ] && { echo "FAIL: $why, although LQDG_PYTHON names it"; exit 1; }
    echo "SKIPPED: $why: source tools/scripts/venv.sh, or set LQDG_PYTHON"
    exit 77
  fi
}
