#!/usr/bin/env bash
# End-to-end tests of the lqdg-design executable (registered as ctest "cli_lqdg_design").
#   usage: test_lqdg_design.sh <lqdg-design> <c++ compiler> <this directory> <scratch directory>
# Needs bash, grep and awk only (no jq, no Python). Every check runs; the script fails at the
# end if any did.
set -u

BIN=${1:?lqdg-design binary}
CXX=${2:?C++ compiler}
HERE=${3:?tests/cli directory}
WORK=${4:?scratch directory}
mkdir -p "$WORK"

# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"

# run <stdin file> <args...>: sets $out, $err and $rc.
run() {
  local input=$1
  shift
  out=$("$BIN" "$@" <"$input" 2>"$WORK/stderr")
  rc=$?
  err=$(cat "$WORK/stderr")
}
# run_text <stdin text> <args...>
run_text() {
  printf '%s' "$1" >"$WORK/stdin"
  shift
  run "$WORK/stdin" "$@"
}

has() { printf '%s\n' "$out" | grep -qF -- "$1"; }
err_has() { printf '%s\n' "$err" | grep -qF -- "$1"; }
rc_is() { [ "$rc" -eq "$1" ]; }
# The entries of row <i> (0-based) of matrix <key> in lqdg-design's layout (one row per line).
row_of() {
  printf '%s\n' "$out" | awk -v key="$1" -v want="${2:-0}" '
    { line = $0; sub(/^ +/, "", line) }
    !found && index(line, "\"" key "\": [") == 1 { found = 1; row = -1; next }
    found { row++; if (row == want) { gsub(/[][,]/, " "); print; exit } }'
}
# The value of scalar <key> (first occurrence).
value_of() {
  printf '%s\n' "$out" | awk -v key="$1" '
    { p = index($0, "\"" key "\": ") }
    p { s = substr($0, p + length(key) + 4); sub(/,$/, "", s); print s; exit }'
}
# near <got> <want> <abs tol>
near() {
  awk -v g="$1" -v w="$2" -v t="$3" 'BEGIN { d = g - w; if (d < 0) d = -d; exit !(g != "" && d <= t) }'
}
# row_near <key> <abs tol> <want...>: row 0 of <key> equals the wanted numbers.
row_near() {
  local key=$1 tol=$2
  shift 2
  local row
  row=$(row_of "$key")
  read -r -a got <<<"$row"
  [ "${#got[@]}" -eq "$#" ] || { echo "  $key row: '$row'"; return 1; }
  local i=0
  for w in "$@"; do
    near "${got[$i]}" "$w" "$tol" || { echo "  $key[$i] = ${got[$i]}, want $w"; return 1; }
    i=$((i + 1))
  done
}

echo "== solve: the LQR paper's continuous double integrator (K to 4 decimals)"
run "$HERE/double_integrator.json" solve
check "double integrator: exit 0" rc_is 0
check "double integrator: K = [1, 1.7321]" row_near K 5e-5 1 1.7321
check "double integrator: K printed with 17 significant digits" \
  eval 'row_of K | grep -qE "^ *1\.0000000000000[0-9]{3} +1\.7320508075688[0-9]{3} *$"'
check "double integrator: solved in continuous time" has '"time": "continuous"'
check "double integrator: saddle_margin null for lqr" has '"saddle_margin": null'
check "double integrator: no Kd for lqr" eval '! has "\"Kd\""'
# The other four rows of the paper's table.
while read -r q r k1 k2; do
  run_text "{\"kind\": \"lqr\", \"time\": \"continuous\", \"A\": [[0, 1], [0, 0]], \"B\": [[0], [1]],
            \"Q\": [[$q, 0], [0, $q]], \"R\": [[$r]]}" solve
  check "double integrator Q = $q I, R = $r: K = [$k1, $k2]" row_near K 5e-5 "$k1" "$k2"
done <<'EOF'
0.5 1 0.7071 1.3836
1.5 1 1.2247 1.9873
1 0.1 3.1623 4.0404
1 0.006 12.9099 13.8740
EOF
run "$HERE/double_integrator.json" solve --input "$HERE/double_integrator.json"
check "solve --input FILE" row_near K 5e-5 1 1.7321

echo "== solve: refusals"
run_text '{"kind": "lqr", "time": "continuous", "A": [[0, 1], [0, 0]' solve
check "malformed JSON: exit 2" rc_is 2
check "malformed JSON: invalid_input" has '"error": "invalid_input"'
check "malformed JSON: byte position" has "malformed JSON at byte"
run_text '' solve
check "empty stdin: exit 2, invalid_input" eval 'rc_is 2 && has "\"error\": \"invalid_input\""'
run_text '{"kind": "lqr", "time": "discrete", "dt": 0.01, "A": [[1]], "B": [[1]], "Q": [[1]], "R": [[1]]}' solve
check "dt with discrete time: invalid_input" eval 'rc_is 2 && has "\"dt\\\" is only allowed"'
run_text '{"kind": "lqr", "time": "continuous", "A": [[0, 1], [0, 0]], "B": [[0], [1]], "Q": [[1, 2], [0, 1]], "R": [[1]]}' solve
check "non-symmetric Q: invalid_input" eval 'rc_is 2 && has "Q must be symmetric"'
run_text '{"kind": "lqr", "time": "continuous", "A": [[0, 1], [0, 0]], "B": [[0], [1], [0]], "Q": [[1, 0], [0, 1]], "R": [[1]]}' solve
check "wrong B rows: invalid_input naming B and its shape" eval 'rc_is 2 && has "B must be 2xM"'
run "$HERE/double_integrator.json" solve --input "$WORK/does-not-exist.json"
check "solve --input missing file: exit 2, invalid_input" eval 'rc_is 2 && has "does-not-exist.json"'

echo "== solve: design failures"
run "$HERE/paper_4state_roll.json" solve
check "paper 4-state augmentation: exit 2" rc_is 2
check "paper 4-state augmentation: not_stabilizable" has '"error": "not_stabilizable"'
# The pitch axis of the same augmentation (Table 1 pitch weights, R_d = 55): its uncontrollable
# mode at z = 1 comes out of the solver as |z| = 1 - 4e-16, which the closed-loop check must
# not take for stable.
run "$HERE/paper_4state_pitch.json" solve
check "paper 4-state augmentation, pitch: exit 2" rc_is 2
check "paper 4-state augmentation, pitch: not_stabilizable" has '"error": "not_stabilizable"'
run "$HERE/roll_game_rd105.json" solve
check "roll game, dt 2 ms, Rd 1.05: exit 2" rc_is 2
check "roll game, dt 2 ms, Rd 1.05: no_saddle_point" has '"error": "no_saddle_point"'
run "$HERE/roll_game.json" solve
check "roll game, dt 2 ms, Rd 1.2577: exit 0" rc_is 0
check "roll game: solved in discrete time" has '"time": "discrete"'
check "roll game: has Kd" has '"Kd": ['
sm=$(value_of saddle_margin)
check "roll game: positive saddle margin ($sm)" awk -v x="$sm" 'BEGIN { exit !(x > 0) }'

echo "== gamma"
run "$HERE/roll_game.json" gamma
check "gamma roll 2 ms: exit 0" rc_is 0
s_min=$(value_of s_min)
check "gamma roll 2 ms: s_min = $s_min within 2e-4 relative of scipy's 0.8502736" \
  near "$s_min" 0.8502736171120966 1.7005e-4
check "gamma: solves reported" awk -v x="$(value_of solves)" 'BEGIN { exit !(x > 2) }'
run "$HERE/roll_game.json" gamma --rel-tol 1e-6
s_fine=$(value_of s_min)
check "gamma --rel-tol 1e-6: s_min = $s_fine" near "$s_fine" 0.8502736171120966 1.7e-6
run "$HERE/roll_game.json" gamma --rel-tol 0
check "gamma --rel-tol 0: exit 2, invalid_input" eval 'rc_is 2 && has "relative tolerance"'
run "$HERE/double_integrator.json" gamma
check "gamma on an lqr problem: invalid_input" eval 'rc_is 2 && has "\"error\": \"invalid_input\""'

echo "== rig"
run /dev/null rig
check "rig default config: exit 0" rc_is 0
for axis in roll pitch yaw; do
  check "rig prints the $axis axis" has "$axis axis"
done
check "rig: all designs ok" has "all 9 designs ok"
check "rig: smallest admissible R_d" has "smallest admissible R_d"
check "rig: continuous-equivalent poles" has "s = ln(z)/dt"
echo "$out" | sed 's/^/     | /'

run /dev/null rig --json --no-gamma
check "rig --json: exit 0" rc_is 0
for k in '"dt": 0.002' '"roll": {' '"pitch": {' '"yaw": {' '"lqdg": {' '"lqir": {' '"lqr": {' '"rd_min": null'; do
  check "rig --json --no-gamma has $k" has "$k"
done

header="$WORK/rig_gains.hpp"
rm -f "$header"
run /dev/null rig --emit-header "$header"
check "rig --emit-header: exit 0" rc_is 0
check "rig --emit-header: file written" test -s "$header"
check "generated header: g++ -std=c++20 -fsyntax-only" \
  "$CXX" -std=c++20 -fsyntax-only -Wall -Wextra -Wpedantic -Werror -x c++ "$header"
cat >"$WORK/use_gains.cpp" <<'EOF'
#include "rig_gains.hpp"
static_assert(lqdg::generated::kLoopPeriodS == 0.002);
static_assert(lqdg::generated::kAxisCount == 3);
static_assert(lqdg::generated::roll::kLqdgK.size() == 1 && lqdg::generated::roll::kLqdgK[0].size() == 3);
static_assert(lqdg::generated::pitch::kLqdgKd[0].size() == 3);
static_assert(lqdg::generated::yaw::kLqrK[0].size() == 2);
static_assert(lqdg::generated::kLqdgKByAxis[0][0] == lqdg::generated::roll::kLqdgK[0][0]);
static_assert(lqdg::generated::kLqirKByAxis[2][1] == lqdg::generated::yaw::kLqirK[0][1]);
int main() { return 0; }
EOF
check "generated header: constexpr gains usable at compile time" \
  "$CXX" -std=c++20 -fsyntax-only -Wall -Wextra -Werror -I"$WORK" "$WORK/use_gains.cpp"

run /dev/null rig --config "$WORK/no/such/rig.toml"
check "rig --config missing file: exit 2" rc_is 2
check "rig --config missing file: the path is in the message" err_has "$WORK/no/such/rig.toml"

rm -f "$WORK/refused.hpp"
run /dev/null rig --config "$HERE/paper_4state.toml" --emit-header "$WORK/refused.hpp"
check "rig with the paper's 4-state augmentation: exit 2" rc_is 2
check "rig 4-state: refusal printed with its status" has "FAILED  not_stabilizable"
check "rig 4-state: the LQR baseline is still designed" has "lqr   ok"
check "rig 4-state: header refused" eval '[ ! -e "$WORK/refused.hpp" ] && err_has "designs failed"'

echo "== usage"
run /dev/null --help
check "--help: exit 0" rc_is 0
check "--help lists the subcommands" eval 'has solve && has gamma && has rig'
run /dev/null solve --help
check "solve --help explains the input format" eval 'rc_is 0 && has "\"kind\": \"lqr\" | \"game\"" && has "lists of rows"'
run /dev/null gamma --help
check "gamma --help explains s_min and --rel-tol" eval 'rc_is 0 && has "s_min" && has "--rel-tol"'
run /dev/null rig --help
check "rig --help lists its options" eval 'rc_is 0 && has "--emit-header" && has "--no-gamma" && has "--config"'
run /dev/null --version
check "--version" eval 'rc_is 0 && printf "%s\n" "$out" | grep -qE "^lqdg-design [0-9]+\.[0-9]+"'
run /dev/null
check "no subcommand: exit 2" rc_is 2
run /dev/null frobnicate
check "unknown subcommand: exit 2" rc_is 2

echo
if [ "$failures" -ne 0 ]; then
  echo "$failures of $checks checks FAILED"
  exit 1
fi
echo "all $checks checks passed"
