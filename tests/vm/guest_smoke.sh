#!/bin/sh
# Guest side of the vm_smoke test (runs inside tests/vm/vm-run.sh's VM under /bin/sh, dash, in
# /opt/lqdg, with vcan0 up): frames go through vcan0 and candump logs them, and a tbf qdisc
# (the saturated-bus emulation the CAN tests use) and a short txqueuelen can be set.
set -u

fail() { echo "guest_smoke: FAIL: $*"; exit 1; }
check() { echo "guest_smoke: check: $*"; }

log=/tmp/candump.log
ext_frame='12345678#DEADBEEF'
std_frame='123#0102030405060708'

check "candump -L vcan0 logs an extended ($ext_frame) and a standard ($std_frame) frame"
candump -L vcan0 >"$log" 2>&1 &
dump_pid=$!
# Wait until candump's raw socket is in vcan0's receive list (at most ~5 s).
i=0
until grep -Eq '^ +vcan0 .* raw$' /proc/net/can/rcvlist_all; do
  i=$((i + 1))
  [ "$i" -le 50 ] || fail "candump did not open a socket on vcan0"
  kill -0 "$dump_pid" 2>/dev/null || fail "candump exited: $(cat "$log")"
  sleep 0.1
done
cansend vcan0 "$ext_frame" || fail "cansend vcan0 $ext_frame"
cansend vcan0 "$std_frame" || fail "cansend vcan0 $std_frame"
sleep 0.5
kill "$dump_pid"
wait "$dump_pid" 2>/dev/null
echo "--- candump log:"
cat "$log"
echo "---"
grep -q " vcan0 $ext_frame\$" "$log" || fail "extended frame missing from candump's log"
grep -q " vcan0 $std_frame\$" "$log" || fail "standard frame missing from candump's log"

check "tc qdisc add dev vcan0 root tbf rate 1mbit burst 32 limit 160"
tc qdisc add dev vcan0 root tbf rate 1mbit burst 32 limit 160 || fail "tbf qdisc on vcan0"
tc qdisc show dev vcan0
tc qdisc show dev vcan0 | grep -q '^qdisc tbf' || fail "tc qdisc show lists no tbf on vcan0"

check "ip link set vcan0 txqueuelen 10"
ip link set vcan0 txqueuelen 10 || fail "txqueuelen 10 on vcan0"
ip link show vcan0
ip link show vcan0 | grep -q 'qlen 10' || fail "vcan0 does not report qlen 10"

echo "guest_smoke: all checks passed"
