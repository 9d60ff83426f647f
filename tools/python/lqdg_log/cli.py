"""lqdg-log: recorded LCM logs of lqdg flights: what they hold, and files people analyse.

    lqdg-log record LOG [--url URL] [--idle-stop S] ...   (runs the C++ lqdg-log-record)
    lqdg-log summary LOG [--json]
    lqdg-log csv LOG --out DIR
    lqdg-log mcap LOG --out FILE.mcap
    (each also takes --types DIR and --prefix LQDG_; `python -m lqdg_log` is the same)

record is the C++ recorder lqdg-log-record (tools/lqdg_log_record.cpp): every argument goes to
it (lqdg-log record --help). It is looked for as $LQDG_LOG_RECORD, on PATH, then in
build/{dev,release,ci,asan}/bin of the checkout the package was installed from.

summary prints, per flight (telemetry_t.flight_id): the controller, the duration, the message
counts, the gaps (steps missing from telemetry and truth), the events, the records the
publisher's queue dropped; and how many messages the publisher's stats_t counts say it
published, between its first and last report in the log, that the log does not hold (lost on
the network or by the recorder).

csv writes one CSV per flight in exactly the columns and number format of the SIL's CSV
(sil/outputs.cpp csv_columns(), write_csv: %.9g), so tools/python/plot_sil.py and any script
written for lqdg-sil's output read a recorded flight the same way. A row is a step from the
release on (armed_us >= 0: the flight's last entry into ARMED), with t = (t_us - armed_us)
1e-6 s. The truth columns (roll, pitch, yaw, p, q, r, omega1..4, d_roll, d_pitch, d_yaw) come
from the step's sil_truth_t, joined on (flight_id, step); a flight without truth (a real rig)
leaves them empty. The file is DIR/<controller>.csv; when two flights in the log flew the same
controller, DIR/flight<N>-<controller>.csv, N the flight's place in the log (1, 2, ...).

mcap writes an MCAP file (Foxglove Studio, PlotJuggler open it) with one channel per LCM
channel of the log, message encoding json, each with the JSON Schema of its LCM type; the
messages are the LCM messages' fields, at the recorder's receive time.

The messages are decoded with the Python types lcm-gen makes from lcm/*.lcm: the installed
package carries them (tools/scripts/venv.sh); --types names another directory (e.g.
<build>/lcm/python, the CMake target lqdg_lcm_python).
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import pathlib
import shutil
import sys

# Not imported here: pandas and the reader (pandas takes a second or two to import, and
# `lqdg-log record` must start the recorder before the flight does).
REPO = pathlib.Path(__file__).resolve().parents[3]

EXIT = ("Exit status: 0 done, the log complete; 1 the log cannot be read or is incomplete (a "
        "step missing, a message lost or undecodable; what could be written is written, the "
        "problems are printed); 2 bad usage.")


def missing_ranges(steps) -> list[tuple[int, int]]:
    """The runs of steps absent between the smallest and the largest of `steps`."""
    s = sorted(set(int(x) for x in steps))
    return [(a + 1, b - 1) for a, b in zip(s, s[1:]) if b - a > 1]


def count(ranges) -> int:
    return sum(b - a + 1 for a, b in ranges)


def flight_problems(f) -> list[str]:
    """What keeps the flight from being a complete SIL-format CSV."""
    where = f"flight {f.flight_id}"
    p = []
    tel, truth = f.telemetry, f.truth
    gaps = missing_ranges(tel["step"])
    if gaps:
        p.append(f"{where}: {count(gaps)} telemetry steps missing (first {gaps[0][0]})")
    dup = int(tel["step"].duplicated().sum()) + int(truth["step"].duplicated().sum())
    if dup:
        p.append(f"{where}: {dup} steps twice")
    orphans = sorted(set(truth["step"]) - set(tel["step"]))
    if orphans:
        p.append(f"{where}: {len(orphans)} truth records without their telemetry "
                 f"(first step {orphans[0]})")
    j = f.joined()
    if j.empty:
        p.append(f"{where}: never armed, no rows (not written)")
        return p
    if not truth.empty:
        no_truth = j[j["truth_t_us"].isna()]
        if not no_truth.empty:
            p.append(f"{where}: step {int(no_truth['step'].iloc[0])} has no truth "
                     f"({len(no_truth)} steps from the release on have none)")
        has = j[j["truth_t_us"].notna()]
        off = has[(has["truth_t_us"] != has["t_us"]) | (has["truth_armed_us"] != has["armed_us"])]
        if not off.empty:
            r = off.iloc[0]
            p.append(f"{where}: {len(off)} truth records off their telemetry's clock (first: step "
                     f"{int(r['step'])}: truth at t_us {int(r['truth_t_us'])} (armed_us "
                     f"{int(r['truth_armed_us'])}), its telemetry at {int(r['t_us'])} "
                     f"({int(r['armed_us'])}))")
    return p


def sil_csv(f):
    """The flight's rows in the SIL CSV's columns."""
    from .reader import csv_columns
    return f.joined()[csv_columns()]


def write_sil_csv(frame, path: pathlib.Path) -> None:
    # %.9g: write_csv's put() (C printf); an empty cell where a flight has no truth.
    frame.to_csv(path, index=False, float_format="%.9g", na_rep="", lineterminator="\n",
                 encoding="ascii")


def open_log(a: argparse.Namespace):
    from .reader import LogError, load_types, read_log
    try:
        return read_log(a.log, a.prefix, load_types(a.types))
    except LogError as e:
        print(f"lqdg-log: {e}", file=sys.stderr)
        return None


def undecodable_problem(log) -> list[str]:
    p = []
    if log.trailing_bytes:
        p.append(f"the last {log.trailing_bytes} bytes of {log.path} are not a whole LCM record "
                 "(the log was cut short or is damaged there): not read")
    if not log.undecodable:
        return p
    what = ", ".join(f"{n} on {c}" for c, n in sorted(log.undecodable.items()))
    return p + [f"{sum(log.undecodable.values())} messages did not decode ({what}): the log "
                "comes from another version of lcm/*.lcm than these types (--types)"]


def flight_summary(f) -> dict:
    tel = f.telemetry.sort_values("step", kind="stable")
    gaps = missing_ranges(tel["step"])
    truth_gaps = missing_ranges(f.truth["step"])
    released = f.released()
    period = ((tel["t_us"].iloc[-1] - tel["t_us"].iloc[0]) / max(1, len(tel) - 1)
              if len(tel) else 0)
    return {
        "flight": f.index,
        "flight_id": int(f.flight_id),
        "controllers": sorted(set(tel["controller"])),
        "duration_s": float(tel["t_us"].iloc[-1] - tel["t_us"].iloc[0]) * 1e-6 if len(tel) else 0.0,
        "armed_s": float((tel["state"] == "ARMED").sum() * period) * 1e-6,
        "released_steps": int(len(released)),
        "telemetry": int(len(tel)),
        "first_step": int(tel["step"].iloc[0]) if len(tel) else None,
        "last_step": int(tel["step"].iloc[-1]) if len(tel) else None,
        "missing_steps": count(gaps),
        "first_missing_step": gaps[0][0] if gaps else None,
        "gaps": [list(g) for g in gaps[:20]],  # the first 20 runs of missing steps
        "duplicate_steps": int(tel["step"].duplicated().sum()),
        "truth": int(len(f.truth)),
        "truth_missing_steps": count(truth_gaps),
        "truth_gaps": [list(g) for g in truth_gaps[:20]],
        "events": dict(sorted(collections.Counter(f.events["kind_name"]).items())),
        # The publisher's queue drops during this flight (dropped_records is a running total).
        "dropped_records": int(tel["dropped_records"].iloc[-1] - tel["dropped_records"].iloc[0])
        if len(tel) else 0,
        "late_steps": int(tel["late_steps"].iloc[-1]) if len(tel) else 0,
        "max_step_interval_s": float(tel["step_interval_s"].max()) if len(tel) else 0.0,
    }


def summary_command(a: argparse.Namespace) -> int:
    log = open_log(a)
    if log is None:
        return 1
    flights = [flight_summary(f) for f in log.flights]
    last = log.stats.iloc[-1] if not log.stats.empty else None
    report = {
        "log": a.log,
        "messages": dict(sorted(log.messages.items())),
        "undecodable": dict(sorted(log.undecodable.items())),
        "trailing_bytes": log.trailing_bytes,
        "flights": flights,
        "publisher": None if last is None else {
            k: int(last[k]) for k in ("records_pushed", "records_dropped", "telemetry_published",
                                      "truth_published", "events_published", "publish_errors")},
    }
    if last is not None:  # published but not in the log: lost on the way (network, recorder)
        accounts = {log.prefix + k: v for k, v in log.publisher_accounts().items()}
        report["publisher_accounts"] = accounts
        report["not_in_log"] = sum(v["not_in_log"] for v in accounts.values())
    lost = sum(f["missing_steps"] + f["truth_missing_steps"] for f in flights)
    if a.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"{a.log}: {sum(log.messages.values())} messages, {len(flights)} flights")
        for ch, n in report["messages"].items():
            bad = log.undecodable.get(ch, 0)
            print(f"  {ch:<24} {n}" + (f" ({bad} did not decode)" if bad else ""))
        for f in flights:
            ev = ", ".join(f"{n} {k}" for k, n in f["events"].items()) or "none"
            print(f"flight {f['flight']} (flight_id {f['flight_id']}): "
                  f"{'/'.join(f['controllers'])}, {f['duration_s']:.3f} s "
                  f"({f['armed_s']:.3f} s ARMED)")
            print(f"  telemetry {f['telemetry']} (steps {f['first_step']}..{f['last_step']}, "
                  f"{f['missing_steps']} missing), truth {f['truth']} "
                  f"({f['truth_missing_steps']} missing), events: {ev}")
            if f["gaps"] or f["truth_gaps"]:
                g = ", ".join(f"{x}..{y}" for x, y in f["gaps"][:5]) or "none"
                tg = ", ".join(f"{x}..{y}" for x, y in f["truth_gaps"][:5]) or "none"
                print(f"  gaps (missing steps): telemetry {g}; truth {tg}")
            print(f"  dropped by the publisher's queue {f['dropped_records']}, late steps "
                  f"{f['late_steps']}, longest step interval {f['max_step_interval_s'] * 1e3:.3f} ms")
        if last is not None:
            print(f"publisher's last report: {report['publisher']['records_pushed']} pushed, "
                  f"{report['publisher']['records_dropped']} dropped, "
                  f"{report['publisher']['publish_errors']} publish errors; "
                  f"{report['not_in_log']} published messages not in the log (between its "
                  "first and last report: " + ", ".join(
                      f"{ch} {v['not_in_log']} of {v['published']}"
                      for ch, v in report["publisher_accounts"].items()) + ")")
        else:
            print("no stats_t in the log (the publisher's report): losses after publishing "
                  "cannot be counted")
    for p in undecodable_problem(log):
        print(f"lqdg-log: {p}", file=sys.stderr)
    incomplete = lost or log.undecodable or log.trailing_bytes or (last is not None and report["not_in_log"] != 0)
    return 1 if incomplete or not flights else 0


def csv_command(a: argparse.Namespace) -> int:
    log = open_log(a)
    if log is None:
        return 1
    problems = undecodable_problem(log)
    out = pathlib.Path(a.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        print(f"lqdg-log: cannot make {out}: {e}", file=sys.stderr)
        return 1
    names = [f.controller for f in log.flights]
    for f in log.flights:
        problems += flight_problems(f)
        frame = sil_csv(f)
        if frame.empty:
            continue
        stem = f.controller if names.count(f.controller) == 1 else f"flight{f.index}-{f.controller}"
        path = out / f"{stem}.csv"
        try:
            write_sil_csv(frame, path)
        except OSError as e:
            problems.append(f"cannot write {path}: {e}")
            continue
        truth = "with truth" if not f.truth.empty else "no truth"
        print(f"wrote {path} ({len(frame)} rows, flight {f.flight_id}, {truth})")
    for p in problems:
        print(f"lqdg-log: {p}", file=sys.stderr)
    if not log.flights:
        print(f"lqdg-log: no {a.prefix}TELEMETRY messages in {a.log}", file=sys.stderr)
        return 1
    return 1 if problems else 0


def mcap_command(a: argparse.Namespace) -> int:
    from . import mcap_export
    from .reader import LogError, load_types

    try:
        types = load_types(a.types)
        n = mcap_export.write(a.log, a.out, types, a.prefix)
    except LogError as e:
        print(f"lqdg-log: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"lqdg-log: cannot write {a.out}: {e}", file=sys.stderr)
        return 1
    for ch, k in sorted(n.written.items()):
        print(f"  {ch:<24} {k} messages")
    print(f"wrote {a.out}: {sum(n.written.values())} messages on {len(n.written)} channels")
    problems = []
    if not n.written:
        problems.append(f"no lqdg messages in {a.log}: the MCAP file is empty")
    if n.undecodable:
        problems.append(f"{sum(n.undecodable.values())} messages did not decode (not written): "
                        + ", ".join(f"{k} on {c}" for c, k in sorted(n.undecodable.items())))
    if n.unknown:
        problems.append(f"{sum(n.unknown.values())} messages on channels of no lqdg type (not "
                        "written): " + ", ".join(f"{k} on {c}" for c, k in sorted(n.unknown.items())))
    for p in problems:
        print(f"lqdg-log: {p}", file=sys.stderr)
    return 1 if problems else 0


def find_recorder() -> str | None:
    explicit = os.environ.get("LQDG_LOG_RECORD")
    if explicit:
        return explicit
    found = shutil.which("lqdg-log-record")
    if found:
        return found
    repos = [REPO]
    try:  # the checkout the installed package was built from (setup.py writes it)
        from ._installed_from import REPO as installed_from
        if installed_from:
            repos.insert(0, pathlib.Path(installed_from))
    except ImportError:
        pass
    for repo in repos:
        for b in ("dev", "release", "ci", "asan"):
            p = repo / "build" / b / "bin" / "lqdg-log-record"
            if p.is_file() and os.access(p, os.X_OK):
                return str(p)
    return None


def record_command(args: list[str]) -> int:
    exe = find_recorder()
    if exe is None:
        print("lqdg-log: lqdg-log-record not found (set LQDG_LOG_RECORD, put it on PATH, or "
              "build it: cmake --build --preset dev --target lqdg-log-record)", file=sys.stderr)
        return 3
    try:
        os.execv(exe, [exe, *args])
    except OSError as e:
        print(f"lqdg-log: cannot run {exe}: {e}", file=sys.stderr)
        return 3


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "record":  # the C++ recorder parses its own flags
        return record_command(argv[1:])
    p = argparse.ArgumentParser(
        prog="lqdg-log", description="Recorded LCM logs of lqdg flights (lqdg-log record, "
        "lcm-logger): summary, SIL-format CSVs, MCAP for Foxglove/PlotJuggler.", epilog=EXIT)
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("record", help="record LCM channels into a log, counting what is lost (the "
                   "C++ lqdg-log-record; lqdg-log record --help)", add_help=False)
    m = sub.add_parser("summary", help="flights, durations, controllers, counts, gaps, drops",
                       description="Per flight (flight_id): controller, duration, message "
                       "counts, gaps (missing steps, telemetry and truth), events, records the "
                       "publisher's queue dropped; and the messages published but not in the "
                       "log (from the publisher's last stats_t).",
                       epilog="Exit status: 0 the log is complete; 1 it cannot be read, holds "
                       "no flight, or a step or a published message is missing or did not "
                       "decode; 2 bad usage.")
    m.add_argument("log", help="an LCM log (lqdg-log record or lcm-logger wrote it)")
    m.add_argument("--json", action="store_true", help="the report as JSON")
    c = sub.add_parser("csv", help="one CSV per flight, in the SIL CSV's columns",
                       description="One CSV per flight (flight_id) in exactly the SIL CSV's "
                       "columns (sil/outputs.cpp): DIR/<controller>.csv.",
                       epilog="Exit status: 0 every flight written; 1 the log cannot be read "
                       "or a flight is incomplete (what could be written is written); 2 bad "
                       "usage.")
    c.add_argument("log", help="an LCM log (lqdg-log record or lcm-logger wrote it)")
    c.add_argument("--out", required=True, help="directory for the CSVs (created if missing)")
    x = sub.add_parser("mcap", help="an MCAP file with JSON-schema channels (Foxglove, "
                       "PlotJuggler)",
                       description="Every lqdg LCM channel of the log as an MCAP channel "
                       "(json messages, the LCM type's JSON Schema), at the receive times.",
                       epilog="Exit status: 0 every message written; 1 the log cannot be read, "
                       "the file cannot be written, or messages were left out (no lqdg type, "
                       "or did not decode; they are counted); 2 bad usage.")
    x.add_argument("log", help="an LCM log (lqdg-log record or lcm-logger wrote it)")
    x.add_argument("--out", required=True, help="the MCAP file to write (replaced if there)")
    for s in (m, c, x):
        s.add_argument("--types", help="directory holding the generated lqdg_lcm Python package "
                       "(default: the installed one, else build/{ci,dev,asan}/lcm/python)")
        s.add_argument("--prefix", default="LQDG_", help="channel prefix (default LQDG_)")
    a = p.parse_args(argv)
    return {"csv": csv_command, "summary": summary_command, "mcap": mcap_command}[a.command](a)


if __name__ == "__main__":
    sys.exit(main())
