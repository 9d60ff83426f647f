# Sourced by the CLI test scripts in tests/cli: every check runs and is printed; `finish` ends
# the script, failing if any check did.
failures=0
checks=0
pass() { checks=$((checks + 1)); echo "ok   $*"; }
fail() { checks=$((checks + 1)); failures=$((failures + 1)); echo "FAIL $*"; }
check() {  # check <description> <command...>
  local what=$1
  shift
  if "$@"; then pass "$what"; else fail "$what"; fi
}
finish() {
  echo "$checks checks, $failures failed"
  test "$failures" -eq 0
}
