#!/usr/bin/env bash
# The SIL's speed, this tree against a reference build side by side (docs/performance.md):
#  1. real-time factor (simulated s per wall s) of lqdg-sil flying the default scenario with
#     each of its controllers for DURATION simulated seconds, on one core (taskset -c CPU),
#     REPS times, the reference and this tree alternating so both see the same load; the
#     median of each and their ratio;
#  2. instructions per control step by part (callgrind, the default scenario as
#     `lqdg-sil --no-lcm` flies it, LQIR-DG, the whole run_scenario: pre-roll and flight),
#     for both binaries, and the ratio per part.
#  3. unless SWEEP=0: lqdg-sweep's scaling, --threads 1 against --threads 2 (SWEEP_DRAWS draws
#     per controller), this tree only: wall seconds and the ratio.
# Usage:
#   tools/scripts/bench-sil.sh                        # reference: main, built in build/bench-ref
#   REF=4aa2387 tools/scripts/bench-sil.sh            # another reference revision
#   REF_BIN=/path/to/lqdg-sil tools/scripts/bench-sil.sh   # a reference binary already built
#   DURATION=600 REPS=3 CPU=1 SWEEP=0 tools/scripts/bench-sil.sh
#   PRESET=release tools/scripts/bench-sil.sh         # another preset (default ci: the preset
#                                                     # the metrics' md5 is taken with)
# Absolute speeds on a shared machine are noise; the ratios (same load, same core) and the
# instruction counts are what compares. Needs valgrind (Debian: valgrind) for part 2; without
# it part 2 is skipped with a note. Exit: 0 done, 1 a build or run failed, 2 bad usage.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
duration="${DURATION:-60}"
reps="${REPS:-5}"
preset="${PRESET:-ci}"
cpu="${CPU:-0}"
ref="${REF:-main}"
sweep="${SWEEP:-1}"
sweep_draws="${SWEEP_DRAWS:-100}"
for v in "$duration" "$reps" "$sweep_draws"; do
  [[ "$v" =~ ^[1-9][0-9]*$ ]] || {
    echo "bench-sil.sh: DURATION, REPS, SWEEP_DRAWS must be positive integers (got '$v')" >&2
    exit 2
  }
done
[[ "$cpu" =~ ^[0-9]+$ ]] || {
  echo "bench-sil.sh: CPU must be a core number (got '$cpu')" >&2
  exit 2
}

build() {  # build SRC_DIR TARGET...: configure and build with the preset, quietly
  local dir="$1"
  shift
  (cd "$dir" && cmake --preset "$preset" >/dev/null &&
    nice -n 10 cmake --build --preset "$preset" --parallel 2 --target "$@" >/dev/null) || {
    echo "bench-sil.sh: building $* in $dir failed" >&2
    exit 1
  }
}

build "$root" lqdg-sil lqdg-sweep
bin="$root/build/$preset/bin/lqdg-sil"
if [[ -n "${REF_BIN:-}" ]]; then
  ref_bin="$(realpath "$REF_BIN")"
  ref="$REF_BIN"
else
  # The reference revision's sources (git archive: no worktree to clean up) built beside
  # this tree's; ccache makes that cheap when they are the same as a build already done.
  ref_dir="$root/build/bench-ref"
  rev="$(git rev-parse --verify --quiet "$ref^{commit}")" || {
    echo "bench-sil.sh: REF=$ref is not a revision" >&2
    exit 2
  }
  if [[ "$(cat "$ref_dir/.rev" 2>/dev/null)" != "$rev" ]]; then
    rm -rf "$ref_dir"
    mkdir -p "$ref_dir"
    git archive "$rev" | tar -x -C "$ref_dir"
    echo "$rev" >"$ref_dir/.rev"
  fi
  build "$ref_dir" lqdg-sil
  ref_bin="$ref_dir/build/$preset/bin/lqdg-sil"
  ref="$ref (${rev:0:9})"
fi
[[ -x "$ref_bin" ]] || {
  echo "bench-sil.sh: no reference binary $ref_bin" >&2
  exit 1
}
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

factors() {  # factors BIN OUT KEY: per controller of the default scenario, run.json's KEY
  taskset -c "$cpu" "$1" --no-lcm --no-plots -q --duration "$duration" --out "$2" >/dev/null
  python3 -c 'import json,sys
for r in json.load(open(sys.argv[1]))["runs"].values(): print(r.get(sys.argv[2], 0))' "$2/run.json" "$3"
}
: >"$tmp/ref.f"
: >"$tmp/new.f"
: >"$tmp/new.c"
for ((i = 0; i < reps; ++i)); do
  factors "$ref_bin" "$tmp/r" realtime_factor >>"$tmp/ref.f"
  factors "$bin" "$tmp/n" realtime_factor >>"$tmp/new.f"
  python3 -c 'import json,sys
for r in json.load(open(sys.argv[1]))["runs"].values(): print(r.get("realtime_factor_cpu", 0))' \
    "$tmp/n/run.json" >>"$tmp/new.c"
done
median() { sort -g "$1" | awk '{ f[NR] = $1 } END { print f[int((NR + 1) / 2)] }'; }
mr="$(median "$tmp/ref.f")"
mn="$(median "$tmp/new.f")"
echo "lqdg-sil, default scenario, $duration s per controller, $reps runs x 3 controllers, core $cpu:"
printf '  reference %-28s median %6.0fx real time (min %.0fx, max %.0fx)\n' "$ref" "$mr" \
  "$(sort -g "$tmp/ref.f" | head -1)" "$(sort -g "$tmp/ref.f" | tail -1)"
printf '  this tree %-28s median %6.0fx real time (min %.0fx, max %.0fx)\n' "" "$mn" \
  "$(sort -g "$tmp/new.f" | head -1)" "$(sort -g "$tmp/new.f" | tail -1)"
awk -v a="$mr" -v b="$mn" 'BEGIN { printf "  ratio this/reference (wall): %.2f\n", b / a }'
# Per CPU second of the flying thread (run.json's realtime_factor_cpu, this tree: what the
# machine's other load does not take away; older binaries do not write it).
printf '  this tree per CPU second: median %.0fx real time\n' "$(median "$tmp/new.c")"

if command -v valgrind >/dev/null && command -v callgrind_annotate >/dev/null; then
  profile() {  # profile BIN NAME: callgrind of the default scenario with LQIR-DG
    (cd "$tmp" && valgrind --tool=callgrind --callgrind-out-file="$tmp/$2.cg" \
      --toggle-collect='*run_scenario*' "$1" --no-lcm --no-plots --controller lqdg \
      --out "$tmp/$2" >"$tmp/$2.log" 2>&1) || {
      cat "$tmp/$2.log" >&2
      exit 1
    }
    callgrind_annotate --inclusive=yes --threshold=100 "$tmp/$2.cg" 2>/dev/null >"$tmp/$2.txt"
  }
  profile "$ref_bin" ref
  profile "$bin" new
  echo
  echo "instructions per control step by part (callgrind; default scenario, LQIR-DG, pre-roll + flight):"
  python3 - "$tmp" <<'EOF'
import json, re, sys
tmp = sys.argv[1]
# Parts: the inclusive count of the functions that bound them (a part's callees inside it).
PARTS = [
    ("plant (RK4, rotors)", ["lqdg::sil::Plant::step("]),
    ("AHRS model (measure)", ["lqdg::sil::AhrsModel::measure("]),
    ("AHRS frames + bus", ["lqdg::sil::SimRig::deliver_ahrs("]),
    ("ESCs + bus", ["lqdg::sil::SimEscs::publish(", "lqdg::sil::SimEscs::receive("]),
    ("DroneCAN node + bus", ["lqdg::FlightStack<double>::step("]),
    ("control loop + telemetry record", ["lqdg::ControlLoop<double>::step("]),
    ("recording (rows)", ["Recorder::record("]),
]
def load(name):
    incl, total = {}, 0
    for line in open(f"{tmp}/{name}.txt"):
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(\S.*)$", line)
        if not m: continue
        n = int(m.group(1).replace(",", ""))
        if "PROGRAM TOTALS" in m.group(2): total = n; continue
        fn = m.group(2)
        for _, keys in PARTS:
            for k in keys:
                if k in fn: incl[k] = max(incl.get(k, 0), n)
    steps = None
    for line in open(f"{tmp}/{name}.log"):
        m = re.search(r"loop (\d+) Hz", line)
        if m: rate = int(m.group(1))
    run = json.load(open(f"{tmp}/{name}/run.json"))["runs"]["lqdg"]
    steps = round(run["sim_seconds"] * rate)
    rows, known = [], 0
    for label, keys in PARTS:
        n = sum(incl.get(k, 0) for k in keys)
        if label.startswith("DroneCAN node"):  # the loop is inside the stack's step
            n -= incl.get("lqdg::ControlLoop<double>::step(", 0)
        rows.append((label, n / steps))
        known += n
    rows.append(("the rest (step loop, disturbance, set-up)", (total - known) / steps))
    rows.append(("total", total / steps))
    return rows, steps
ref, sr = load("ref")
new, sn = load("new")
print(f"  {'part':42s} {'reference':>10s} {'this tree':>10s} {'ratio':>6s}")
for (label, a), (_, b) in zip(ref, new):
    r = f"{b / a:6.2f}" if a > 0 else "     -"
    print(f"  {label:42s} {a:10.0f} {b:10.0f} {r}")
print(f"  ({sr} and {sn} control steps; telemetry publishing: none, --no-lcm gives the stack no sink)")
EOF
else
  echo "(no valgrind: instructions per part skipped; Debian: apt-get install valgrind)"
fi

if [[ "$sweep" != 0 ]]; then
  # Wall time and the CPU time the sweep's threads got (getrusage of the child): on a machine
  # of its own the wall speed-up is the figure; on a loaded one, CPU/wall says how many cores
  # the sweep actually had, and equal CPU seconds per flight for 1 and 2 threads say the
  # threads do not slow each other down (no locks, no shared writes on the flight path).
  echo
  echo "lqdg-sweep, $sweep_draws draws per controller of the default scenario, this tree:"
  python3 - "$root/build/$preset/bin/lqdg-sweep" "$sweep_draws" "$tmp" <<'PY'
import json, resource, subprocess, sys, time
sweep, draws, tmp = sys.argv[1], sys.argv[2], sys.argv[3]
wall1 = None
for threads in (1, 2):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    subprocess.run([sweep, "--draws", draws, "--threads", str(threads), "--no-plots", "-q",
                    "--out", f"{tmp}/sweep{threads}"], check=True)
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    flights = json.load(open(f"{tmp}/sweep{threads}/run.json"))["flights"]
    wall1 = wall1 or wall
    print(f"  --threads {threads}: {wall:7.2f} s wall, {cpu:7.2f} s CPU ({cpu / wall:.2f} cores busy), "
          f"{1e3 * cpu / flights:.1f} ms CPU per flight; wall speed-up {wall1 / wall:.2f}x")
same = open(f"{tmp}/sweep1/sweep.json", "rb").read() == open(f"{tmp}/sweep2/sweep.json", "rb").read()
print(f"  sweep.json of the two: {'identical' if same else 'DIFFERENT'}")
PY
fi
