#!/usr/bin/env bash
# lqdg-log record (lqdg-log-record) end to end (ctest "lcm_log_record"; issue 14), in a private
# network namespace (tests/support/in_netns.sh):
#   1. it records two lqdg-sil --realtime flights (lqdg, lqr) over UDP multicast, stops by
#      itself (--idle-stop), exits 0 and reports 0 lost on every channel;
#   2. the log is a standard LCM log that joins: lqdg-lcm-logcheck join (lcm::LogFile reader)
#      rebuilds lqdg-sil's two CSVs byte for byte from it;
#   3. lcm-logplayer reads it: played back (--speed 4) while a second lqdg-log record listens,
#      the copy holds as many messages per channel and again 0 lost;
#   4. a playback of only some of the telemetry (lcm-logplayer -e of a log with gaps is not
#      possible, so the log is replayed with the telemetry channel left out) is reported: the
#      publisher's stats_t counts show every telemetry message as not received, exit 1;
#   5. refusals: an existing log without --force, an unusable URL (exit 3), a bad flag and a
#      config file with an unknown key (exit 2, file:line:col); --count of a log cut inside a
#      record (exit 1, the bytes not read named), of a file with no LCM record (exit 3).
#   usage: test_log_record.sh <lqdg-log-record> <lqdg-lcm-logcheck> <lqdg-sil> <scratch dir>
set -u
REC=${1:?lqdg-log-record}
CHECK=${2:?lqdg-lcm-logcheck}
SIL=${3:?lqdg-sil}
WORK=${4:?scratch directory}
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
rm -rf "$WORK"
mkdir -p "$WORK/sil" "$WORK/joined"
printf '[scenario]\nname = "level"\ndescription = "level hold: the recorder test flight"\nduration_s = 1.0\n' \
  >"$WORK/level.toml"
export REC CHECK SIL WORK
bash "$HERE/../support/in_netns.sh" bash -c '
  set -u
  URL="udpm://239.255.76.67:7667?ttl=0"
  status=0
  fail() { echo "FAIL $*"; status=1; }
  wait_ready() {  # <stderr file of a recorder>
    for _ in $(seq 200); do grep -q "recording" "$1" 2>/dev/null && return 0; sleep 0.05; done
    return 1
  }
  # 1. Record two flights.
  "$REC" "$WORK/flight.lcmlog" --url "$URL" --idle-stop 2 >"$WORK/rec.out" 2>"$WORK/rec.err" &
  rec=$!
  wait_ready "$WORK/rec.err" || { echo "FAIL: recorder never ready"; cat "$WORK/rec.err"; kill $rec; exit 1; }
  "$SIL" --realtime --controller lqdg,lqr --scenario "$WORK/level.toml" --no-plots -q \
      --lcm-url "$URL" --out "$WORK/sil" >"$WORK/sil.out" 2>&1 || fail "lqdg-sil exited $?"
  wait $rec; rc=$?
  cat "$WORK/rec.out"
  [ $rc -eq 0 ] || fail "the recorder exited $rc (0: nothing lost)"
  grep -q "^lost: 0 messages" "$WORK/rec.out" || fail "the report does not say 0 lost"
  grep -q "LQDG_TELEMETRY .* 2 .* 0 .* 0 .*0 of [1-9]" "$WORK/rec.out" ||
    fail "telemetry: not 2 flights, 0 lost by the steps and 0 by the publisher counts"
  # 3. lcm-logplayer reads the log: its playback recorded again holds the same messages.
  if command -v lcm-logplayer >/dev/null; then
    "$REC" "$WORK/replay.lcmlog" --url "$URL" --idle-stop 2 >"$WORK/replay.out" 2>"$WORK/replay.err" &
    rec=$!
    wait_ready "$WORK/replay.err" || { echo "FAIL: recorder never ready"; kill $rec; exit 1; }
    lcm-logplayer --speed=4 --lcm-url="$URL" "$WORK/flight.lcmlog" >/dev/null 2>&1 ||
      fail "lcm-logplayer could not play the log"
    wait $rec; rc=$?
    [ $rc -eq 0 ] || fail "recording the playback exited $rc"
    a=$(grep -E "^  LQDG_" "$WORK/rec.out" | awk "{print \$1, \$2}")
    b=$(grep -E "^  LQDG_" "$WORK/replay.out" | awk "{print \$1, \$2}")
    if [ "$a" = "$b" ]; then echo "ok   lcm-logplayer plays the log: the same messages per channel ($(echo $a))"
    else fail "the playback differs: recorded [$a], played back [$b]"; fi
    # 4. The playback without the telemetry channel: the publisher counts show it all missing.
    "$REC" "$WORK/partial.lcmlog" --url "$URL" --idle-stop 2 >"$WORK/partial.out" 2>"$WORK/partial.err" &
    rec=$!
    wait_ready "$WORK/partial.err" || { echo "FAIL: recorder never ready"; kill $rec; exit 1; }
    lcm-logplayer --speed=4 --lcm-url="$URL" -e "^LQDG_(SIL_TRUTH|EVENT|STATS)\$" "$WORK/flight.lcmlog" >/dev/null 2>&1
    wait $rec; rc=$?
    if [ $rc -eq 1 ] && grep -q "^lost: [1-9]" "$WORK/partial.out"; then
      echo "ok   a playback without telemetry: exit 1, $(grep "^lost:" "$WORK/partial.out")"
    else fail "a playback without telemetry: exit $rc: $(cat "$WORK/partial.out")"; fi
  else
    echo "note: no lcm-logplayer (Debian liblcm-bin): playback not tried"
  fi
  # 5. Refusals.
  "$REC" "$WORK/flight.lcmlog" --url "$URL" --duration 0.2 >/dev/null 2>"$WORK/err"; rc=$?
  [ $rc -eq 3 ] && grep -q "exists (--force" "$WORK/err" && echo "ok   an existing log without --force: exit 3" ||
    fail "existing log: exit $rc: $(cat "$WORK/err")"
  "$REC" "$WORK/x.lcmlog" --url "udpm://239.255.76.67:99999" --duration 0.2 >/dev/null 2>"$WORK/err"; rc=$?
  [ $rc -eq 3 ] && grep -q "cannot open" "$WORK/err" && echo "ok   an unusable URL: exit 3" ||
    fail "unusable URL: exit $rc: $(cat "$WORK/err")"
  "$REC" "$WORK/x.lcmlog" --queue 5 >/dev/null 2>"$WORK/err"; rc=$?
  [ $rc -eq 2 ] && echo "ok   --queue 5: exit 2" || fail "--queue 5: exit $rc"
  printf "[record]\nurl = \"%s\"\nqueu = 1000\n" "$URL" >"$WORK/bad.toml"
  "$REC" "$WORK/x.lcmlog" --config "$WORK/bad.toml" >/dev/null 2>"$WORK/err"; rc=$?
  [ $rc -eq 2 ] && grep -q "bad.toml:3:1: record.queu" "$WORK/err" &&
    echo "ok   a config file with an unknown key: exit 2, $(cat "$WORK/err")" ||
    fail "config with an unknown key: exit $rc: $(cat "$WORK/err")"
  printf "[record]\nurl = \"%s\"\nduration_s = 0.5\n" "$URL" >"$WORK/good.toml"
  "$REC" "$WORK/empty.lcmlog" --config "$WORK/good.toml" -q >/dev/null 2>"$WORK/err"; rc=$?
  [ $rc -eq 0 ] && [ -e "$WORK/empty.lcmlog" ] && echo "ok   a config file: its duration_s stops the recording" ||
    fail "good config: exit $rc: $(cat "$WORK/err")"
  exit $status
'
rc=$?
[ $rc -eq 77 ] && exit 77
[ $rc -eq 90 ] && { echo "FAIL: no loopback multicast in the namespace"; exit 1; }
[ $rc -eq 0 ] || exit 1
# --count: a log cut inside a record is reported (exit 1), a file of no LCM record refused (3).
head -c 300000 "$WORK/flight.lcmlog" >"$WORK/cut.lcmlog" && head -c 777 /dev/urandom >>"$WORK/cut.lcmlog"
out=$("$REC" --count "$WORK/cut.lcmlog" 2>&1); rc=$?
if [ $rc -eq 1 ] && [[ $out == *"bytes are not a whole LCM record"* ]]; then
  echo "ok   --count of a log cut inside a record: exit 1, the bytes not counted named"
else echo "FAIL --count of a cut log: exit $rc: $out"; exit 1; fi
head -c 4096 /dev/urandom >"$WORK/junk.lcmlog"
out=$("$REC" --count "$WORK/junk.lcmlog" 2>&1); rc=$?
if [ $rc -eq 3 ] && [[ $out == *"holds no LCM record"* ]]; then echo "ok   --count of a file of no LCM record: exit 3"
else echo "FAIL --count of junk: exit $rc: $out"; exit 1; fi
out=$("$REC" --count "$WORK/flight.lcmlog" 2>&1); rc=$?
if [ $rc -eq 0 ] && [[ $out == *"lost: 0 messages"* ]]; then echo "ok   --count of the recorded log: exit 0, 0 lost"
else echo "FAIL --count of the recorded log: exit $rc: $out"; exit 1; fi
# Ctrl-C (SIGINT) and SIGTERM stop a recording cleanly: the report, exit 0 (memq://: no network).
for sig in INT TERM; do
  rm -f "$WORK/sig.lcmlog"
  "$REC" "$WORK/sig.lcmlog" --url memq:// --progress 0 >"$WORK/sig.out" 2>&1 &
  pid=$!
  for _ in $(seq 100); do grep -q recording "$WORK/sig.out" && break; sleep 0.05; done
  kill -$sig $pid; wait $pid; rc=$?
  if [ $rc -eq 0 ] && grep -q "stopped by signal" "$WORK/sig.out"; then echo "ok   SIG$sig stops the recording: exit 0, the report"
  else echo "FAIL SIG$sig: exit $rc: $(cat "$WORK/sig.out")"; exit 1; fi
done
# 2. The log joins and rebuilds lqdg-sil's CSVs (outside the namespace: a file only).
"$CHECK" join --log "$WORK/flight.lcmlog" --out "$WORK/joined" --controllers lqdg,lqr ||
  { echo "FAIL: the recorded log does not join"; exit 1; }
for c in lqdg lqr; do
  cmp -s "$WORK/sil/$c.csv" "$WORK/joined/$c.csv" ||
    { echo "FAIL $c: the CSV from the recorded log differs from lqdg-sil's"; exit 1; }
  echo "ok   $c: the recorded log's joined pairs give lqdg-sil's $c.csv byte for byte"
done
echo PASS
