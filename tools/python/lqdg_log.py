#!/usr/bin/env python3
"""lqdg-log: recorded LCM logs of lqdg flights: what they hold, and files people analyse.

    lqdg_log.py csv LOG --out DIR [--types DIR] [--prefix LQDG_]
    lqdg_log.py summary LOG [--json] [--types DIR] [--prefix LQDG_]

summary prints, per flight: the controller, the duration, the message counts, the steps
missing from telemetry and truth, the events, the records the publisher's queue dropped; and
how many messages the publisher's last stats_t says it published that are not in the log
(lost on the network or by the recorder).

csv writes one CSV per flight (telemetry_t.flight_id) in exactly the columns and number
format of the SIL's CSV (sil/outputs.cpp csv_columns(), write_csv: %.9g), so tools/plot_sil.py
and any script written for lqdg-sil's output read a recorded flight the same way. A row is
a step from the release on (armed_us >= 0: the flight's last entry into ARMED), with
t = (t_us - armed_us) 1e-6 s. The truth columns (roll, pitch, yaw, p, q, r, omega1..4,
d_roll, d_pitch, d_yaw) come from the step's sil_truth_t, joined on (flight_id, step). A flight
without truth (a real rig) leaves them empty. The file is DIR/<controller>.csv, the controller
of the flight's first row. When two flights in the log flew the same controller, the files are
DIR/flight<N>-<controller>.csv, with N the flight's place in the log (1, 2, ...).

The messages are decoded with the Python types lcm-gen makes at build time (<build>/lcm/python,
target lqdg_lcm_python). By default they are looked for in build/ci, build/dev, build/asan of
this repository. Reading the log needs the PyPI lcm package (tools/python/requirements.txt;
source tools/scripts/venv.sh to make .venv).

Exit status: 0 if every flight was written; 1 if the log cannot be read or a flight is
incomplete (a step missing from the telemetry or the truth, a truth record without its
telemetry). The CSVs that could be written are still written and the problems are printed.
2 on bad usage (argparse).
"""
from __future__ import annotations

import argparse
import collections
import json
import pathlib
import sys

REPO = pathlib.Path(__file__).resolve().parents[2]
AXES = ("roll", "pitch", "yaw")
RATES = ("p", "q", "r")
STATES = ("DISARMED", "ARMING", "ARMED", "FAILSAFE")  # lqdg::LoopState, to_string()
CONTROLLERS = ("lqdg", "lqir", "lqr", "none")  # lqdg::ControllerKind, to_string()


def csv_columns() -> list[str]:
    """The SIL CSV's header, as sil/outputs.cpp csv_columns() builds it."""
    c = ["t", *AXES, *RATES]
    c += [a + "_meas" for a in AXES] + [a + "_meas" for a in RATES]
    c += [a + "_setpoint" for a in AXES] + [a + "_ref" for a in AXES]
    c += [a + "_integrator" for a in AXES]
    c += ["u_" + a + "_demand" for a in AXES] + ["u_" + a for a in AXES]
    c += [f"omega{i}_cmd" for i in range(1, 5)] + [f"omega{i}" for i in range(1, 5)]
    c += ["d_" + a for a in AXES] + ["sat_" + a for a in AXES] + ["state"]
    return c


def num(v: float) -> str:
    return "%.9g" % v  # C's printf %.9g, as write_csv's put()


def name_of(table: tuple[str, ...], i: int) -> str:
    return table[i] if 0 <= i < len(table) else f"unknown({i})"


def find_types(explicit: str | None) -> pathlib.Path:
    candidates = [pathlib.Path(explicit)] if explicit else [
        REPO / "build" / b / "lcm" / "python" for b in ("ci", "dev", "asan")]
    for d in candidates:
        if (d / "lqdg_lcm" / "telemetry_t.py").is_file():
            return d
    where = ", ".join(str(d) for d in candidates)
    sys.exit(f"lqdg-log: no generated LCM Python types in {where} (build the target "
             "lqdg_lcm_python, or name the directory with --types)")


class Flight:
    def __init__(self, flight_id: int):
        self.flight_id = flight_id
        self.telemetry = {}  # step -> telemetry_t
        self.truth = {}  # step -> sil_truth_t
        self.events = []  # event_t, in log order
        self.duplicates = 0


class Log:
    def __init__(self):
        self.flights: list[Flight] = []
        self.undecodable = 0
        self.channels = collections.Counter()  # channel -> messages
        self.stats = []  # stats_t, in log order


def read_log(path: str, prefix: str, types) -> Log:
    try:
        import lcm  # the PyPI package: only reading a log needs it
    except ImportError:
        sys.exit("lqdg-log: reading an LCM log needs the PyPI lcm package (pinned in "
                 "tools/python/requirements.txt): source tools/scripts/venv.sh and run this "
                 "with .venv/bin/python")

    decoders = {prefix + "TELEMETRY": types.telemetry_t, prefix + "SIL_TRUTH": types.sil_truth_t,
                prefix + "EVENT": types.event_t, prefix + "STATS": types.stats_t}
    flights: dict[int, Flight] = {}
    out = Log()
    log = lcm.EventLog(path, "r")
    for event in log:
        out.channels[event.channel] += 1
        cls = decoders.get(event.channel)
        if cls is None:
            continue
        try:
            m = cls.decode(event.data)
        except ValueError:
            out.undecodable += 1
            continue
        if cls is types.stats_t:
            out.stats.append(m)
            continue
        f = flights.setdefault(m.flight_id, Flight(m.flight_id))
        if cls is types.event_t:
            f.events.append(m)
            continue
        table = f.telemetry if cls is types.telemetry_t else f.truth
        if m.step in table:
            f.duplicates += 1
        table[m.step] = m
    log.close()
    out.flights = sorted(flights.values(), key=lambda f: f.flight_id)
    return out


def missing_steps(steps: list[int]) -> list[int]:
    """The steps absent between the first and the last of the sorted `steps`."""
    if not steps:
        return []
    return sorted(set(range(steps[0], steps[-1] + 1)) - set(steps))


def rows(f: Flight, problems: list[str]):
    """The flight's CSV rows: its steps from the release on, truth joined on the step."""
    where = f"flight {f.flight_id}"
    steps = sorted(f.telemetry)
    missing = missing_steps(steps)
    if missing:
        problems.append(f"{where}: {len(missing)} telemetry steps missing (first {missing[0]})")
    orphans = sorted(set(f.truth) - set(f.telemetry))
    if orphans:
        problems.append(f"{where}: {len(orphans)} truth records without their telemetry "
                        f"(first step {orphans[0]})")
    have_truth = bool(f.truth)
    off_clock = []  # steps whose truth is not on its telemetry's clock or release
    for step in steps:
        m = f.telemetry[step]
        if m.armed_us < 0 or m.t_us < m.armed_us:
            continue
        s = f.truth.get(step)
        if have_truth and s is None:
            problems.append(f"{where}: step {step} has no truth")
            have_truth = False  # once per flight
        if s is not None and (s.t_us != m.t_us or s.armed_us != m.armed_us):
            if not off_clock:
                problems.append(f"{where}: step {step}: truth at t_us {s.t_us} (armed_us "
                                f"{s.armed_us}), its telemetry at {m.t_us} ({m.armed_us})")
            off_clock.append(step)
        cells = [num((float(m.t_us) - float(m.armed_us)) * 1e-6)]
        cells += [num(v) for v in s.angle] + [num(v) for v in s.rate] if s else [""] * 6
        for arr in (m.angle, m.rate, m.setpoint, m.reference, m.integrator, m.torque_demand,
                    m.torque, m.omega):
            cells += [num(v) for v in arr]
        cells += [num(v) for v in s.rotor_speed] + [num(v) for v in s.disturbance] if s \
            else [""] * 7
        cells += ["1" if (m.saturation >> (2 * a)) & 3 else "0" for a in range(3)]
        cells.append(name_of(STATES, m.state))
        yield m, cells
    if len(off_clock) > 1:
        problems.append(f"{where}: {len(off_clock)} truth records off their telemetry's clock")


def open_log(a: argparse.Namespace) -> Log | None:
    """The log a.log decoded with the generated types, or None (the reason printed)."""
    sys.path.insert(0, str(find_types(a.types)))
    import lqdg_lcm  # noqa: E402  (generated at build time)

    if pathlib.Path(a.log).exists() and not pathlib.Path(a.log).is_file():
        print(f"lqdg-log: {a.log} is not a regular file (an LCM log is one)", file=sys.stderr)
        return None
    try:
        return read_log(a.log, a.prefix, lqdg_lcm)
    except (OSError, ValueError) as e:
        print(f"lqdg-log: cannot read {a.log}: {e}", file=sys.stderr)
        return None


def flight_summary(k: int, f: Flight) -> dict:
    steps = sorted(f.telemetry)
    tel = [f.telemetry[s] for s in steps]
    missing = missing_steps(steps)
    truth_missing = missing_steps(sorted(f.truth))
    kinds = collections.Counter(e.kind_name for e in f.events)
    return {
        "flight": k,
        "flight_id": f.flight_id,
        "controllers": sorted({name_of(CONTROLLERS, m.controller) for m in tel}),
        "duration_s": (tel[-1].t_us - tel[0].t_us) * 1e-6 if tel else 0.0,
        "armed_s": sum(1 for m in tel if m.state == 2) * ((tel[-1].t_us - tel[0].t_us) /
                                                           max(1, len(tel) - 1)) * 1e-6
        if tel else 0.0,
        "telemetry": len(tel),
        "first_step": steps[0] if steps else None,
        "last_step": steps[-1] if steps else None,
        "missing_steps": len(missing),
        "first_missing_step": missing[0] if missing else None,
        "duplicate_steps": f.duplicates,
        "truth": len(f.truth),
        "truth_missing_steps": len(truth_missing),
        "events": dict(sorted(kinds.items())),
        # The publisher's queue drops during this flight (dropped_records is a running total).
        "dropped_records": (tel[-1].dropped_records - tel[0].dropped_records) if tel else 0,
        "late_steps": tel[-1].late_steps if tel else 0,
    }


def summary_command(a: argparse.Namespace) -> int:
    log = open_log(a)
    if log is None:
        return 1
    flights = [flight_summary(k, f) for k, f in enumerate(log.flights, 1)]
    last = log.stats[-1] if log.stats else None
    report = {
        "log": a.log,
        "messages": dict(sorted(log.channels.items())),
        "undecodable": log.undecodable,
        "flights": flights,
        "publisher": None if last is None else {
            "records_pushed": last.records_pushed, "records_dropped": last.records_dropped,
            "telemetry_published": last.telemetry_published,
            "truth_published": last.truth_published, "events_published": last.events_published,
            "publish_errors": last.publish_errors},
    }
    lost = sum(f["missing_steps"] + f["truth_missing_steps"] for f in flights)
    if last is not None:  # published but not in the log: lost on the way (network, recorder)
        lost_by_count = (last.telemetry_published - sum(f["telemetry"] for f in flights) +
                         last.truth_published - sum(f["truth"] for f in flights))
        report["not_in_log"] = lost_by_count
    if a.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"{a.log}: {sum(log.channels.values())} messages, {len(flights)} flights")
        for ch, n in report["messages"].items():
            print(f"  {ch:<24} {n}")
        for f in flights:
            ev = ", ".join(f"{n} {k}" for k, n in f["events"].items()) or "none"
            print(f"flight {f['flight']} (flight_id {f['flight_id']}): "
                  f"{'/'.join(f['controllers'])}, {f['duration_s']:.3f} s "
                  f"({f['armed_s']:.3f} s ARMED)")
            print(f"  telemetry {f['telemetry']} (steps {f['first_step']}..{f['last_step']}, "
                  f"{f['missing_steps']} missing), truth {f['truth']} "
                  f"({f['truth_missing_steps']} missing), events: {ev}")
            print(f"  dropped by the publisher's queue {f['dropped_records']}, late steps "
                  f"{f['late_steps']}")
        if last is not None:
            print(f"publisher's last report: {last.records_pushed} pushed, "
                  f"{last.records_dropped} dropped, {last.publish_errors} publish errors; "
                  f"{report['not_in_log']} published messages not in the log")
        else:
            print("no stats_t in the log (the publisher's report): losses after publishing "
                  "cannot be counted")
    incomplete = lost or log.undecodable or (last is not None and report["not_in_log"] != 0)
    return 1 if incomplete or not flights else 0


def csv_command(a: argparse.Namespace) -> int:
    log = open_log(a)
    if log is None:
        return 1
    flights = log.flights
    problems = [f"{log.undecodable} messages did not decode"] if log.undecodable else []
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for f in flights:
        if f.duplicates:
            problems.append(f"flight {f.flight_id}: {f.duplicates} steps twice")
        body = list(rows(f, problems))
        f.controller = name_of(CONTROLLERS, body[0][0].controller) if body else "none"
        f.lines = [",".join(cells) for _, cells in body]
    names = [f.controller for f in flights]
    for k, f in enumerate(flights, 1):
        if not f.lines:
            problems.append(f"flight {f.flight_id}: never armed, no rows (not written)")
            continue
        stem = f.controller if names.count(f.controller) == 1 else f"flight{k}-{f.controller}"
        path = out / f"{stem}.csv"
        with open(path, "w", encoding="ascii", newline="") as fh:
            fh.write(",".join(csv_columns()) + "\n")
            fh.writelines(line + "\n" for line in f.lines)
        truth = "with truth" if f.truth else "no truth"
        written.append(f"{path} ({len(f.lines)} rows, flight {f.flight_id}, {truth})")
    for w in written:
        print(f"wrote {w}")
    for p in problems:
        print(f"lqdg-log: {p}", file=sys.stderr)
    if not flights:
        print(f"lqdg-log: no {a.prefix}TELEMETRY messages in {a.log}", file=sys.stderr)
        return 1
    return 1 if problems else 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="lqdg-log", description="Recorded LCM logs of lqdg flights, as files to analyse.",
        epilog="Exit status: 0 done; 1 the log cannot be read or a flight is incomplete "
               "(what could be written is written); 2 bad usage.")
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("csv", help="one CSV per flight, in the SIL CSV's columns",
                       description="One CSV per flight (flight_id) in exactly the SIL CSV's "
                       "columns (sil/outputs.cpp): DIR/<controller>.csv.",
                       epilog="Exit status: 0 every flight written; 1 the log cannot be read "
                       "or a flight is incomplete (what could be written is written); 2 bad "
                       "usage.")
    c.add_argument("log", help="an LCM log (as lcm-logger writes it)")
    c.add_argument("--out", required=True, help="directory for the CSVs (created if missing)")
    m = sub.add_parser("summary", help="flights, durations, controllers, counts, gaps, drops",
                       description="Per flight (flight_id): controller, duration, message "
                       "counts, missing steps (telemetry and truth), events, records the "
                       "publisher's queue dropped; and the messages published but not in the "
                       "log (from the publisher's last stats_t).",
                       epilog="Exit status: 0 the log is complete; 1 it cannot be read, holds "
                       "no flight, or a step or a published message is missing; 2 bad usage.")
    m.add_argument("log", help="an LCM log (as lcm-logger writes it)")
    m.add_argument("--json", action="store_true", help="the report as JSON")
    for x in (c, m):
        x.add_argument("--types", help="directory holding the generated lqdg_lcm Python "
                       "package (default: build/{ci,dev,asan}/lcm/python of this repository)")
        x.add_argument("--prefix", default="LQDG_", help="channel prefix (default LQDG_)")
    a = p.parse_args(argv)
    return csv_command(a) if a.command == "csv" else summary_command(a)


if __name__ == "__main__":
    sys.exit(main())
