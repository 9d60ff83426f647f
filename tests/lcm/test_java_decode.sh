#!/usr/bin/env bash
# The Java types jar decodes what C++ encodes, the way lcm-spy does (ctest "lcm_java_decode"):
# lqdg-lcm-peer sample publishes one record of each kind through lqdg::host::LcmTelemetry on
# memq:// and writes the exact bytes of each message with the values they must decode to;
# DecodeCheck (tests/lcm/DecodeCheck.java) finds each message's class by its fingerprint in
# lcm-spy's own type database and compares every field. Then two negative controls: a
# corrupted fingerprint and a wrong expected value must both make DecodeCheck fail.
#   usage: test_java_decode.sh <lqdg-lcm-peer> <java> <classpath> <scratch directory>
set -u

PEER=${1:?lqdg-lcm-peer binary}
JAVA=${2:?java}
CP=${3:?classpath: lcm.jar, the types jar, DecodeCheck.class}
WORK=${4:?scratch directory}
TYPES="telemetry_t event_t sil_truth_t stats_t"

failures=0
fail() { failures=$((failures + 1)); echo "FAIL $*"; }

rm -rf "$WORK" && mkdir -p "$WORK/bad"
"$PEER" sample --out "$WORK" || { echo "FAIL lqdg-lcm-peer sample"; exit 1; }
# shellcheck disable=SC2086
if ! "$JAVA" -Djava.net.preferIPv4Stack=true -cp "$CP" DecodeCheck "$WORK" $TYPES; then
  fail "DecodeCheck on the C++ bytes"
fi

# Negative control 1: flip a bit of telemetry_t's fingerprint: spy's database must not know it.
cp "$WORK"/telemetry_t.* "$WORK/bad/"
first=$(od -An -tu1 -N1 "$WORK/telemetry_t.bin" | tr -d ' ')
printf "\\x$(printf %02x $((first ^ 1)))" |
  dd of="$WORK/bad/telemetry_t.bin" bs=1 count=1 conv=notrunc status=none
if cmp -s "$WORK/telemetry_t.bin" "$WORK/bad/telemetry_t.bin" ||
   [ "$(stat -c %s "$WORK/bad/telemetry_t.bin")" != "$(stat -c %s "$WORK/telemetry_t.bin")" ]; then
  fail "could not corrupt the copy"
fi
out=$("$JAVA" -cp "$CP" DecodeCheck "$WORK/bad" telemetry_t 2>&1)
if [ $? -eq 0 ] || ! grep -q "no class for fingerprint" <<<"$out"; then
  fail "a corrupted fingerprint was not refused: $out"
else
  echo "ok   a corrupted fingerprint is refused"
fi

# Negative control 2: one wrong expected value must be reported by name.
cp "$WORK"/telemetry_t.* "$WORK/bad/"
sed -i 's/^late_steps .*/late_steps 12345/' "$WORK/bad/telemetry_t.expected"
out=$("$JAVA" -cp "$CP" DecodeCheck "$WORK/bad" telemetry_t 2>&1)
if [ $? -eq 0 ] || ! grep -q "late_steps: decoded" <<<"$out"; then
  fail "a wrong value was not reported: $out"
else
  echo "ok   a wrong value is reported"
fi

[ "$failures" -eq 0 ] && echo "PASS" || { echo "$failures failure(s)"; exit 1; }
