#!/usr/bin/env bash
# lqdg-log record against lcm-logger on the same flight, under load (issue 14; the numbers are
# in docs/telemetry.md "Recording a flight"). In a private network namespace (root, or
# unprivileged user namespaces), for each run: lcm-logger and lqdg-log-record both subscribe to
# the same UDP multicast URL; the load starts (stress-ng, 2 CPU workers per core and 1 I/O worker,
# at the same priority as the recorders: both cores busy; without stress-ng, as many busy loops);
# lqdg-sil flies SECONDS of
# level hold in --realtime mode at 500 Hz (telemetry and truth: 1000 messages/s); then both logs
# are counted the same way (lqdg-log-record --count: steps missing within each flight, and the
# messages the publisher's own stats_t counts say it published that the log does not hold).
#
#   tools/scripts/bench-recorder.sh [--runs 3] [--seconds 20] [--load stress|busy|none]
#                                   [--build build/ci]
# Needs lqdg-sil and lqdg-log-record built in --build (cmake --build --preset ci --target
# lqdg-sil lqdg-log-record), lcm-logger (Debian liblcm-bin) and, for --load stress, stress-ng.
# Prints one line per run and the totals. Exit 0 when the runs completed (whatever was lost),
# 1 if a run failed, 2 on bad usage, 77 if no network namespace can be made.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
runs=3 seconds=20 load=stress build="$repo/build/ci"
while (($#)); do
  case "$1" in
    --runs) runs=${2:?}; shift 2 ;;
    --seconds) seconds=${2:?}; shift 2 ;;
    --load) load=${2:?}; shift 2 ;;
    --build) build=$(cd "${2:?}" && pwd); shift 2 ;;
    -h | --help) sed -n '2,18p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench-recorder.sh: unknown argument $1 (--help)" >&2; exit 2 ;;
  esac
done
[[ $runs =~ ^[1-9][0-9]?$ ]] || { echo "--runs: 1..99" >&2; exit 2; }
[[ $seconds =~ ^[1-9][0-9]{0,3}$ ]] || { echo "--seconds: 1..9999" >&2; exit 2; }
case $load in stress | busy | none) ;; *) echo "--load: stress, busy or none" >&2; exit 2 ;; esac
if [[ $load == stress ]] && ! command -v stress-ng >/dev/null; then
  echo "bench-recorder.sh: no stress-ng (apt-get install stress-ng): using --load busy" >&2
  load=busy
fi
for p in "$build/bin/lqdg-sil" "$build/bin/lqdg-log-record"; do
  [[ -x $p ]] || { echo "bench-recorder.sh: $p not built" >&2; exit 1; }
done
command -v lcm-logger >/dev/null || { echo "bench-recorder.sh: no lcm-logger (liblcm-bin)" >&2; exit 1; }
work=$(mktemp -d /tmp/bench-recorder.XXXXXX)
printf '[scenario]\nname = "level"\ndescription = "level hold: the recorder benchmark"\nduration_s = %s\n' \
  "$seconds" >"$work/level.toml"
export SIL="$build/bin/lqdg-sil" REC="$build/bin/lqdg-log-record" WORK="$work" LOAD="$load" SECONDS_FLY="$seconds"
echo "recorder benchmark: $runs runs of a ${seconds} s lqdg-sil --realtime flight (500 Hz), load: $load, $(nproc) cores"
printf '%-4s %10s %18s %18s\n' run published "lcm-logger lost" "lqdg-log lost"
tot_pub=0 tot_logger=0 tot_rec=0
for ((i = 1; i <= runs; i++)); do
  bash "$repo/tests/support/in_netns.sh" bash -c '
    set -u
    URL="udpm://239.255.76.67:7667?ttl=0"
    d="$WORK/run'"$i"'"; mkdir -p "$d"
    lcm-logger --lcm-url="$URL" -f "$d/lcm-logger.lcmlog" >"$d/logger.out" 2>&1 &
    logger=$!
    "$REC" "$d/lqdg-log.lcmlog" --url "$URL" --idle-stop 3 -q >"$d/rec.out" 2>"$d/rec.err" &
    rec=$!
    sleep 1
    n=$((2 * $(nproc))); loadpids=()
    case $LOAD in
      stress) stress-ng --cpu "$n" --io 1 --timeout $((SECONDS_FLY + 30))s -q & loadpids+=($!) ;;
      busy) for _ in $(seq "$n"); do (while :; do :; done) & loadpids+=($!); done ;;
    esac
    sleep 1
    "$SIL" --realtime --controller lqdg --scenario "$WORK/level.toml" --no-plots -q \
        --lcm-url "$URL" --out "$d/sil" >"$d/sil.out" 2>&1
    sil_rc=$?
    wait $rec || true
    kill -INT $logger; wait $logger || true
    for p in "${loadpids[@]}"; do kill $p 2>/dev/null || true; done
    wait 2>/dev/null || true
    exit $sil_rc
  ' || { echo "run $i failed (lqdg-sil or the namespace): $work/run$i" >&2; exit 1; }
  d="$work/run$i"
  "$REC" --count "$d/lcm-logger.lcmlog" >"$d/logger.count" || true
  "$REC" --count "$d/lqdg-log.lcmlog" >"$d/rec.count" || true
  published=$(awk '/LQDG_TELEMETRY|LQDG_SIL_TRUTH/ { split($0, a, " of "); p += a[2] } END { print p + 0 }' "$d/rec.count")
  lost_logger=$(awk '/^lost:/ { print $2 }' "$d/logger.count")
  lost_rec=$(awk '/^lost:/ { print $2 }' "$d/rec.count")
  printf '%-4s %10s %18s %18s\n' "$i" "$published" "$lost_logger" "$lost_rec"
  tot_pub=$((tot_pub + published)) tot_logger=$((tot_logger + lost_logger)) tot_rec=$((tot_rec + lost_rec))
done
pct() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f %%", b ? 100 * a / b : 0 }'; }
printf '%-4s %10s %18s %18s\n' all "$tot_pub" "$tot_logger ($(pct "$tot_logger" "$tot_pub"))" \
  "$tot_rec ($(pct "$tot_rec" "$tot_pub"))"
echo "logs and per-channel reports: $work/run*/{lcm-logger,lqdg-log}.lcmlog, *.count"
