#!/usr/bin/env bash
# The firmware's programs on a host without CAN (registered as ctest "cli_lqdg_fw"):
#   usage: test_lqdg_fw.sh <lqdg-fw> <lqdg-rig-sim> <lqdg-cmd> <scratch directory>
# They must refuse, with the reason and a distinct exit status, whatever they cannot do: no
# SocketCAN here (or no such interface on a machine with CAN), a bad config, a bad option, a
# bad key or counter file. Flying is checked in the VM (vm_flight); commands across a network
# in net_commands.
set -u
FW=${1:?lqdg-fw}
RIG=${2:?lqdg-rig-sim}
CMD=${3:?lqdg-cmd}
WORK=${4:?scratch directory}
rm -rf "$WORK"  # keys and counter files from an earlier run would change the outcomes
mkdir -p "$WORK"
# shellcheck source=tests/cli/checks.sh
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"
no_can() { grep -qE "no SocketCAN|no network interface 'lqdgnone0'" "$1"; }

"$FW" --help >"$WORK/help" 2>&1; rc=$?
check "lqdg-fw --help exits 0" test "$rc" -eq 0
check "lqdg-fw --help names --can and --arm-after" grep -q -- "--arm-after" "$WORK/help"

"$FW" --no-lcm --can lqdgnone0 >"$WORK/out" 2>"$WORK/err"; rc=$?
check "lqdg-fw without the interface exits 3" test "$rc" -eq 3
check "lqdg-fw says why it cannot open the bus" no_can "$WORK/err"

printf '[loop]\nperiod_s = -1\n' >"$WORK/bad.toml"
"$FW" --no-lcm --config "$WORK/bad.toml" >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw with a bad config exits 2" test "$rc" -eq 2
check "lqdg-fw names the config problem" grep -q "lqdg-fw: " "$WORK/err"

"$FW" --no-lcm --controller pid >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw --controller pid exits 2" test "$rc" -eq 2
check "lqdg-fw lists the controllers" grep -q "expected lqdg, lqir, lqr or none" "$WORK/err"

"$FW" --lcm-url 'bogus://nowhere' --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw with an unusable LCM URL exits 3" test "$rc" -eq 3
check "lqdg-fw names the URL" grep -q "bogus://nowhere" "$WORK/err"

"$RIG" --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-rig-sim without the interface exits 3" test "$rc" -eq 3
check "lqdg-rig-sim says why" no_can "$WORK/err"
"$RIG" --initial tilt:3 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-rig-sim --initial tilt:3 exits 2" test "$rc" -eq 2
check "lqdg-rig-sim shows the form" grep -q "expected AXIS:DEGREES, e.g. roll:10" "$WORK/err"

# lqdg-cmd: keys, the sender's state and every refusal, in a private HOME (no firmware runs
# here: an authenticated command gets no answer, exit 3; flying is the net and vm tests).
export HOME=$WORK/home XDG_CONFIG_HOME=$WORK/home/config XDG_STATE_HOME=$WORK/home/state
rm -rf "$HOME"
"$CMD" --help >"$WORK/help" 2>&1; rc=$?
check "lqdg-cmd --help exits 0" test "$rc" -eq 0
check "lqdg-cmd --help names every command" grep -qE "keygen.*" "$WORK/help"
check "lqdg-cmd --help documents the exit status" grep -q "3 no answer within --timeout" "$WORK/help"
"$CMD" --lcm-url memq:// --timeout 0.2 arm 2>"$WORK/err"; rc=$?
check "lqdg-cmd without a key exits 2" test "$rc" -eq 2
check "lqdg-cmd says how to make a key" grep -q "lqdg-cmd keygen" "$WORK/err"
"$CMD" keygen 2>"$WORK/err"; rc=$?
check "lqdg-cmd keygen exits 0" test "$rc" -eq 0
check "the key is mode 600" test "$(stat -c %a "$XDG_CONFIG_HOME/lqdg/command.key")" = 600
"$CMD" keygen 2>"$WORK/err"; rc=$?
check "a second keygen refuses to overwrite (exit 2)" test "$rc" -eq 2
check "  ... and says so" grep -q "never overwrites" "$WORK/err"
"$CMD" keygen --if-missing 2>"$WORK/err"; rc=$?
check "keygen --if-missing keeps it (exit 0)" test "$rc" -eq 0
"$CMD" keygen --out "$WORK/board.key" --mode 640 --group "$(id -gn)" 2>/dev/null; rc=$?
check "keygen --mode 640 --group exits 0" test "$rc" -eq 0
check "  ... mode 640" test "$(stat -c %a "$WORK/board.key")" = 640
"$CMD" keygen --out "$WORK/k2" --mode 644 2>/dev/null; rc=$?
check "keygen --mode 644 is refused" test "$rc" -eq 2
"$CMD" --lcm-url memq:// --timeout 0.2 arm 2>"$WORK/err"; rc=$?
check "lqdg-cmd arm with nobody answering exits 3" test "$rc" -eq 3
check "  ... and says there was no answer" grep -q "no answer" "$WORK/err"
"$CMD" --lcm-url memq:// --no-wait setpoint roll:5 pitch:-2.5; rc=$?
check "lqdg-cmd --no-wait setpoint exits 0 (sent)" test "$rc" -eq 0
check "the sender's counter file exists" bash -c "ls '$XDG_STATE_HOME'/lqdg/sender-* >/dev/null"
"$CMD" --lcm-url memq:// --insecure --no-wait arm 2>"$WORK/err"; rc=$?
check "lqdg-cmd --insecure --no-wait exits 0" test "$rc" -eq 0
check "  ... with a warning" grep -q "unauthenticated" "$WORK/err"
for bad in roll:five roll:nan pitch:inf roll: roll:5deg "roll:5 roll:6" tilt:3 roll:0x10 \
           roll:1e400 "roll:+-5" yaw:-inf; do
  # shellcheck disable=SC2086
  "$CMD" --lcm-url memq:// setpoint $bad 2>"$WORK/err"; rc=$?
  check "lqdg-cmd setpoint $bad exits 2" test "$rc" -eq 2
done
check "lqdg-cmd says what a setpoint looks like" grep -q "roll:DEG" "$WORK/err"
"$CMD" --lcm-url memq:// controller pid 2>"$WORK/err"; rc=$?
check "lqdg-cmd controller pid exits 2" test "$rc" -eq 2
for opt in "--timeout nan" "--timeout inf" "--timeout -inf" "--timeout 0" "--timeout 1e9" \
           "--timeout 1s" "--resend -1" "--resend nan" "--key-id 0" "--key-id 1e3" "--key-id 2147483648" \
           "--sender 4294967295" "--sender -1" "--sender 1.5" "--bogus"; do
  # shellcheck disable=SC2086
  "$CMD" --lcm-url memq:// $opt heartbeat 2>"$WORK/err"; rc=$?
  check "lqdg-cmd $opt exits 2" test "$rc" -eq 2
done
for sub in "hold --rate nan" "hold --rate inf" "hold --rate 0" "hold --duration inf" \
           "hold --duration -1" "hold --status-period nan" "console --rate nan" "console --step inf" \
           "console --step 0" "keygen --key-id nan" "keygen --key-id 0"; do
  # shellcheck disable=SC2086
  "$CMD" --lcm-url memq:// $sub 2>"$WORK/err" </dev/null; rc=$?
  check "lqdg-cmd $sub exits 2" test "$rc" -eq 2
  check "  ... and says why" grep -qE "is not|is outside" "$WORK/err"
done
"$CMD" --help >"$WORK/help" 2>&1
for range in "--timeout FLOAT:\[0.05, 60\] s" "--resend FLOAT:\[0, 10\] s" \
             "--key-id UINT:\[1, 2147483647\]" "--sender UINT:\[1, 2147483647\]"; do
  check "lqdg-cmd --help shows the range: $range" grep -qE -- "$range" "$WORK/help"
done
"$CMD" hold --help >"$WORK/help" 2>&1
check "lqdg-cmd hold --help shows the ranges" \
  bash -c "grep -qE -- '--rate FLOAT:\[1, 100\] Hz' '$WORK/help' && grep -qE -- '--duration FLOAT:\[0, 86400\] s' '$WORK/help'"
"$CMD" console --help >"$WORK/help" 2>&1
check "lqdg-cmd console --help shows the ranges" grep -qE -- "--step FLOAT:\[0.1, 10\] deg" "$WORK/help"
"$CMD" --lcm-url memq:// 2>/dev/null; rc=$?
check "lqdg-cmd without a command exits 2" test "$rc" -eq 2
"$CMD" --lcm-url 'bogus://x' heartbeat 2>"$WORK/err"; rc=$?
check "lqdg-cmd with an unusable LCM URL exits 3" test "$rc" -eq 3
chmod 644 "$XDG_CONFIG_HOME/lqdg/command.key"
"$CMD" --lcm-url memq:// --timeout 0.2 heartbeat 2>"$WORK/err"; rc=$?
check "a key readable by others is refused (exit 2)" test "$rc" -eq 2
check "  ... with the fix" grep -q "chmod 640" "$WORK/err"
chmod 600 "$XDG_CONFIG_HOME/lqdg/command.key"
"$CMD" --lcm-url memq:// --timeout 0.2 hold --duration 0.3 --status-period 0 2>"$WORK/err"; rc=$?
check "lqdg-cmd hold --duration ends with a disarm nobody answers (exit 3)" test "$rc" -eq 3
check "  ... it says so" grep -q "disarm: no answer" "$WORK/err"
printf 'q' | "$CMD" --lcm-url memq:// --timeout 0.2 console 2>"$WORK/err"; rc=$?
check "lqdg-cmd console quits on q with a disarm (exit 3: nobody answers)" test "$rc" -eq 3
check "  ... and lists its keys" grep -q "a arm" "$WORK/err"

# lqdg-fw's command options.
"$FW" --help >"$WORK/help" 2>&1
check "lqdg-fw --help names --key-file and --insecure-commands" \
  bash -c "grep -q -- --key-file '$WORK/help' && grep -q -- --insecure-commands '$WORK/help'"
"$FW" --key-file "$WORK/none.key" --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw --key-file that is not there exits 2" test "$rc" -eq 2
chmod 644 "$WORK/board.key"
"$FW" --key-file "$WORK/board.key" --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw with a key open to others exits 2" test "$rc" -eq 2
check "  ... and says how to fix it" grep -q "chmod 640" "$WORK/err"
chmod 640 "$WORK/board.key"
printf 'garbage\n' >"$WORK/counters"
"$FW" --key-file "$WORK/board.key" --counter-file "$WORK/counters" --lcm-url memq:// \
  --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw with a bad counter file exits 2" test "$rc" -eq 2
check "  ... naming it" grep -q "bad command counter file" "$WORK/err"
"$FW" --key-file "$WORK/board.key" --counter-file "$WORK/no/such/dir/c" --lcm-url memq:// \
  --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw with an unwritable counter file exits 3" test "$rc" -eq 3
"$FW" --insecure-commands --lcm-url memq:// --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw --insecure-commands warns at start" grep -q "NOT authenticated" "$WORK/err"
"$FW" --insecure-commands --key-file "$WORK/board.key" --can lqdgnone0 >/dev/null 2>&1; rc=$?
check "lqdg-fw --insecure-commands with --key-file is refused" test "$rc" -ne 0
"$FW" --key-file "$WORK/board.key" --counter-file "$WORK/c2" --lcm-url memq:// \
  --can lqdgnone0 >/dev/null 2>"$WORK/err"
check "lqdg-fw says where its keys come from" grep -q "1 key(s) from" "$WORK/err"
HOME=/nonexistent "$FW" --lcm-url memq:// --can lqdgnone0 --key-file /dev/null >/dev/null 2>"$WORK/err"; rc=$?
check "lqdg-fw --key-file /dev/null (not a regular file) exits 2" test "$rc" -eq 2

# Every kind of bad key file, through both programs: lqdg-fw --key-file, lqdg-cmd --key-file
# and lqdg-cmd's default ($XDG_CONFIG_HOME/lqdg/command.key). Each is exit 2 (never a signal,
# never a hang on a FIFO) with the file's name and the reason.
HEX=$(printf 'a%.0s' $(seq 64))
make_bad() {  # make_bad KIND PATH: PATH becomes a bad key file of that kind
  local kind=$1 p=$2
  mkdir -p "$(dirname "$p")"
  rm -rf "$p"
  case $kind in
    directory) mkdir "$p" ;;
    fifo) mkfifo "$p" ;;
    device) ln -s /dev/zero "$p" ;;
    empty) : >"$p" ;;
    oversized) head -c 20000 /dev/zero | tr '\0' '#' >"$p" ;;
    truncated) printf 'lqdg-command-key-v1 5 %s\n' "${HEX:0:63}" >"$p" ;;
    too-long) printf 'lqdg-command-key-v1 5 %sab\n' "$HEX" >"$p" ;;
    encoding) printf '\xef\xbb\xbflqdg-command-key-v1 5 %s\n' "$HEX" >"$p" ;;
    binary) head -c 300 /dev/urandom >"$p" ;;
    trailing) printf 'lqdg-command-key-v1 5 %s extra\n' "$HEX" >"$p" ;;
    key-id) printf 'lqdg-command-key-v1 0x05 %s\n' "$HEX" >"$p" ;;
    world-readable) printf 'lqdg-command-key-v1 5 %s\n' "$HEX" >"$p"; chmod 644 "$p" ;;
    group-writable) printf 'lqdg-command-key-v1 5 %s\n' "$HEX" >"$p"; chmod 660 "$p" ;;
  esac
  case $kind in world-readable | group-writable | directory | fifo | device) ;; *) chmod 600 "$p" ;; esac
}
declare -A REASON=([directory]="directory" [fifo]="FIFO" [device]="device" [empty]="empty"
  [oversized]="more than the limit" [truncated]="64 hex digits" [too-long]="64 hex digits"
  [encoding]="not a key line" [binary]="not a key line" [trailing]="not a key line"
  [key-id]="key id '0x05'" [world-readable]="open to others" [group-writable]="writable by its group")
for kind in directory fifo device empty oversized truncated too-long encoding binary trailing \
            key-id world-readable group-writable; do
  bad=$WORK/badkeys/$kind.key
  make_bad "$kind" "$bad"
  timeout 10 "$FW" --key-file "$bad" --counter-file "$WORK/c-bad" --lcm-url memq:// \
    --can lqdgnone0 >/dev/null 2>"$WORK/err"; rc=$?
  check "lqdg-fw --key-file ($kind) exits 2" test "$rc" -eq 2
  check "  ... naming the file and why: ${REASON[$kind]}" \
    bash -c "grep -qF -- '$bad' '$WORK/err' && grep -qF -- \"${REASON[$kind]}\" '$WORK/err'"
  timeout 10 "$CMD" --key-file "$bad" --lcm-url memq:// --timeout 0.2 heartbeat 2>"$WORK/err"; rc=$?
  check "lqdg-cmd --key-file ($kind) exits 2" test "$rc" -eq 2
  check "  ... naming the file and why" \
    bash -c "grep -qF -- '$bad' '$WORK/err' && grep -qF -- \"${REASON[$kind]}\" '$WORK/err'"
  xdg=$WORK/xdg-$kind
  make_bad "$kind" "$xdg/lqdg/command.key"
  XDG_CONFIG_HOME=$xdg timeout 10 "$CMD" --lcm-url memq:// --timeout 0.2 heartbeat 2>"$WORK/err"; rc=$?
  check "lqdg-cmd with \$XDG_CONFIG_HOME/lqdg/command.key ($kind) exits 2" test "$rc" -eq 2
  check "  ... naming it" grep -qF -- "$xdg/lqdg/command.key" "$WORK/err"
done
(cd "$WORK/badkeys" && "$CMD" --key-file LCMnone.key --lcm-url memq:// heartbeat 2>"$WORK/err"); rc=$?
check "lqdg-cmd --key-file LCMnone.key (missing; a name that starts like LCM's errors) exits 2" \
  test "$rc" -eq 2
# The modes a key may have: 0600 and 0640 (the board's, root:<firmware group>) are taken.
for m in 600 640 400 440; do
  printf 'lqdg-command-key-v1 5 %s\n' "$HEX" >"$WORK/badkeys/mode.key"; chmod "$m" "$WORK/badkeys/mode.key"
  "$FW" --key-file "$WORK/badkeys/mode.key" --counter-file "$WORK/c-mode" --lcm-url memq:// \
    --can lqdgnone0 >/dev/null 2>"$WORK/err"
  check "lqdg-fw takes a key of mode $m" grep -q "1 key(s) from" "$WORK/err"
done
"$CMD" keygen --out "$WORK/badkeys/fifo.key" --force 2>"$WORK/err"; rc=$?
check "lqdg-cmd keygen --force over a FIFO exits 2" test "$rc" -eq 2
check "  ... and leaves it" test -p "$WORK/badkeys/fifo.key"
"$CMD" keygen --out "$WORK/badkeys/directory.key" --if-missing 2>"$WORK/err"; rc=$?
check "lqdg-cmd keygen --if-missing on a directory exits 2" test "$rc" -eq 2

# The board's key as the package's postinst makes it (tools/scripts/install-command-key.sh).
INSTALL_KEY=$(dirname "${BASH_SOURCE[0]}")/../../tools/scripts/install-command-key.sh
grp=$(id -gn)
bash "$INSTALL_KEY" --group "$grp" --etc "$WORK/etc" --state "$WORK/state" --lqdg-cmd "$CMD" \
  2>"$WORK/err"; rc=$?
check "install-command-key.sh exits 0" test "$rc" -eq 0
check "  ... the key is 640, the group's" test "$(stat -c '%a %G' "$WORK/etc/command.key")" = "640 $grp"
check "  ... the counter directory is 770" test "$(stat -c %a "$WORK/state")" = 770
first=$(sha256sum <"$WORK/etc/command.key")
bash "$INSTALL_KEY" --group "$grp" --etc "$WORK/etc" --state "$WORK/state" --lqdg-cmd "$CMD" \
  2>"$WORK/err"; rc=$?
check "install-command-key.sh again exits 0" test "$rc" -eq 0
check "  ... and keeps the key" test "$(sha256sum <"$WORK/etc/command.key")" = "$first"
"$FW" --key-file "$WORK/etc/command.key" --counter-file "$WORK/state/command-counters" \
  --lcm-url memq:// --can lqdgnone0 >/dev/null 2>"$WORK/err"
check "  ... lqdg-fw reads that key" grep -q "1 key(s) from" "$WORK/err"
bash "$INSTALL_KEY" --group lqdg-no-such-group --etc "$WORK/etc2" --lqdg-cmd "$CMD" 2>"$WORK/err"; rc=$?
check "install-command-key.sh without the group exits 1" test "$rc" -eq 1
check "  ... and makes no key" test ! -e "$WORK/etc2/command.key"

finish
