#!/usr/bin/env bash
# lcm-spy opens its window and decodes every channel of a live SIL flight (ctest
# "lcm_spy_xvfb"; issue 14). In a private network namespace (tests/support/in_netns.sh), under
# Xvfb (xvfb-run: a real X display, so Swing and AWT run as on a desktop), SpyCheck.java starts
# lcm.spy.Spy as tools/lcm-spy does (the types jar on the classpath, IPv4) and reads spy's
# channel table from its window; once the window is up, lqdg-sil flies 1.5 s of level hold
# with --realtime. Every channel (LQDG_TELEMETRY, LQDG_SIL_TRUTH, LQDG_EVENT, LQDG_STATS) must
# be listed with its type's name (not "?? <fingerprint>"), messages and none undecodable. The
# screenshot is left in the scratch directory (docs/images/lcm-spy-sil.png is one of these).
#   usage: test_lcm_spy_xvfb.sh <java> <classpath: lcm.jar:jchart2d.jar:types jar:SpyCheck dir>
#          <lqdg-sil> <scratch directory>
# Exit 77 (skipped) with the reason without xvfb-run/Xvfb, a Java runtime with AWT
# (default-jre), or a network namespace.
set -u
JAVA=${1:?java}
CP=${2:?classpath}
SIL=${3:?lqdg-sil}
WORK=${4:?scratch directory}
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
command -v xvfb-run >/dev/null && command -v Xvfb >/dev/null ||
  { echo "SKIPPED: no xvfb-run/Xvfb (Debian package xvfb; tools/quickstart installs it)"; exit 77; }
home=$("$JAVA" -XshowSettings:properties -version 2>&1 | awk -F' = ' '/java.home/ { print $2 }')
[ -n "$home" ] && [ -e "$home/lib/libawt_xawt.so" ] ||
  { echo "SKIPPED: $JAVA has no AWT for a window ($home/lib/libawt_xawt.so; Debian default-jre)"; exit 77; }
rm -rf "$WORK" && mkdir -p "$WORK/sil"
printf '[scenario]\nname = "level"\ndescription = "level hold: lcm-spy under Xvfb"\nduration_s = 1.5\n' \
  >"$WORK/level.toml"
export JAVA CP SIL WORK
bash "$HERE/../support/in_netns.sh" bash -c '
  URL="udpm://239.255.76.67:7667?ttl=0"
  xvfb-run -a -s "-screen 0 1280x720x24" "$JAVA" -Djava.net.preferIPv4Stack=true -cp "$CP" \
      SpyCheck "$URL" "$WORK/ready" "$WORK/lcm-spy.png" 90 \
      LQDG_TELEMETRY=telemetry_t LQDG_SIL_TRUTH=sil_truth_t LQDG_EVENT=event_t \
      LQDG_STATS=stats_t >"$WORK/spy.out" 2>"$WORK/spy.err" &
  spy=$!
  for _ in $(seq 600); do [ -e "$WORK/ready" ] && break; kill -0 $spy 2>/dev/null || break; sleep 0.1; done
  if ! [ -e "$WORK/ready" ]; then
    echo "FAIL: lcm-spy never showed its window"; cat "$WORK/spy.out" "$WORK/spy.err"; kill $spy 2>/dev/null; exit 1
  fi
  "$SIL" --realtime --controller lqdg --scenario "$WORK/level.toml" --no-plots -q \
      --lcm-url "$URL" --out "$WORK/sil" >"$WORK/sil.out" 2>&1 || { echo "FAIL: lqdg-sil exited $?"; cat "$WORK/sil.out"; }
  wait $spy; rc=$?
  cat "$WORK/spy.out"
  [ $rc -eq 0 ] || { echo "spy stderr:"; tail -20 "$WORK/spy.err"; }
  exit $rc
'
rc=$?
[ $rc -eq 77 ] && exit 77
[ $rc -eq 0 ] && [ -s "$WORK/lcm-spy.png" ] || exit 1
echo "screenshot: $WORK/lcm-spy.png ($(stat -c %s "$WORK/lcm-spy.png") bytes)"
