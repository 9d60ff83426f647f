#!/usr/bin/env bash
# The 1,000-draw sweep of docs/robustness.md, end to end (ctest "sweep_long", label long; several
# minutes, so not in CI: cmake --preset ci -DLQDG_LONG_TESTS=ON && ctest --preset ci -L long).
#   usage: sweep_long.sh <lqdg-sweep> <scratch directory>
# Checks: four shards run by separate processes and merged give the single run's bytes; and
# with the shipped (delay-aware) gains every LQIR-DG flight flies and every step settles
# (no "did not settle", no failsafe, no divergence) over the drawn rigs: rotors of 10..80 ms,
# latency 0..10 ms (with the double-integrator gains 419 of 1,000 roll steps never settle).
set -euo pipefail
SWEEP=${1:?lqdg-sweep}
WORK=${2:?scratch directory}
rm -rf "$WORK"
mkdir -p "$WORK"
"$SWEEP" --draws 1000 --seed 1 --no-plots -q --out "$WORK/single"
for i in 0 1 2 3; do
  "$SWEEP" --draws 1000 --seed 1 --no-plots -q --threads 1 --shard "$i/4" --out "$WORK/shard-$i" &
done
wait
"$SWEEP" merge --out "$WORK/merged" "$WORK"/shard-{0,1,2,3}/sweep.json
cmp "$WORK/single/sweep.json" "$WORK/merged/sweep.json" || { echo "FAIL merged shards differ"; exit 1; }
python3 - "$WORK/single/sweep.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
lqdg = [f for f in j["flights"] if f["controller"] == "lqdg"]
assert len(lqdg) == 1000, len(lqdg)
def unsettled(f):  # an axis with a step whose settling time is missing or over the spec's 3 s
    return [a for a, m in f["axes"].items()
            if m["overshoot_pct"] is not None and (m["settling_time_s"] is None or m["settling_time_s"] >= 3.0)]
bad = [f for f in lqdg if not f["flew"] or f["failure"] or unsettled(f)]
for f in bad[:10]:
    print("FAIL draw", f["index"], f["failure"] or f["reason"], unsettled(f))
print("lqdg success rate", j["summary"]["lqdg"]["success_rate"], "misses", j["summary"]["lqdg"]["missed"])
sys.exit(1 if bad else 0)
PY
echo "PASS"
