#!/usr/bin/env bash
# tools/lcm-spy (ctest "lcm_spy_script"): --help, the java command it builds (types jar on the
# CLASSPATH, lcm.jar + jchart2d.jar on -cp, lcm.spy.Spy, the LCM URL passed through), its
# errors, and that the command really starts lcm.spy.Spy (spy's own --help needs no display).
#   usage: test_lcm_spy_script.sh <tools/lcm-spy> <types jar>
set -u

SPY=${1:?tools/lcm-spy}
JAR=${2:?types jar}
failures=0
pass() { echo "ok   $*"; }
fail() { failures=$((failures + 1)); echo "FAIL $*"; }

out=$("$SPY" --help 2>&1); rc=$?
[ $rc -eq 0 ] && grep -q -- "--lcm-url" <<<"$out" && grep -q -- "--jar" <<<"$out" &&
  pass "--help" || fail "--help (exit $rc): $out"

out=$("$SPY" --jar "$JAR" --print-command 2>&1); rc=$?
if [ $rc -eq 0 ] && grep -qF "CLASSPATH=$JAR" <<<"$out" &&
   grep -qF "/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar" <<<"$out" &&
   grep -qF "lcm.spy.Spy" <<<"$out" &&
   grep -qF -- "--lcm-url=udpm://239.255.76.67:7667\?ttl=0" <<<"$out" &&
   grep -qF -- "-Djava.net.preferIPv4Stack=true" <<<"$out"; then
  pass "the default command"
else
  fail "the default command (exit $rc): $out"
fi

out=$("$SPY" --jar "$JAR" --lcm-url 'udpm://239.255.76.68:7668?ttl=0' --print-command 2>&1)
grep -qF -- "--lcm-url=udpm://239.255.76.68:7668\?ttl=0" <<<"$out" &&
  pass "--lcm-url passes through" || fail "--lcm-url: $out"

out=$("$SPY" --jar /nonexistent/types.jar 2>&1); rc=$?
[ $rc -ne 0 ] && grep -q "does not exist" <<<"$out" && pass "a missing jar is an error" ||
  fail "a missing jar (exit $rc): $out"

out=$("$SPY" --bogus 2>&1); rc=$?
[ $rc -eq 2 ] && pass "an unknown argument is an error" || fail "unknown argument (exit $rc)"

out=$(DISPLAY= timeout 60 "$SPY" --jar "$JAR" -- --help 2>&1)
grep -q "lcm-spy is the Lightweight" <<<"$out" && pass "the command starts lcm.spy.Spy" ||
  fail "lcm.spy.Spy did not start: $out"

[ "$failures" -eq 0 ] && echo "PASS" || { echo "$failures failure(s)"; exit 1; }
