#!/bin/sh
# Guest side of board_vm_flight (inside tests/vm/board-vm.sh --flight: Debian's arm64
# PREEMPT_RT kernel, a small Debian root, the vcan interface can0, /opt/lqdg holding the arm64
# package and tests/vm/guest_flight.sh). The rig's board as an operator sets it up:
#   1. dpkg -i the package: its postinst makes the system user lqdg and the board's command key
#      /etc/lqdg/command.key (0640 root:lqdg);
#   2. edits the conffile /etc/lqdg/rig.toml for the emulated CPU: the wider timing limits of
#      vm_flight, and a 10 ms loop period (100 Hz; the rig simulator steps at the same rate).
#      Translating every arm64 instruction on a shared x86 host, the guest cannot keep the
#      shipped 500 Hz: at 2 ms the loop overran in 40 % of its steps and the simulated AHRS fell
#      behind (ahrs_stale while arming), so the flight said nothing about the firmware. At
#      10 ms the design still has its gains (gains_ok) and the checks are those of vm_flight;
#   3. copies the board's key to the operator (lqdg-cmd's default key file);
#   4. starts the firmware with the installed unit's ExecStart line, as systemd would: as the
#      user lqdg with only CAP_SYS_NICE and CAP_IPC_LOCK (capsh: User=, AmbientCapabilities=),
#      stopped with SIGINT (KillSignal=);
# then the flight of guest_flight.sh against the package's lqdg-rig-sim on can0: arm over LCM,
# level hold, a 5 degree roll setpoint, the failsafe when the AHRS stops.
# What differs from the board: no systemd (the unit's sandboxing, StateDirectory= and
# lqdg-can@can0 do not run; can0 is a vcan interface, up already), and the packages the
# package depends on are unpacked, not configured (board-vm.sh).
# Exit status: 0 the flight passed, 1 a step or a check failed, 77 the emulated CPU did not
# keep real time (guest_flight.sh).
set -u
PATH=/usr/sbin:/usr/bin:/sbin:/bin
unit=/lib/systemd/system/lqdg-fw.service
fail() { echo "guest_board_flight: FAIL: $*"; exit 1; }

deb=$(ls /opt/lqdg/lqdg-fw_*_arm64.deb 2>/dev/null | head -n1)
[ -n "$deb" ] || fail "no lqdg-fw_*_arm64.deb in /opt/lqdg"
echo "guest_board_flight: dpkg -i $deb"
dpkg -i "$deb" || fail "dpkg -i exited $?"
dpkg-query -W -f='${Package} ${Version} ${Architecture}: ${Status}\n' lqdg-fw
[ "$(dpkg-query -W -f='${Status}' lqdg-fw)" = "install ok installed" ] ||
  fail "lqdg-fw is not 'install ok installed' after dpkg -i"
getent passwd lqdg || fail "the postinst made no user lqdg"
key=/etc/lqdg/command.key
[ -f $key ] || fail "the postinst made no $key"
[ "$(stat -c '%a %U %G' $key)" = "640 root lqdg" ] ||
  fail "$key is $(stat -c '%a %U %G' $key), not 640 root lqdg"
grep -qx /etc/lqdg/rig.toml /var/lib/dpkg/info/lqdg-fw.conffiles ||
  fail "/etc/lqdg/rig.toml is not a conffile"
lqdg-fw --version || fail "lqdg-fw --version"
lqdg-fw --version | grep -q aarch64 || fail "the installed lqdg-fw is not an aarch64 build"

execstart=$(sed -n 's/^ExecStart=//p' $unit)
[ -n "$execstart" ] || fail "no ExecStart= line in $unit"
[ "$(printf '%s\n' "$execstart" | wc -l)" -eq 1 ] || fail "more than one ExecStart= in $unit"
case $execstart in
  /usr/bin/lqdg-fw\ *) ;;
  *) fail "ExecStart is not /usr/bin/lqdg-fw ...: $execstart" ;;
esac
echo "guest_board_flight: the unit's ExecStart: $execstart"
flight_can=$(printf '%s\n' "$execstart" | sed -n 's/.*--can \([^ ]*\).*/\1/p')
flight_config=$(printf '%s\n' "$execstart" | sed -n 's/.*--config \([^ ]*\).*/\1/p')
[ -n "$flight_can" ] && [ -n "$flight_config" ] || fail "ExecStart names no --can or --config"
ip link show "$flight_can" >/dev/null || fail "no interface $flight_can (the unit's --can)"

# The operator edits the conffile and takes a copy of the board's key.
flight_rig_step=0.01
# Arming and the spin-up take longer on the emulated arm64 CPU (the release came 4 to 7 s in):
# 4 s more, so that the AHRS stop 8 s after the release always falls inside the flight.
flight_rig_duration=18
flight_prepare() {
  widen_limits "$flight_config" /tmp/rig.widened || return 1
  sed -e "s/^period_s = [0-9.]*/period_s = $flight_rig_step/" /tmp/rig.widened >/tmp/rig.edited
  grep '^period_s ' /tmp/rig.edited
  cat /tmp/rig.edited >"$flight_config"
  mkdir -p "$XDG_CONFIG_HOME/lqdg" && cp $key "$XDG_CONFIG_HOME/lqdg/command.key" &&
    chmod 600 "$XDG_CONFIG_HOME/lqdg/command.key"
}
# As systemd starts it (User=lqdg, Group=lqdg, AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK).
flight_start_fw() {
  capsh --caps='cap_sys_nice,cap_ipc_lock+eip cap_setpcap,cap_setuid,cap_setgid+ep' --keep=1 \
    --user=lqdg --addamb=cap_sys_nice,cap_ipc_lock -- -c "exec $execstart" \
    >/tmp/fw.json 2>/tmp/fw.err &
  fw=$!
}
# Checked while it flies: it runs as lqdg with exactly the two capabilities (CAP_IPC_LOCK is
# bit 14, CAP_SYS_NICE bit 23). Then the unit's KillSignal=SIGINT.
flight_stop_fw() {
  grep -E '^(Name|Uid|CapEff|CapAmb):' /proc/$fw/status
  uid=$(sed -n 's/^Uid:[[:space:]]*\([0-9]*\).*/\1/p' /proc/$fw/status)
  capeff=$(sed -n 's/^CapEff:[[:space:]]*//p' /proc/$fw/status)
  [ "$uid" = "$(id -u lqdg)" ] || why="the firmware ran as uid $uid, not lqdg's $(id -u lqdg)"
  [ "$capeff" = 0000000000804000 ] ||
    why="the firmware's effective capabilities are $capeff, not CAP_SYS_NICE|CAP_IPC_LOCK (0000000000804000)"
  kill -INT "$fw" 2>/dev/null
}
. ./guest_flight.sh
