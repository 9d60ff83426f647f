#!/usr/bin/env bash
# LCM telemetry over real UDP multicast, end to end, inside a private network namespace (ctest
# "lcm_udpm_netns"): `unshare -n` gives a namespace with only a loopback device, which is
# brought up with a route for 224.0.0.0/4, so the multicast never reaches a real network. A
# subscriber (lqdg-lcm-peer subscribe) and a publisher (lqdg-lcm-peer publish, through
# lqdg::host::LcmTelemetry) run in it on udpm://239.255.76.67:7667?ttl=0; the subscriber must
# receive and decode every one of N telemetry records, N truth records and their events.
#   usage: test_udpm_netns.sh <lqdg-lcm-peer> <scratch directory> [N]
# Exit 77 (ctest SKIP_RETURN_CODE) with the reason if a network namespace cannot be made here.
set -u

PEER=${1:?lqdg-lcm-peer binary}
WORK=${2:?scratch directory}
N=${3:-1000}
URL='udpm://239.255.76.67:7667?ttl=0'
SKIP=77

mkdir -p "$WORK"
rm -f "$WORK/ready" "$WORK/sub.out" "$WORK/pub.out"

export PEER WORK N URL
# The namespace, its loopback and the multicast route: tests/support/in_netns.sh (77 when no
# namespace can be made here, 90 when the route cannot be set).
bash "$(dirname "${BASH_SOURCE[0]}")/../support/in_netns.sh" bash -c '
  set -u
  "$PEER" subscribe --url "$URL" --count "$N" --timeout-s 20 --ready "$WORK/ready" \
      >"$WORK/sub.out" 2>&1 &
  sub=$!
  for _ in $(seq 200); do [ -e "$WORK/ready" ] && break; sleep 0.05; done
  if [ ! -e "$WORK/ready" ]; then
    echo "the subscriber never got ready"; kill "$sub" 2>/dev/null; exit 91
  fi
  "$PEER" publish --url "$URL" --count "$N" --period-us 1000 >"$WORK/pub.out" 2>&1
  pub_rc=$?
  wait "$sub"
  sub_rc=$?
  echo "publisher (exit $pub_rc):"; sed "s/^/  /" "$WORK/pub.out"
  echo "subscriber (exit $sub_rc):"; sed "s/^/  /" "$WORK/sub.out"
  [ "$pub_rc" -eq 0 ] && [ "$sub_rc" -eq 0 ]
'
rc=$?
case $rc in
  77) exit $SKIP ;;
  0) echo "PASS: $N telemetry + $N truth records over UDP multicast, all received intact" ;;
  90) echo "FAIL: could not set up loopback multicast in the namespace"; exit 1 ;;
  *) echo "FAIL (exit $rc)"; exit 1 ;;
esac
