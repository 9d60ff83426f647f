#!/usr/bin/env bash
# Operator commands across a network (ctest "net_commands"; docs/security.md). Two network
# namespaces joined by a veth pair, as the rig's board and a laptop on the lab LAN:
#   board   lqdg-command-rig: the firmware's command path (src/command_lcm.cpp, as lqdg-fw
#           runs it) around the flight stack flying the simulated rig in real time
#   LAN     the operator (lqdg-cmd with the key: hold, arm, setpoint, disarm, reset) and
#           someone else (lqdg-cmd-forge: captures and replays the operator's datagrams,
#           sends unsigned, forged, unknown-key, stale, out-of-range commands, floods)
# LCM on udpm://239.255.76.67:7667?ttl=1, so multicast crosses the veth and nothing else.
# Checked: every attack is refused and counted by its reason, the rig never arms or moves for
# it; the operator's commands take effect and are answered (lqdg-cmd's exit status); the
# watchdog; a latched FAILSAFE survives disarm + arm and a stream of arms; reset leaves it;
# the counter file refuses a capture replayed after a restart. Prints the counts.
#   usage: test_command_netns.sh <lqdg-command-rig> <lqdg-cmd> <lqdg-cmd-forge> <rig.toml> <dir>
# Exit 77 (SKIP_RETURN_CODE) only when the namespaces cannot be made.
set -u
RIG=${1:?lqdg-command-rig}
CMD=${2:?lqdg-cmd}
FORGE=${3:?lqdg-cmd-forge}
CONFIG=${4:?rig.toml}
WORK=${5:?scratch directory}
SKIP=77
URL='udpm://239.255.76.67:7667?ttl=1'
FW_NS=lqdgfw$$
OP_NS=lqdgop$$
rm -rf "$WORK"
mkdir -p "$WORK/op" "$WORK/fw" "$WORK/cap"
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/../cli/checks.sh"

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  ip netns del "$FW_NS" 2>/dev/null
  ip netns del "$OP_NS" 2>/dev/null
}
trap cleanup EXIT

if ! command -v ip >/dev/null; then echo "SKIPPED: no ip (iproute2)"; exit $SKIP; fi
if ! why=$(ip netns add "$FW_NS" 2>&1); then
  echo "SKIPPED: cannot make a network namespace (ip netns add: $why; needs root)"; exit $SKIP
fi
ip netns add "$OP_NS" || { echo "SKIPPED: cannot make a second namespace"; exit $SKIP; }
if ! ip link add "vfw$$" type veth peer name "vop$$" 2>/dev/null; then
  echo "SKIPPED: cannot make a veth pair"; exit $SKIP
fi
ip link set "vfw$$" netns "$FW_NS"
ip link set "vop$$" netns "$OP_NS"
ip -n "$FW_NS" addr add 10.212.0.1/24 dev "vfw$$"
ip -n "$OP_NS" addr add 10.212.0.2/24 dev "vop$$"
for ns in "$FW_NS" "$OP_NS"; do ip -n "$ns" link set lo up; done
ip -n "$FW_NS" link set "vfw$$" up
ip -n "$OP_NS" link set "vop$$" up
ip -n "$FW_NS" route add 224.0.0.0/4 dev "vfw$$"
ip -n "$OP_NS" route add 224.0.0.0/4 dev "vop$$"

# The operator's environment: their own config and state directories.
export HOME=$WORK/op XDG_CONFIG_HOME=$WORK/op/config XDG_STATE_HOME=$WORK/op/state
op() { ip netns exec "$OP_NS" "$CMD" --lcm-url "$URL" --timeout 3 "$@"; }
forge() { ip netns exec "$OP_NS" "$FORGE" --lcm-url "$URL" "$@"; }
# expect RC NAME CMD...: runs CMD, shows its output, checks its exit status.
expect() {
  local want=$1 name=$2 rc out; shift 2
  out=$("$@" 2>&1); rc=$?
  printf '  %s\n' "$out"
  check "$name (exit $rc, want $want)" test "$rc" -eq "$want"
  last_out=$out
}
# wait_log PATTERN [SECONDS]: until the board's log has a line matching PATTERN.
wait_log() {
  local i
  for ((i = 0; i < ${2:-10} * 10; i++)); do
    grep -qE "$1" "$WORK/rig$run.log" && return 0
    sleep 0.1
  done
  return 1
}
start_rig() {
  run=$1
  rm -f "$WORK/ready"
  ip netns exec "$FW_NS" "$RIG" --config "$CONFIG" --key-file "$WORK/fw/command.key" \
    --counter-file "$WORK/fw/command-counters" --lcm-url "$URL" --ready "$WORK/ready" \
    >"$WORK/rig$run.json" 2>"$WORK/rig$run.log" &
  rig_pid=$!
  pids+=("$rig_pid")
  for _ in $(seq 100); do [ -e "$WORK/ready" ] && break; sleep 0.1; done
  check "the board's command path is up (run $run)" test -e "$WORK/ready"
}
stop_rig() {
  kill -INT "$rig_pid"
  wait "$rig_pid"
  check "the board stopped cleanly (run $run)" test $? -eq 0
}
count() {  # count RUN SECTION NAME: a count from the board's summary (0 if absent; SECTION -:
           # the top level of "commands")
  python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))["commands"]
print(d.get(sys.argv[3], 0) if sys.argv[2] == "-" else d[sys.argv[2]].get(sys.argv[3], 0))' \
    "$WORK/rig$1.json" "$2" "$3" 2>/dev/null || echo -1
}
# wait_count PATTERN N [SECONDS]: until the board's log has N lines matching PATTERN.
wait_count() {
  local i
  for ((i = 0; i < ${3:-10} * 10; i++)); do
    [ "$(grep -cE "$1" "$WORK/rig$run.log")" -ge "$2" ] && return 0
    sleep 0.1
  done
  return 1
}

echo "== keys: the operator's, the board's copy, a forger's (same id, other secret), a stranger's"
expect 0 "lqdg-cmd keygen" "$CMD" keygen
KEY=$XDG_CONFIG_HOME/lqdg/command.key
check "the key is private (0600)" test "$(stat -c %a "$KEY")" = 600
install -m 0640 "$KEY" "$WORK/fw/command.key"
ID=$(awk '/^lqdg-command-key-v1/ {print $2; exit}' "$KEY")
expect 0 "a forger's key under the operator's id" "$CMD" keygen --out "$WORK/forged.key" --key-id "$ID"
expect 0 "a stranger's key" "$CMD" keygen --out "$WORK/stranger.key"

start_rig 1
forge capture --out "$WORK/cap" --timeout 120 &
cap_pid=$!
pids+=("$cap_pid")
sleep 0.5

echo "== the arm interlock: no heartbeat (no hold running), no arm"
expect 1 "arm without a hold is refused" op arm
check "  ... because the operator is not there" grep -q operator_lost <<<"$last_out"

echo "== attacks before arming"
forge send --no-mac --request 1 --count 5 --interval 0.02
forge send --key-file "$WORK/forged.key" --request 1 --count 5 --interval 0.02
forge send --key-file "$WORK/stranger.key" --request 1 --count 5 --interval 0.02
forge send --no-mac --controller 3 --count 2 --interval 0.02
sleep 0.3
check "no attack armed the rig" bash -c "! grep -q -- '-> ARMING' '$WORK/rig1.log'"

echo "== the operator: hold, arm, setpoints, controller"
ip netns exec "$OP_NS" "$CMD" --lcm-url "$URL" hold --status-period 5 >"$WORK/hold1.log" 2>&1 &
hold_pid=$!
pids+=("$hold_pid")
sleep 1
expect 0 "arm with a hold running" op arm
check "ARMED" wait_log 'ARMING -> ARMED' 10
expect 0 "setpoint roll:5" op setpoint roll:5
expect 1 "setpoint roll:1000 is refused, not clamped" op setpoint roll:1000
check "  ... with the reason" grep -q setpoint_out_of_range <<<"$last_out"
expect 0 "controller lqr" op controller lqr
expect 0 "controller lqdg" op controller lqdg

echo "== out of range, authenticated (a buggy script with the key): 1e300 rad, NaN, controller 7"
forge send --key-file "$KEY" --setpoint 1e300,0,0
forge send --key-file "$KEY" --setpoint 0,nan,0
forge send --key-file "$KEY" --controller 7
echo "== replays of captured operator datagrams (arm, setpoint), three times each"
sleep 0.3
SENDER=$(awk '/^sender / {print $2}' "$XDG_STATE_HOME/lqdg/sender-$ID")
ARM_CAP=$WORK/cap/$(grep " sender=$SENDER " "$WORK/cap/index.txt" | awk '/ request=1 / {print $1}' | tail -1)
SP_CAP=$WORK/cap/$(grep " sender=$SENDER " "$WORK/cap/index.txt" | awk '/ set_setpoint=1 / {print $1; exit}')
check "the operator's arm was captured" test -f "$ARM_CAP"
check "the operator's setpoint was captured" test -f "$SP_CAP"
forge replay "$ARM_CAP" --times 3 --interval 0.05
forge replay "$SP_CAP" --times 3 --interval 0.05
echo "== stale: signed, an hour off either way"
forge send --key-file "$KEY" --time-offset -3600
forge send --key-file "$KEY" --time-offset 3600

echo "== a flood from the LAN, and the operator's disarm in the middle of it"
forge flood --count 30000 --key-id "$ID" &
flood_pid=$!
sleep 0.05
expect 0 "disarm during the flood" op disarm
wait "$flood_pid"
check "  ... took effect" wait_log '(ARMED|FAILSAFE) -> DISARMED|ARMED -> FAILSAFE' 5
grep -q 'ARMED -> DISARMED (disarm_command)' "$WORK/rig1.log" ||
  echo "  (the flood starved the heartbeats first: FAILSAFE operator_lost, the disarm kept it stopped)"
if grep -q 'ARMED -> FAILSAFE' "$WORK/rig1.log"; then
  for _ in $(seq 20); do op reset >/dev/null 2>&1 && break; sleep 0.5; done
fi
echo "== a stream of replayed arms after the operator's disarm"
forge replay "$ARM_CAP" --times 50 --interval 0.02
forge send --no-mac --request 1 --count 20 --interval 0.02
sleep 0.3
check "the stream did not re-arm the rig" bash -c \
  "sed -n '/-> DISARMED/,\$p' '$WORK/rig1.log' | grep -q -- '-> ARMING' && exit 1 || exit 0"

echo "== the watchdog: the operator's laptop dies while armed"
expect 0 "arm again" op arm
check "ARMED again" wait_count 'ARMING -> ARMED' 2 10
sleep 0.5
kill -9 "$hold_pid"
check "FAILSAFE operator_lost" wait_log 'ARMED -> FAILSAFE \(operator_lost\)' 3
check "  ... within timeout + one period" wait_log 'operator_lost: .* within timeout \+ one period' 1
check "  ... ESC commands zero" wait_log 'ESC commands .* after operator_lost: \[0, 0, 0, 0\]' 2
grep -E 'operator_lost|ESC commands' "$WORK/rig1.log" | sed 's/^/  /'

echo "== a latched FAILSAFE: disarm + arm, and a stream of arms, do not clear it"
ip netns exec "$OP_NS" "$CMD" --lcm-url "$URL" hold --status-period 5 >"$WORK/hold2.log" 2>&1 &
hold_pid=$!
pids+=("$hold_pid")
sleep 1
expect 0 "disarm in FAILSAFE (the rotors are stopped already)" op disarm
check "  ... it stays FAILSAFE" grep -q still_failsafe <<<"$last_out"
expect 1 "arm in FAILSAFE is refused" op arm
check "  ... failsafe_latched" grep -q failsafe_latched <<<"$last_out"
for _ in 1 2 3 4 5; do op arm >/dev/null 2>&1; done
check "still FAILSAFE" bash -c "! grep -q 'FAILSAFE -> ' '$WORK/rig1.log'"
echo "== reset (at rest) leaves it, and the rig flies again"
ok=no
for _ in $(seq 20); do
  if out=$(op reset 2>&1); then ok=yes; echo "  $out"; break; fi
  sleep 0.5  # not at rest yet
done
check "reset accepted" test "$ok" = yes
check "FAILSAFE -> DISARMED (reset_command)" wait_log 'FAILSAFE -> DISARMED \(reset_command\)' 2
expect 0 "arm after the reset" op arm
check "ARMED once more" wait_count 'ARMING -> ARMED' 3 10
kill -INT "$hold_pid"
wait "$hold_pid"
check "Ctrl-C in hold disarms (exit 0)" test $? -eq 0
sed 's/^/  hold: /' "$WORK/hold2.log" | tail -3
stop_rig
kill "$cap_pid" 2>/dev/null

echo "== a restart: the counter file refuses the captured arm, though the window would too"
start_rig 2
forge replay "$ARM_CAP" --times 2 --interval 0.05
sleep 0.3
stop_rig

echo "== the board's log (run 1)"
sed 's/^/  /' "$WORK/rig1.log"
echo "== refused datagrams by reason, and the operator's accepted commands"
python3 - "$WORK/rig1.json" "$WORK/rig2.json" <<'EOF'
import json, sys
for path in sys.argv[1:]:
    d = json.load(open(path))["commands"]
    print(f"  {path.rsplit('/', 1)[-1]}: received {d['received']}, accepted {d['accepted']}, "
          f"refused {d['refused']} (answers {d['answers_sent']} sent, {d['answers_suppressed']} "
          f"suppressed; {d['refusal_events']} refusals on LQDG_EVENT)")
    for k, v in sorted(d["refused_by_reason"].items(), key=lambda kv: -kv[1]):
        print(f"    refused {k:24s} {v:6d}")
    for k, v in d["accepted_by_kind"].items():
        print(f"    accepted {k:23s} {v:6d}")
EOF
at_least() {  # at_least RUN SECTION NAME MIN
  local n; n=$(count "$1" "$2" "$3")
  check "run $1: $2 $3 = $n >= $4" test "$n" -ge "$4"
}
exactly() {
  local n; n=$(count "$1" "$2" "$3")
  check "run $1: $2 $3 = $n == $4" test "$n" -eq "$4"
}
at_least 1 refused_by_reason no_mac 27
at_least 1 refused_by_reason bad_mac 5
exactly 1 refused_by_reason unknown_key 5
at_least 1 refused_by_reason replay 56
exactly 1 refused_by_reason stale 2
at_least 1 refused_by_reason setpoint_out_of_range 2
exactly 1 refused_by_reason setpoint_not_finite 1
exactly 1 refused_by_reason bad_controller 1
at_least 1 refused_by_reason rate_limited 1
at_least 1 refused_by_reason undecodable 1
at_least 1 refused_by_reason oversized 1
at_least 1 refused_by_reason operator_lost 1
at_least 1 refused_by_reason failsafe_latched 1
at_least 1 accepted_by_kind arm 3
at_least 1 accepted_by_kind setpoint 1
at_least 1 accepted_by_kind controller 2
at_least 1 accepted_by_kind disarm 2
at_least 1 accepted_by_kind reset 1
at_least 1 accepted_by_kind heartbeat 20
exactly 2 refused_by_reason replay 2
exactly 2 - accepted 0
# The answered refusals are on LQDG_EVENT too (the rest of a flood is counted, not echoed).
at_least 1 - refusal_events 20
exactly 2 - refusal_events 2
finish
