#!/bin/sh
# Guest side of the vm_flight test (inside tests/vm/vm-run.sh's VM, /opt/lqdg, vcan0 up): the
# real firmware binary flies the simulated rig over a real kernel's CAN stack.
#   lqdg-rig-sim  the rig's AHRS and four ESCs on vcan0 (sil/lqdg_rig_sim.cpp), real time
#   lqdg-fw       the firmware on vcan0, telemetry and commands on LCM (multicast on lo)
#   lqdg-cmd      the operator: a key made here (lqdg-cmd keygen, the firmware reads the same
#                 file), `lqdg-cmd hold` feeding the operator watchdog for the whole flight,
#                 arm, then a 5 degree roll setpoint, each answered by the firmware
# The rig starts at roll 10, pitch -8 degrees. Checked: it arms on the command, levels within
# 1.5 degree, follows the setpoint to 0.5 degree, and when the AHRS falls silent the firmware
# goes FAILSAFE and the ESCs are commanded to zero.
#
# Real time in an emulated CPU: the checks mean something only if the firmware kept its
# period. A flight in which more than 5 % of the loop's steps overran, or which failed a check
# while the simulated rig itself fell behind (over 5 % of its steps, or one wake-up later than
# the 0.25 s the devices may be silent), is not judged but flown again; if the second one is
# slow too, the test reports itself skipped (77) with the figure.
set -u
url='udpm://239.255.76.67:7667?ttl=0'
ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
PATH=/opt/lqdg:$PATH

# The guest's one vCPU is emulated (TCG) and shared by both programs, so a step is now and then
# tens of ms late, which on the rig rightly means FAILSAFE (loop_late); the VM's copy of the
# configuration widens the timing limits to $limit_s; everything else is the shipped rig.toml.
limit_s=0.25 limit_us=250000
# widen_limits <in> <out>
widen_limits() {
  sed -e "s/^loop_late_s = [0-9.]*/loop_late_s = $limit_s/" \
      -e "s/^ahrs_timeout_s = [0-9.]*/ahrs_timeout_s = $limit_s/" \
      -e "s/^esc_timeout_s = [0-9.]*/esc_timeout_s = $limit_s/" \
      -e "s/^ahrs_max_age_s = [0-9.]*/ahrs_max_age_s = $limit_s/" \
      -e 's/^operator_timeout_s = [0-9.]*/operator_timeout_s = 1.0/' "$1" >"$2" || return 1
  grep -E '^(loop_late_s|ahrs_timeout_s|esc_timeout_s|ahrs_max_age_s|operator_timeout_s) ' "$2"
}

# The operator's key lives in a private HOME (lqdg-cmd's default key file).
export HOME=/tmp/operator XDG_CONFIG_HOME=/tmp/operator/config XDG_STATE_HOME=/tmp/operator/state

# What differs between benches. A caller that sources this file may define, before it:
#   flight_prepare   makes the configuration $flight_config and the keys (operator, board)
#   flight_start_fw  starts lqdg-fw in the background on $flight_can, its JSON summary in
#                    /tmp/fw.json, its log in /tmp/fw.err, its pid in $fw
#   flight_stop_fw   run when the simulated rig has ended: ends the firmware if it does not
#                    end by itself
# and may set flight_rig_step, the simulated rig's step in s (default 0.002, the shipped loop
# period), and flight_rig_duration, how long it flies in s (default 14; the AHRS stops 8 s
# after the release, which comes once the firmware has armed and spun the rotors up).
# tests/vm/guest_board_flight.sh does (the arm64 board: the installed package, the unit's
# ExecStart). The defaults below are vm_flight's: the build's programs in /opt/lqdg.
if ! command -v flight_start_fw >/dev/null 2>&1; then
  flight_can=vcan0 flight_config=/tmp/rig.toml
  # The operator's key (lqdg-cmd keygen) and the board's copy of it (mode 640): the firmware
  # obeys only commands signed with it (docs/security.md).
  flight_prepare() {
    widen_limits ./rig.toml /tmp/rig.toml || return 1
    lqdg-cmd keygen || { echo "guest_flight: FAIL: lqdg-cmd keygen"; return 1; }
    cp "$XDG_CONFIG_HOME/lqdg/command.key" /tmp/board.key && chmod 640 /tmp/board.key
  }
  # The firmware's loop runs SCHED_FIFO as on the board; telemetry goes out at 50 Hz
  # (--telemetry-every 10) to leave the CPU to the two loops.
  flight_start_fw() {
    rm -f /tmp/fw-counters
    lqdg-fw --config /tmp/rig.toml --can vcan0 --lcm-url "$url" --telemetry-every 10 \
      --key-file /tmp/board.key --counter-file /tmp/fw-counters \
      --duration 14.5 >/tmp/fw.json 2>/tmp/fw.err &
    fw=$!
  }
  flight_stop_fw() { :; }
fi
flight_prepare || { echo "guest_flight: FAIL: the preparation failed"; exit 1; }

# over_5pct <overruns> <steps>: both known and more than 5 % of the steps overran.
over_5pct() { [ -n "$1" ] && [ -n "$2" ] && [ $(($1 * 20)) -gt "$2" ]; }

# fly: one flight; its verdict in $verdict (pass, fail or slow) and why in $why.
fly() {
  verdict=fail why=""
  lqdg-rig-sim --config "$flight_config" --step "${flight_rig_step:-0.002}" --can "$flight_can" --initial roll:10 \
    --initial pitch:-8 --duration "${flight_rig_duration:-14}" --ahrs-stop 8 --csv /tmp/rig.csv >/tmp/rig.json 2>/tmp/rig.err &
  rig=$!
  flight_start_fw
  # The operator holds (heartbeats, 10 a second) and arms, and asks again while the firmware
  # refuses (exit 1: until the AHRS and every ESC have been heard from).
  sleep 1
  lqdg-cmd --lcm-url "$url" hold --status-period 0 >/tmp/hold.err 2>&1 &
  hold=$!
  sleep 0.5
  i=0 released=no
  while [ "$i" -le 100 ]; do
    if grep -q released /tmp/rig.err; then released=yes; break; fi
    if [ $((i % 20)) -eq 0 ]; then
      lqdg-cmd --lcm-url "$url" arm; rc=$?
      [ "$rc" -eq 2 ] && why="lqdg-cmd arm: exit 2 (bad usage or key)"
    fi
    i=$((i + 1))
    sleep 0.1
  done
  if [ "$released" = yes ]; then
    sleep 3
    lqdg-cmd --lcm-url "$url" setpoint roll:5 || why="lqdg-cmd setpoint was not accepted"
  fi
  wait "$rig"; rig_status=$?
  flight_stop_fw
  wait "$fw"; fw_status=$?
  kill -INT "$hold" 2>/dev/null; wait "$hold"
  echo "--- lqdg-cmd hold log"; cat /tmp/hold.err
  echo "--- lqdg-fw log"; grep -v ' lqdg roll ' /tmp/fw.err
  echo "--- lqdg-rig-sim log"; cat /tmp/rig.err
  echo "--- summaries"; cat /tmp/fw.json /tmp/rig.json

  steps=$(sed -n 's/.*"steps": \([0-9]*\).*/\1/p' /tmp/fw.json)
  overruns=$(sed -n 's/.*"overruns": \([0-9]*\), "max_lateness.*/\1/p' /tmp/fw.json)
  if over_5pct "$overruns" "$steps"; then
    verdict=slow why="the loop overran in $overruns of $steps steps (over 5 %)"
    return
  fi
  judge
  # The simulated rig is the test's own real-time program: when it fell behind (over 5 % of
  # its steps overran, or one wake-up came later than the $limit_s s the widened limits give the
  # AHRS and the ESCs), the firmware rightly saw its devices late or silent, and a failed
  # check says nothing about the firmware: such a flight is flown again, not judged.
  rig_steps=$(sed -n 's/.*"steps": \([0-9]*\).*/\1/p' /tmp/rig.json)
  rig_overruns=$(sed -n 's/.*"overruns": \([0-9]*\).*/\1/p' /tmp/rig.json)
  rig_late=$(sed -n 's/.*"max_lateness_us": \([0-9]*\).*/\1/p' /tmp/rig.json)
  echo "guest_flight: lqdg-rig-sim overran in ${rig_overruns:-?} of ${rig_steps:-?} steps, latest wake-up ${rig_late:-?} us"
  if [ "$verdict" = fail ] &&
     { over_5pct "$rig_overruns" "$rig_steps" || [ "${rig_late:-0}" -ge "$limit_us" ]; }; then
    verdict=slow why="$why, but the simulated rig fell behind (overran in $rig_overruns of $rig_steps steps, one wake-up $rig_late us late)"
  fi
}

# judge: the checks of one flight flown in real time; sets $verdict and $why.
judge() {
  [ -z "$why" ] || return
  [ "$rig_status" -eq 0 ] || { why="lqdg-rig-sim exited $rig_status (rig never released: not armed?)"; return; }
  [ "$fw_status" -eq 0 ] || { why="lqdg-fw exited $fw_status"; return; }
  release=$(sed -n 's/.*"release_s": \([0-9.]*\).*/\1/p' /tmp/rig.json)
  stop=$(sed -n 's/.*"ahrs_stop_s": \([0-9.]*\).*/\1/p' /tmp/rig.json)
  [ -n "$release" ] && [ -n "$stop" ] || { why="no release or AHRS stop time in the rig summary"; return; }
  # Levelled: 1.5 s to 3 s after the release, |roll| and |pitch| under 1.5 degree.
  awk -F, -v a="$release" 'NR > 1 && $1 >= a + 1.5 && $1 <= a + 3 {
      r = $3 < 0 ? -$3 : $3; p = $4 < 0 ? -$4 : $4; if (p > r) r = p;
      if (r > m) { m = r; tm = $1 - a } n++ }
    END { printf "guest_flight: level hold: max |roll|,|pitch| %.3f deg (%.2f s after the release), %d rows\n", m, tm, n;
          exit !(n > 50 && m < 1.5) }' /tmp/rig.csv || { why="the rig did not level within 1.5 degree"; return; }
  # Setpoint: over the last 1.5 s before the AHRS stops, roll within 0.5 degree of 5.
  awk -F, -v s="$stop" 'NR > 1 && $1 >= s - 1.5 && $1 < s {
      e = $3 - 5; e = e < 0 ? -e : e; m = e > m ? e : m; n++ }
    END { printf "guest_flight: roll setpoint 5 deg: max error %.3f deg, %d rows\n", m, n;
          exit !(n > 50 && m < 0.5) }' /tmp/rig.csv || { why="the rig did not follow the setpoint"; return; }
  grep -q 'ARMED -> FAILSAFE (ahrs_stale)' /tmp/fw.err ||
    { why="lqdg-fw did not go ARMED -> FAILSAFE (ahrs_stale) when the AHRS stopped"; return; }
  # Stopping disarms; in FAILSAFE the rotors are stopped already and the state stays latched
  # (only an operator's reset leaves it).
  grep -q '"final_state": "FAILSAFE"' /tmp/fw.json ||
    { why="lqdg-fw's FAILSAFE did not stay latched to the end"; return; }
  zero=$(sed -n 's/.*"zero_commands_after_stop_s": \([-0-9.]*\).*/\1/p' /tmp/rig.json)
  echo "guest_flight: ESC commands zero $zero s after the AHRS stopped"
  awk -v z="$zero" 'BEGIN { exit !(z >= 0 && z < 0.5) }' ||
    { why="ESC commands not zero within 0.5 s of the AHRS stopping"; return; }
  grep -q '"received": [1-9]' /tmp/fw.json || { why="lqdg-fw received no LCM command"; return; }
  grep -q '"arm": 1' /tmp/fw.json || { why="lqdg-fw did not accept exactly one arm"; return; }
  grep -q '"heartbeat": [1-9]' /tmp/fw.json || { why="lqdg-fw accepted no heartbeat"; return; }
  echo "guest_flight: loop overruns $overruns of $steps steps"
  verdict=pass
}

for attempt in 1 2; do
  echo "guest_flight: flight $attempt"
  fly
  case $verdict in
    pass) echo "guest_flight: all checks passed"; exit 0 ;;
    fail) echo "guest_flight: FAIL: $why"; exit 1 ;;
    slow) echo "guest_flight: not judged: $why" ;;
  esac
done
echo "guest_flight: SKIP: the emulated CPU did not keep real time in two flights ($why)"
exit 77
