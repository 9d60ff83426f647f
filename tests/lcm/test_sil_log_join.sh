#!/usr/bin/env bash
# A recorded SIL flight log joins truth and telemetry sample for sample (ctest
# "lcm_sil_log_join"; issue 14; docs/telemetry.md "One clock, and flights"). In a private
# network namespace (as test_udpm_netns.sh), lqdg-lcm-logcheck record writes a standard LCM log
# of what lqdg-sil publishes over UDP multicast while lqdg-sil flies 1 s of level hold in
# --realtime mode with two controllers (two flights in one log, each with its step and t_us
# starting afresh). lqdg-lcm-logcheck join then separates the flights by flight_id, joins
# sil_truth_t to telemetry_t on (flight_id, step) (checking the two carry the same loop-clock
# t_us and release time), and writes each flight's CSV in the SIL's columns from the pairs:
# it must equal, byte for byte, the CSV lqdg-sil wrote for that flight. A pair joined to the
# wrong step, a truth record on another clock, or flights that do not separate all fail here.
#   usage: test_sil_log_join.sh <lqdg-lcm-logcheck> <lqdg-sil> <scratch directory>
# Exit 77 (skipped) with the reason if a network namespace cannot be made here.
set -u
CHECK=${1:?lqdg-lcm-logcheck}
SIL=${2:?lqdg-sil}
WORK=${3:?scratch directory}
URL='udpm://239.255.76.67:7667?ttl=0'
CONTROLLERS=lqdg,lqr
rm -rf "$WORK"
mkdir -p "$WORK/sil" "$WORK/joined"
printf '[scenario]\nname = "level"\ndescription = "level hold: the log join test flight"\nduration_s = 1.0\n' \
  >"$WORK/level.toml"
if ! command -v unshare >/dev/null || ! command -v ip >/dev/null; then
  echo "SKIPPED: needs unshare (util-linux) and ip (iproute2)"; exit 77
fi
if why=$(unshare -n true 2>&1); then ns=(unshare -n)
elif unshare -rn true 2>/dev/null; then ns=(unshare -rn)
else echo "SKIPPED: cannot make a network namespace (${why:-failed})"; exit 77
fi
export CHECK SIL WORK URL CONTROLLERS
"${ns[@]}" bash -c '
  set -u
  ip link set lo up && ip route add 224.0.0.0/4 dev lo || exit 90
  # recv_buf_size: a 4 MiB socket buffer, as lqdg-log record asks for (the default ~200 kB is
  # ~0.2 s of this flight, and a loaded machine can keep the recorder off a core that long)
  "$CHECK" record --url "$URL&recv_buf_size=4194304" --out "$WORK/flight.lcmlog" --timeout-s 60 --ready "$WORK/ready" \
      >"$WORK/record.out" 2>&1 &
  rec=$!
  for _ in $(seq 200); do [ -e "$WORK/ready" ] && break; sleep 0.05; done
  [ -e "$WORK/ready" ] || { echo "recorder never ready"; kill $rec; exit 91; }
  "$SIL" --realtime --controller "$CONTROLLERS" --scenario "$WORK/level.toml" --no-plots -q \
      --lcm-url "$URL" --out "$WORK/sil" >"$WORK/sil.out" 2>&1
  sil_rc=$?
  wait $rec
  rec_rc=$?
  echo "lqdg-sil (exit $sil_rc):"; sed "s/^/  /" "$WORK/sil.out"
  echo "recorder (exit $rec_rc):"; sed "s/^/  /" "$WORK/record.out"
  [ $sil_rc -eq 0 ] && [ $rec_rc -eq 0 ]
'
rc=$?
case $rc in
  0) ;;
  90) echo "FAIL: could not set up loopback multicast in the namespace"; exit 1 ;;
  *) echo "FAIL: recording (exit $rc)"; exit 1 ;;
esac
"$CHECK" join --log "$WORK/flight.lcmlog" --out "$WORK/joined" --controllers "$CONTROLLERS" ||
  { echo "FAIL: the recorded log does not join"; exit 1; }
status=0
for c in ${CONTROLLERS//,/ }; do
  if cmp -s "$WORK/sil/$c.csv" "$WORK/joined/$c.csv"; then
    echo "$c: the CSV from the log's joined pairs equals lqdg-sil's $c.csv ($(($(wc -l <"$WORK/sil/$c.csv") - 1)) rows)"
  else
    echo "FAIL $c: the CSV from the log differs from lqdg-sil's:"
    diff "$WORK/sil/$c.csv" "$WORK/joined/$c.csv" | head -5
    status=1
  fi
done
[ $status -eq 0 ] && echo "PASS: every truth sample of both flights pairs with its own telemetry step"
exit $status
