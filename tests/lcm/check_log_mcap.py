"""lqdg-log mcap and the DataFrame reader on a recorded SIL log (ctest "lcm_log_mcap", run by
test_log_mcap.sh; issue 14).

    python check_log_mcap.py LOG TYPES_DIR SCRATCH_DIR

mcap: the file is read back with the PyPI mcap package's own reader (mcap.reader), and checked
against the LCM log read independently with lcm.EventLog and the generated types: one MCAP
channel per lqdg LCM channel with message encoding json and a jsonschema schema; every LCM
record is there, in order, at its receive time (ns), and its JSON equals the LCM message field
for field; every message satisfies its channel's schema (types, required fields, fixed array
lengths: checked here, without a JSON Schema library). A missing log exits 1.
The reader: read_log gives the flights in order, one DataFrame per channel, whose SIL-named
columns hold the LCM fields (telemetry angle[0] is roll_meas, truth rotor_speed[3] is
omega4, ...), and the joined frame has one row per released step.
Prints what it checked; exit 0 only if all held.
"""
import collections
import json
import subprocess
import sys

import lcm
from mcap.reader import make_reader

log_path, types_dir, work = sys.argv[1:4]
sys.path.insert(0, types_dir)
import lqdg_lcm  # noqa: E402

import lqdg_log  # noqa: E402  (PYTHONPATH: this checkout's tools/python)

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL", what)
    return cond


TYPES = {"LQDG_TELEMETRY": lqdg_lcm.telemetry_t, "LQDG_SIL_TRUTH": lqdg_lcm.sil_truth_t,
         "LQDG_EVENT": lqdg_lcm.event_t, "LQDG_STATS": lqdg_lcm.stats_t}
records = [(e.timestamp, e.channel, e.data) for e in lcm.EventLog(log_path, "r")]
expected = collections.defaultdict(list)
for ts, ch, data in records:
    expected[ch].append((ts, TYPES[ch].decode(data)))

out = f"{work}/flight.mcap"
r = subprocess.run([sys.executable, "-m", "lqdg_log", "mcap", log_path, "--types", types_dir,
                    "--out", out], capture_output=True, text=True)
print(r.stdout, end="")
check(r.returncode == 0, f"lqdg-log mcap exited {r.returncode}: {r.stderr}")


def satisfies(v, s):
    t = s.get("type")
    if t == "integer":
        return isinstance(v, int) and not isinstance(v, bool)
    if t == "number":
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    if t == "string":
        return isinstance(v, str)
    if t == "array":
        return (isinstance(v, list) and s["minItems"] <= len(v) <= s["maxItems"]
                and all(satisfies(x, s["items"]) for x in v))
    if t == "object":
        return (isinstance(v, dict) and all(k in v for k in s["required"])
                and set(v) <= set(s["properties"])
                and all(satisfies(v[k], s["properties"][k]) for k in v))
    return False


got = collections.defaultdict(list)
with open(out, "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    channels = summary.channels
    schemas = summary.schemas
    check(sorted(c.topic for c in channels.values()) == sorted(expected),
          f"MCAP topics {sorted(c.topic for c in channels.values())} != {sorted(expected)}")
    for c in channels.values():
        s = schemas[c.schema_id]
        check(c.message_encoding == "json", f"{c.topic}: message encoding {c.message_encoding}")
        check(s.encoding == "jsonschema", f"{c.topic}: schema encoding {s.encoding}")
        schema = json.loads(s.data)
        check(sorted(schema["properties"]) == sorted(TYPES[c.topic].__slots__),
              f"{c.topic}: schema properties differ from the LCM fields")
    bad_schema = 0
    for schema, channel, message in reader.iter_messages():
        v = json.loads(message.data)
        if not satisfies(v, json.loads(schema.data)):
            bad_schema += 1
        got[channel.topic].append((message.log_time, v))
    check(bad_schema == 0, f"{bad_schema} messages do not satisfy their schema")

for ch, want in expected.items():
    have = got[ch]
    if not check(len(have) == len(want), f"{ch}: {len(have)} MCAP messages, {len(want)} in the log"):
        continue
    wrong = 0
    for (t_ns, v), (ts, m) in zip(have, want):
        fields = {k: list(x) if isinstance(x := getattr(m, k), (list, tuple)) else x
                  for k in m.__slots__}  # lcm-gen decodes arrays as tuples, JSON has lists
        if t_ns != ts * 1000 or v != fields:
            wrong += 1
    if check(wrong == 0, f"{ch}: {wrong} messages differ from the log's"):
        print(f"ok   {ch}: {len(have)} messages, each equal to the log's, at its receive time")

# The DataFrame reader.
log = lqdg_log.read_log(log_path, types=lqdg_log.load_types(types_dir))
tel = expected["LQDG_TELEMETRY"]
ids = sorted({m.flight_id for _, m in tel})
check([f.flight_id for f in log.flights] == ids, "flights not in flight_id order")
for f in log.flights:
    mine = [m for _, m in tel if m.flight_id == f.flight_id]
    t = f.telemetry
    ok = check(len(t) == len(mine), f"flight {f.index}: {len(t)} telemetry rows, {len(mine)} messages")
    ok = ok and check(list(t["roll_meas"]) == [m.angle[0] for m in mine]
                      and list(t["r_meas"]) == [m.rate[2] for m in mine]
                      and list(t["u_pitch_demand"]) == [m.torque_demand[1] for m in mine]
                      and list(t["omega3_cmd"]) == [m.omega[2] for m in mine]
                      and list(t["step"]) == [m.step for m in mine],
                      f"flight {f.index}: telemetry columns do not hold their LCM fields")
    truth = [m for _, m in expected["LQDG_SIL_TRUTH"] if m.flight_id == f.flight_id]
    ok = ok and check(list(f.truth["omega4"]) == [m.rotor_speed[3] for m in truth]
                      and list(f.truth["d_pitch"]) == [m.disturbance[1] for m in truth]
                      and list(f.truth["yaw"]) == [m.angle[2] for m in truth],
                      f"flight {f.index}: truth columns do not hold their LCM fields")
    released = [m for m in mine if 0 <= m.armed_us <= m.t_us]
    j = f.joined()
    ok = ok and check(len(j) == len(released) and j["roll"].notna().all(),
                      f"flight {f.index}: joined {len(j)} rows, {len(released)} released steps")
    if ok:
        print(f"ok   reader: flight {f.index} ({f.controller}): {len(t)} telemetry, "
              f"{len(f.truth)} truth, {len(f.events)} events, {len(j)} joined rows")

r = subprocess.run([sys.executable, "-m", "lqdg_log", "mcap", f"{work}/nonexistent.lcmlog",
                    "--types", types_dir, "--out", f"{work}/x.mcap"], capture_output=True, text=True)
check(r.returncode == 1 and "No such file" in r.stderr, f"missing log: exit {r.returncode}, {r.stderr}")
print("FAILED" if failures else "PASS")
sys.exit(1 if failures else 0)
