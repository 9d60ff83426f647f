"""A recorded flight as lqdg-ident needs it: lqdg-sil's CSV or an LCM log (lqdg_log's reader).

What is used is what a real rig measures: the loop's measured angles and rates (the AHRS), the
rotor speed commands the loop sent, and the rotor speeds. In the SIL's CSV the rotor speeds are
the plant's (columns omega1..4; an ESC with perfect rpm telemetry); in an LCM log they are the
ESCs' reported rpm (telemetry_t.esc_rpm, 50 Hz on the rig bus), and only the samples where a
new report arrived are used. The truth columns of the CSV (roll, p, ...) are never used.
"""
from __future__ import annotations

import csv
import dataclasses
import math
import pathlib
import sys

import numpy as np

from lqdg_ident.rig import AXES, RPM

RATES = ("p", "q", "r")
MAX_BYTES = 2 * 1024**3  # a CSV larger than this is refused before it is read


class FlightError(Exception):
    pass


@dataclasses.dataclass
class Flight:
    name: str
    t: np.ndarray  # s since the release, uniform steps
    dt: float
    angle: np.ndarray  # (N, 3) rad, measured
    rate: np.ndarray  # (N, 3) rad/s, measured
    cmd: np.ndarray  # (N, 4) rad/s, the loop's rotor speed commands
    omega: np.ndarray | None  # (N, 4) rad/s, measured rotor speeds (None: not recorded)
    omega_new: np.ndarray | None  # (N,) bool: a new rotor speed measurement at this step
    runs: list[tuple[int, int]] = dataclasses.field(default_factory=list)  # gap-free [a, b)
    missing: int = 0  # steps missing in the gaps

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def _check(name: str, t: np.ndarray, arrays: dict[str, np.ndarray]):
    """The step and the gap-free runs [a, b) of the flight; refuses what cannot be a flight."""
    if len(t) < 1000:
        raise FlightError(f"{name}: {len(t)} samples in ARMED; identification needs at least "
                          "1000 (2 s at 500 Hz) of an excitation flight (sil/scenarios/"
                          "ident-chirp.toml)")
    for k, a in arrays.items():
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.argwhere(bad)[0][0])
            raise FlightError(f"{name}: {k}: not a finite number at t = {t[i]:.6g} s")
    d = np.diff(t)
    dt = float(np.median(d))
    if not dt > 0:
        raise FlightError(f"{name}: the time column does not increase")
    back = np.flatnonzero(d < 0.5 * dt)
    if back.size:
        i = int(back[0])
        raise FlightError(f"{name}: time goes back or repeats after t = {t[i]:.6g} s "
                          f"({d[i]:.6g} s, the step is {dt:.6g} s): two flights in one file?")
    # A gap (steps lost by a recorder) splits the flight into runs; the fit uses each whole.
    gaps = np.flatnonzero(d > 1.5 * dt)
    cuts = [0, *(int(g) + 1 for g in gaps), len(t)]
    runs = [(a, b) for a, b in zip(cuts[:-1], cuts[1:])]
    missing = int(round(float(np.sum(d[gaps] / dt - 1.0)))) if gaps.size else 0
    return dt, runs, missing


def read_csv(path: str) -> Flight:
    p = pathlib.Path(path)
    if not p.is_file():
        raise FlightError(f"{path}: not a regular file")
    if p.stat().st_size > MAX_BYTES:
        raise FlightError(f"{path}: larger than {MAX_BYTES} bytes")
    need = ["t", *(a + "_meas" for a in AXES), *(r + "_meas" for r in RATES),
            *(f"omega{i}_cmd" for i in range(1, 5))]
    with open(p, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except (StopIteration, UnicodeDecodeError, csv.Error) as e:
            raise FlightError(f"{path}: not a CSV with a header line ({e or 'empty'})") from None
        col = {c: i for i, c in enumerate(header)}
        missing = [c for c in need if c not in col]
        if missing:
            raise FlightError(f"{path}: not an lqdg-sil/lqdg-log CSV: missing columns "
                              f"{', '.join(missing)}")
        has_omega = all(f"omega{i}" in col for i in range(1, 5))
        rows = []
        try:
            for n, row in enumerate(reader, start=2):
                if len(row) != len(header):
                    raise FlightError(f"{path}:{n}: {len(row)} fields, the header has "
                                      f"{len(header)}")
                if "state" in col and row[col["state"]] != "ARMED":
                    continue
                rows.append(row)
        except (UnicodeDecodeError, csv.Error) as e:
            raise FlightError(f"{path}: {e}") from None

    def column(name: str, allow_empty=False) -> np.ndarray | None:
        i = col[name]
        vals = [r[i] for r in rows]
        if allow_empty and all(v == "" for v in vals):
            return None
        try:
            return np.array([float(v) for v in vals])
        except ValueError:
            bad = next(v for v in vals if not _is_float(v))
            raise FlightError(f"{path}: column {name}: {bad[:40]!r} is not a number") from None

    t = column("t")
    angle = np.stack([column(a + "_meas") for a in AXES], 1)
    rate = np.stack([column(r + "_meas") for r in RATES], 1)
    cmd = np.stack([column(f"omega{i}_cmd") for i in range(1, 5)], 1)
    omega = None
    if has_omega:
        cols = [column(f"omega{i}", allow_empty=True) for i in range(1, 5)]
        if all(c is not None for c in cols):
            omega = np.stack(cols, 1)
    arrays = {"angles": angle, "rates": rate, "rotor commands": cmd}
    if omega is not None:
        arrays["rotor speeds"] = omega
    dt, runs, missing = _check(path, t, arrays)
    return Flight(name=p.name, t=t, dt=dt, angle=angle, rate=rate, cmd=cmd, omega=omega,
                  omega_new=None if omega is None else np.ones(len(t), bool), runs=runs,
                  missing=missing)


def _is_float(v: str) -> bool:
    try:
        float(v)
        return True
    except ValueError:
        return False


def _lqdg_log():
    """The lqdg_log package (installed, or tools/python beside this one); an older
    tools/python/lqdg_log.py module works too."""
    try:
        import lqdg_log  # noqa: F401
    except ImportError:
        sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
        try:
            import lqdg_log  # noqa: F401
        except ImportError as e:
            raise FlightError(f"reading an LCM log needs lqdg_log (tools/python): {e}") from None
    return lqdg_log


def read_lcm(path: str, flight_index: int | None, types_dir: str | None,
             prefix: str = "LQDG_") -> Flight:
    if not pathlib.Path(path).is_file():
        raise FlightError(f"{path}: not a regular file")
    ll = _lqdg_log()
    if hasattr(ll, "load_types"):  # the lqdg_log package (pandas reader)
        return _read_lcm_frames(ll, path, flight_index, types_dir, prefix)
    try:
        types_path = ll.find_types(types_dir)
        sys.path.insert(0, str(types_path))
        import lqdg_lcm as types  # generated by lcm-gen -p (target lqdg_lcm_python)
        log = ll.read_log(path, prefix, types)
    except SystemExit as e:  # lqdg_log.py reports its errors by sys.exit(message)
        raise FlightError(str(e.code)) from None
    except (OSError, ValueError) as e:
        raise FlightError(f"{path}: cannot read the LCM log: {e}") from None
    flights = [f for f in log.flights if f.telemetry]
    names = [ll.name_of(ll.CONTROLLERS, next(iter(f.telemetry.values())).controller)
             for f in flights]
    k = _choose(path, flight_index, names, prefix)
    f = flights[k - 1]
    ms = [f.telemetry[s] for s in sorted(f.telemetry)
          if f.telemetry[s].armed_us >= 0 and f.telemetry[s].t_us >= f.telemetry[s].armed_us
          and f.telemetry[s].state == 2]  # ARMED
    if not ms:
        raise FlightError(f"{path}: flight {k} never reached ARMED")
    t = np.array([(float(m.t_us) - float(m.armed_us)) * 1e-6 for m in ms])
    steps = np.array([m.step for m in ms], float)
    angle = np.array([list(m.angle) for m in ms], float)
    rate = np.array([list(m.rate) for m in ms], float)
    cmd = np.array([list(m.omega) for m in ms], float)
    rpm = np.array([list(m.esc_rpm) for m in ms], float)
    return _lcm_flight(path, k, names[k - 1], t, steps, angle, rate, cmd, rpm)


def _choose(path: str, flight_index: int | None, names: list[str], prefix: str) -> int:
    if not names:
        raise FlightError(f"{path}: no telemetry in the log (channel {prefix}TELEMETRY)")
    if flight_index is None:
        if len(names) > 1:
            listing = ", ".join(f"{i + 1}: {n}" for i, n in enumerate(names))
            raise FlightError(f"{path}: the log holds {len(names)} flights ({listing}); "
                              "choose one with --flight N")
        return 1
    if not 1 <= flight_index <= len(names):
        raise FlightError(f"{path}: --flight {flight_index}: the log holds {len(names)} "
                          "flights")
    return flight_index


def _read_lcm_frames(ll, path, flight_index, types_dir, prefix) -> Flight:
    try:
        types = ll.load_types(types_dir)
        log = ll.read_log(path, prefix, types)
    except (ll.LogError if hasattr(ll, "LogError") else OSError, OSError, ValueError) as e:
        raise FlightError(f"{path}: cannot read the LCM log: {e}") from None
    flights = [f for f in log.flights if not f.telemetry.empty]
    k = _choose(path, flight_index, [f.controller for f in flights], prefix)
    fl = flights[k - 1]
    d = fl.released()
    d = d[d["state"] == "ARMED"]
    if d.empty:
        raise FlightError(f"{path}: flight {k} never reached ARMED")
    col = lambda names: d[list(names)].to_numpy(float)  # noqa: E731
    return _lcm_flight(path, k, fl.controller, d["t"].to_numpy(float), d["step"].to_numpy(float),
                       col(a + "_meas" for a in AXES), col(r + "_meas" for r in RATES),
                       col(f"omega{i}_cmd" for i in range(1, 5)),
                       col(f"esc_rpm{i}" for i in range(1, 5)))


def _lcm_flight(path, k, controller, t, steps, angle, rate, cmd, rpm) -> Flight:
    """The loop is periodic: a step's time is its number times the period (the median of the
    loop clock's steps), so a real-time loop's jitter (a late step, the next one early) does
    not split the flight; a missing step number is a gap. (Resampling onto the loop clock
    instead fitted lqdg-fw --sim-rig's flights worse: its rig advances one period a step.)"""
    if len(t) > 1:
        ds = np.diff(steps)
        if np.any(ds <= 0):
            i = int(np.flatnonzero(ds <= 0)[0])
            raise FlightError(f"{path} flight {k}: step {int(steps[i + 1])} after step "
                              f"{int(steps[i])}")
        period = float(np.median(np.diff(t) / ds))
        if not period > 0:
            raise FlightError(f"{path} flight {k}: the loop clock does not advance")
        t = t[0] + (steps - steps[0]) * period
    omega = omega_new = None
    if np.any(rpm > 0):
        omega = rpm * RPM
        omega_new = np.r_[True, np.any(np.diff(rpm, axis=0) != 0, axis=1)]
    dt, runs, missing = _check(f"{path} flight {k}", t,
                               {"angles": angle, "rates": rate, "rotor commands": cmd})
    if omega_new is not None:
        for a, _ in runs:  # the value held across a gap is not a new report
            omega_new[a] = True
    return Flight(name=f"{pathlib.Path(path).name} flight {k} ({controller})", t=t, dt=dt,
                  angle=angle, rate=rate, cmd=cmd, omega=omega, omega_new=omega_new, runs=runs,
                  missing=missing)


def read_flight(path: str, flight_index: int | None = None, types_dir: str | None = None) -> Flight:
    if path.endswith(".csv"):
        if flight_index is not None:
            raise FlightError(f"{path}: --flight applies to LCM logs; a CSV is one flight")
        return read_csv(path)
    return read_lcm(path, flight_index, types_dir)


def segments(runs: list[tuple[int, int]], length: int) -> list[tuple[int, int]]:
    """[start, stop) index ranges of whole segments of `length` samples inside the runs."""
    out = []
    for a, b in runs:
        out += [(a + i * length, a + (i + 1) * length) for i in range((b - a) // length)]
    return out


assert math.isclose(RPM, 0.10471975511965977)
