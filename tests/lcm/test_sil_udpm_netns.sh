#!/usr/bin/env bash
# lqdg-sil's telemetry over real UDP multicast, end to end, in a private network namespace
# (ctest "lcm_sil_udpm_netns"; see test_udpm_netns.sh for the namespace): lqdg-sil flies 1 s
# of the default scenario in --realtime mode and publishes on udpm://239.255.76.67:7667?ttl=0;
# lqdg-lcm-peer listen, built from the same .lcm files, must receive and decode every
# telemetry, truth and event message lqdg-sil's final stats report says it published, with
# consecutive steps, and nothing dropped.
#   usage: test_sil_udpm_netns.sh <lqdg-lcm-peer> <lqdg-sil> <scratch directory>
# Exit 77 (skipped) with the reason if a network namespace cannot be made here.
set -u
PEER=${1:?lqdg-lcm-peer}
SIL=${2:?lqdg-sil}
WORK=${3:?scratch directory}
URL='udpm://239.255.76.67:7667?ttl=0'
mkdir -p "$WORK"
rm -f "$WORK/ready"
# One second of level hold: the default scenario's events come later and a flight cut before
# them is refused (they would never be flown).
printf '[scenario]\nname = "level"\ndescription = "level hold: the LCM test flight"\nduration_s = 1.0\n' \
  >"$WORK/level.toml"
if ! command -v unshare >/dev/null || ! command -v ip >/dev/null; then
  echo "SKIPPED: needs unshare (util-linux) and ip (iproute2)"; exit 77
fi
if why=$(unshare -n true 2>&1); then ns=(unshare -n)
elif unshare -rn true 2>/dev/null; then ns=(unshare -rn)
else echo "SKIPPED: cannot make a network namespace (${why:-failed})"; exit 77
fi
export PEER SIL WORK URL
"${ns[@]}" bash -c '
  set -u
  ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 90
  "$PEER" listen --url "$URL" --timeout-s 30 --ready "$WORK/ready" >"$WORK/listen.out" 2>&1 &
  sub=$!
  for _ in $(seq 200); do [ -e "$WORK/ready" ] && break; sleep 0.05; done
  [ -e "$WORK/ready" ] || { echo "listener never ready"; kill $sub; exit 91; }
  "$SIL" --realtime --controller lqdg --scenario "$WORK/level.toml" --no-plots -q --lcm-url "$URL" \
      --out "$WORK/sil" >"$WORK/sil.out" 2>&1
  sil_rc=$?
  wait $sub
  sub_rc=$?
  echo "lqdg-sil (exit $sil_rc):"; sed "s/^/  /" "$WORK/sil.out"
  echo "listener (exit $sub_rc):"; sed "s/^/  /" "$WORK/listen.out"
  [ $sil_rc -eq 0 ] && [ $sub_rc -eq 0 ]
'
rc=$?
case $rc in
  0) echo "PASS: every record lqdg-sil published arrived over UDP multicast" ;;
  90) echo "FAIL: could not set up loopback multicast in the namespace"; exit 1 ;;
  *) echo "FAIL (exit $rc)"; exit 1 ;;
esac
