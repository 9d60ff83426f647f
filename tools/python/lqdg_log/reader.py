"""A recorded LCM log of lqdg flights as pandas DataFrames: one per flight and channel.

    import lqdg_log
    log = lqdg_log.read_log("run.lcmlog")
    for f in log.flights:                  # in flight_id order (the order they flew)
        print(f.index, f.flight_id, f.controller, len(f.telemetry))
        f.telemetry.plot(x="t", y=["roll_meas", "roll_ref"])   # columns as in the SIL CSV
        both = f.joined()                  # telemetry + truth on the step: the SIL CSV's rows

Column names follow the SIL's CSV (sil/outputs.cpp csv_columns(); docs/sil.md) wherever the
CSV has the quantity: telemetry's measured attitude is roll_meas..r_meas, its reference
roll_ref.., the torque demand u_roll_demand.., the rotor speed commands omega1_cmd..; truth's
attitude is roll..r, its rotor speeds omega1..omega4, the disturbance d_roll... Fields the CSV
does not have keep a name built the same way (p_ref for the rate feed-forward,
u_roll_unallocated, esc_rpm1..4) or their LCM name (health, late_steps, ...). Every frame has
t_us, step (not stats), flight_id, armed_us (telemetry, truth), t = (t_us - armed_us) 1e-6 s
(NaN before the flight's release, armed_us < 0), log_us (the recorder's receive time) and
log_index (the message's place in the log).
"""
from __future__ import annotations

import collections
import dataclasses
import importlib
import pathlib
import sys

import pandas as pd

REPO = pathlib.Path(__file__).resolve().parents[3]
AXES = ("roll", "pitch", "yaw")
RATES = ("p", "q", "r")
STATES = ("DISARMED", "ARMING", "ARMED", "FAILSAFE")  # lqdg::LoopState, to_string()
CONTROLLERS = ("lqdg", "lqir", "lqr", "none")  # lqdg::ControllerKind, to_string()
CHANNELS = ("TELEMETRY", "SIL_TRUTH", "EVENT", "STATS")  # after the prefix (LQDG_)


class LogError(Exception):
    """The log (or the types to decode it) cannot be read; the message says why."""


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


def name_of(table: tuple[str, ...], i: int) -> str:
    return table[i] if 0 <= i < len(table) else f"unknown({i})"


def load_types(types_dir: str | None = None):
    """The generated lqdg_lcm package: from types_dir if given, else the installed one (the
    pip package carries it), else a build tree of this repository (build/{ci,dev,asan})."""
    if types_dir is not None:
        d = pathlib.Path(types_dir)
        if not (d / "lqdg_lcm" / "telemetry_t.py").is_file():
            raise LogError(f"{d} holds no generated lqdg_lcm package (lqdg_lcm/telemetry_t.py)")
        sys.path.insert(0, str(d))
        sys.modules.pop("lqdg_lcm", None)
        return importlib.import_module("lqdg_lcm")
    try:
        return importlib.import_module("lqdg_lcm")
    except ImportError:
        pass
    for b in ("ci", "dev", "asan"):
        d = REPO / "build" / b / "lcm" / "python"
        if (d / "lqdg_lcm" / "telemetry_t.py").is_file():
            return load_types(str(d))
    raise LogError("no generated LCM Python types: install the package (tools/scripts/venv.sh), "
                   "build the CMake target lqdg_lcm_python, or name the directory with --types")


def _t(t_us: int, armed_us: int) -> float:
    return (float(t_us) - float(armed_us)) * 1e-6 if armed_us >= 0 else float("nan")


def _telemetry_row(m, log_us: int) -> dict:
    r = {"t_us": m.t_us, "step": m.step, "flight_id": m.flight_id, "armed_us": m.armed_us,
         "t": _t(m.t_us, m.armed_us), "log_us": log_us,
         "state": name_of(STATES, m.state), "controller": name_of(CONTROLLERS, m.controller),
         "health": m.health, "esc_missing_mask": m.esc_missing_mask,
         "esc_error_mask": m.esc_error_mask, "saturation": m.saturation}
    for i, a in enumerate(AXES):
        r[a + "_meas"] = m.angle[i]
    for i, a in enumerate(RATES):
        r[a + "_meas"] = m.rate[i]
    for i, a in enumerate(AXES):
        r[a + "_setpoint"] = m.setpoint[i]
        r[a + "_ref"] = m.reference[i]
    for i, a in enumerate(RATES):
        r[a + "_ref"] = m.rate_reference[i]
    for i, a in enumerate(AXES):
        r[a + "_integrator"] = m.integrator[i]
        r["u_" + a + "_demand"] = m.torque_demand[i]
        r["u_" + a] = m.torque[i]
        r["u_" + a + "_unallocated"] = m.torque_unallocated[i]
    for i in range(4):
        r[f"omega{i + 1}_cmd"] = m.omega[i]
    for i in range(4):
        r[f"esc_command{i + 1}"] = m.esc_command[i]
    for i in range(4):
        r[f"esc_rpm{i + 1}"] = m.esc_rpm[i]
    for i, a in enumerate(AXES):  # the SIL CSV's sat_<axis>: the axis hit either bound
        r["sat_" + a] = 1 if (m.saturation >> (2 * i)) & 3 else 0
    r["ahrs_age_s"] = m.ahrs_age_s
    r["step_interval_s"] = m.step_interval_s
    r["late_steps"] = m.late_steps
    r["dropped_records"] = m.dropped_records
    return r


def _truth_row(m, log_us: int) -> dict:
    r = {"t_us": m.t_us, "step": m.step, "flight_id": m.flight_id, "armed_us": m.armed_us,
         "t": _t(m.t_us, m.armed_us), "log_us": log_us}
    for i, a in enumerate(AXES):
        r[a] = m.angle[i]
    for i, a in enumerate(RATES):
        r[a] = m.rate[i]
    for i in range(4):
        r[f"omega{i + 1}"] = m.rotor_speed[i]
    for i, a in enumerate(AXES):
        r["d_" + a] = m.disturbance[i]
    return r


def _fields_row(m, log_us: int) -> dict:
    r = {k: getattr(m, k) for k in m.__slots__}
    r["log_us"] = log_us
    return r


@dataclasses.dataclass
class Flight:
    """One flight (one flight_id): a DataFrame per channel, rows in log order."""
    index: int  # its place in the log: 1, 2, ...
    flight_id: int
    telemetry: pd.DataFrame
    truth: pd.DataFrame
    events: pd.DataFrame
    stats: pd.DataFrame  # the publisher's reports stamped with this flight

    @property
    def channels(self) -> dict[str, pd.DataFrame]:
        return {"TELEMETRY": self.telemetry, "SIL_TRUTH": self.truth, "EVENT": self.events,
                "STATS": self.stats}

    @property
    def controller(self) -> str:
        """The controller of the flight's first step from the release on (else its first)."""
        t = self.telemetry
        if t.empty:
            return "none"
        released = t[t["armed_us"] >= 0]
        return str((released if not released.empty else t)["controller"].iloc[0])

    def released(self) -> pd.DataFrame:
        """Telemetry from the release on (armed_us >= 0, t_us >= armed_us), by step."""
        t = self.telemetry
        t = t[(t["armed_us"] >= 0) & (t["t_us"] >= t["armed_us"])]
        return t.drop_duplicates("step", keep="last").sort_values("step", kind="stable")

    def joined(self) -> pd.DataFrame:
        """The SIL CSV's rows: telemetry from the release on, each step's truth joined on
        (flight_id, step); truth columns NaN where there is none (a real rig)."""
        tel = self.released()
        truth = self.truth.drop_duplicates("step", keep="last")
        keep = ["step", "t_us", "armed_us", *AXES, *RATES, "omega1", "omega2", "omega3",
                "omega4", "d_roll", "d_pitch", "d_yaw"]
        truth = truth[keep].rename(columns={"t_us": "truth_t_us", "armed_us": "truth_armed_us"})
        return tel.merge(truth, on="step", how="left", validate="one_to_one")


@dataclasses.dataclass
class Log:
    path: str
    prefix: str
    flights: list[Flight]
    messages: collections.Counter  # channel -> messages in the log (every channel)
    undecodable: collections.Counter  # channel -> messages that did not decode
    stats: pd.DataFrame  # every stats_t, in log order
    trailing_bytes: int = 0  # bytes after the last whole record (cut short or damaged)

    def publisher_accounts(self) -> dict[str, dict]:
        """Per counted channel (TELEMETRY, SIL_TRUTH, EVENT): how many messages the publisher's
        stats_t counts rose by between its first and its last report in the log, and how many
        of those the log does not hold. A report whose counts went back (a new or restarted
        publisher) starts a new account. Messages before the first report or after the last
        are not counted: recording may have started late or stopped early."""
        import bisect
        fields = {"TELEMETRY": "telemetry_published", "SIL_TRUTH": "truth_published",
                  "EVENT": "events_published"}
        frames = {"TELEMETRY": [f.telemetry for f in self.flights],
                  "SIL_TRUTH": [f.truth for f in self.flights],
                  "EVENT": [f.events for f in self.flights]}
        out = {}
        for ch, field in fields.items():
            indices = sorted(int(i) for fr in frames[ch] for i in fr["log_index"])
            published = missing = 0
            first = prev = None  # (published count, messages received before it)
            for _, s in self.stats.sort_values("log_index").iterrows():
                now = (int(s[field]), bisect.bisect_left(indices, int(s["log_index"])))
                if first is not None and now[0] < prev[0]:  # counts went back: a new publisher
                    published += prev[0] - first[0]
                    missing += (prev[0] - first[0]) - (prev[1] - first[1])
                    first = None
                if first is None:
                    first = now
                prev = now
            if first is not None:
                published += prev[0] - first[0]
                missing += (prev[0] - first[0]) - (prev[1] - first[1])
            out[ch] = {"published": published, "not_in_log": missing}
        return out

    def flight(self, flight_id: int) -> Flight:
        for f in self.flights:
            if f.flight_id == flight_id:
                return f
        raise KeyError(flight_id)


def _frame(rows: list[dict], columns: list[str]) -> pd.DataFrame:
    return pd.DataFrame(rows) if rows else pd.DataFrame(columns=columns)


def _columns(types) -> dict[str, list[str]]:
    """The columns of each channel's frame, from a zero message of each type."""
    return {"TELEMETRY": list(_telemetry_row(types.telemetry_t(), 0)) + ["log_index"],
            "SIL_TRUTH": list(_truth_row(types.sil_truth_t(), 0)) + ["log_index"],
            "EVENT": list(_fields_row(types.event_t(), 0)) + ["log_index", "t"],
            "STATS": list(_fields_row(types.stats_t(), 0)) + ["log_index"]}


def iter_events(path: str, status: dict | None = None):
    """(timestamp µs, channel, bytes) of every record of the LCM log at path. At the end,
    status["trailing_bytes"] (if given) is the number of bytes after the last whole record
    (a log cut short or damaged there)."""
    try:
        import lcm  # the PyPI package
    except ImportError as e:
        raise LogError("reading an LCM log needs the PyPI lcm package (pinned in "
                       "tools/python/requirements.txt; tools/scripts/venv.sh installs it)") from e
    p = pathlib.Path(path)
    if not p.exists():
        raise LogError(f"{path}: No such file")
    if not p.is_file():
        raise LogError(f"{path} is not a regular file (an LCM log is one)")
    try:
        log = lcm.EventLog(str(p), "r")
    except (OSError, ValueError) as e:
        raise LogError(f"cannot read {path}: {e}") from e
    # An LCM log is records back to back: a 28-byte header (sync word, event number,
    # timestamp, channel length, data length), the channel, the data. Bytes of the file not in
    # a whole record are a torn last record (a log cut short) or damage the reader skipped.
    whole = 0
    try:
        for e in log:
            whole += 28 + len(e.channel.encode()) + len(e.data)
            yield e.timestamp, e.channel, e.data
        if status is not None:
            status["trailing_bytes"] = max(0, p.stat().st_size - whole)
    finally:
        log.close()


def decoders(types, prefix: str) -> dict:
    return {prefix + "TELEMETRY": types.telemetry_t, prefix + "SIL_TRUTH": types.sil_truth_t,
            prefix + "EVENT": types.event_t, prefix + "STATS": types.stats_t}


def read_log(path: str, prefix: str = "LQDG_", types=None) -> Log:
    """Reads the LCM log at path: raises LogError (with the reason) if it cannot."""
    if types is None:
        types = load_types()
    dec = decoders(types, prefix)
    messages, undecodable = collections.Counter(), collections.Counter()
    rows = collections.defaultdict(lambda: collections.defaultdict(list))  # flight -> ch -> rows
    stats_rows = []
    status = {}
    for index, (ts, channel, data) in enumerate(iter_events(path, status)):
        messages[channel] += 1
        cls = dec.get(channel)
        if cls is None:
            continue
        try:
            m = cls.decode(data)
        except ValueError:  # wrong fingerprint or a short message
            undecodable[channel] += 1
            continue
        if cls is types.telemetry_t:
            r = _telemetry_row(m, ts)
            rows[m.flight_id]["TELEMETRY"].append(r)
        elif cls is types.sil_truth_t:
            r = _truth_row(m, ts)
            rows[m.flight_id]["SIL_TRUTH"].append(r)
        elif cls is types.event_t:
            r = _fields_row(m, ts)
            rows[m.flight_id]["EVENT"].append(r)
        else:
            r = _fields_row(m, ts)
            stats_rows.append(r)
            if m.flight_id != 0:
                rows[m.flight_id]["STATS"].append(r)
        r["log_index"] = index  # the message's place in the log (0, 1, ...)
    cols = _columns(types)
    flights = []
    for k, fid in enumerate(sorted(i for i in rows if rows[i]["TELEMETRY"] or rows[i]["SIL_TRUTH"]
                                   or rows[i]["EVENT"]), 1):
        ch = rows[fid]
        tel = _frame(ch["TELEMETRY"], cols["TELEMETRY"])
        ev = _frame(ch["EVENT"], cols["EVENT"])
        # An event's t: its step's telemetry release time, when that step is in the log.
        if not ev.empty:
            armed = dict(zip(tel["step"], tel["armed_us"])) if not tel.empty else {}
            ev["t"] = [_t(t, armed.get(s, -1)) for t, s in zip(ev["t_us"], ev["step"])]
        flights.append(Flight(k, fid, tel, _frame(ch["SIL_TRUTH"], cols["SIL_TRUTH"]), ev,
                              _frame(ch["STATS"], cols["STATS"])))
    return Log(str(path), prefix, flights, messages, undecodable,
               _frame(stats_rows, cols["STATS"]), status.get("trailing_bytes", 0))
