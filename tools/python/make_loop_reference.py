#!/usr/bin/env python3
"""Independent reference for the per-axis controllers: scipy designs and a numpy simulation.

For every axis of the shipped configuration (config/rig.toml, read with tomllib) this script
 - discretizes the design model x = [rate, angle, z], z' = ref - angle, by exact ZOH (scipy expm),
 - solves the LQIR-DG game (scipy solve_discrete_are with B~ = [B E], R~ = diag(R, -R_d)) and
   the LQIR / LQR problems, checking the saddle point R_d - E'PE > 0 and Schur stability,
 - simulates each controller against the discretized linear model with the controller
   semantics documented in include/lqdg/control/controller.hpp (setpoint slew at the rate limit with
   the slew fed forward, the integrator row of the ZOH model without its torque term,
   torque = demand: no mixer),
   for a 10 deg step and for a constant disturbance torque,
and writes tests/data/loop_reference.json. tests/control/test_loop_linear.cpp checks lqdg's gains,
trajectories and metrics against it. Run through tools/scripts/make-reference-data.sh.
"""
import json
import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import scipy
import scipy.linalg as sl

ROOT = Path(__file__).resolve().parents[2]
AXES = ["roll", "pitch", "yaw"]
STEP_DEG = 10.0
STEP_AT_S = 0.1
STEP_DURATION_S = 4.0
DIST_NM = 0.1
DIST_AT_S = 0.1
DIST_DURATION_S = 8.0
SAMPLE_EVERY = 25  # trajectory samples kept in the JSON (every 50 ms at 2 ms)


def zoh(a, b, dt):
    n, m = a.shape[0], b.shape[1]
    big = np.zeros((n + m, n + m))
    big[:n, :n] = a
    big[:n, n:] = b
    e = sl.expm(big * dt)
    return e[:n, :n], e[:n, n:]


def schur(a):
    return float(np.max(np.abs(np.linalg.eigvals(a)))) < 1.0


def game_gain(ad, bd, q, r, rd):
    bt = np.hstack([bd, bd])
    rt = np.diag([r, -rd])
    p = sl.solve_discrete_are(ad, bt, q, rt)
    k = np.linalg.solve(rt + bt.T @ p @ bt, bt.T @ p @ ad)
    margin = rd - float((bd.T @ p @ bd)[0, 0])
    assert margin > 0, f"no saddle point (margin {margin})"
    assert schur(ad - bt @ k), "game closed loop not Schur"
    assert schur(ad - bd @ k[0:1]), "controller loop not Schur"
    return k[0], margin


def lqr_gain(ad, bd, q, r):
    p = sl.solve_discrete_are(ad, bd, q, np.array([[r]]))
    k = np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad)
    assert schur(ad - bd @ k)
    return k[0]


def simulate(ad, bd, k, irow, dt, limits, steps, setpoint_fn, dist_fn, inertia):
    """Plant: exact ZOH of the double integrator. Controller: controller.hpp's semantics."""
    angle_limit, rate_limit, integral_limit = limits
    a2, b2 = ad[:2, :2], bd[:2, 0]
    x = np.zeros(2)  # rate, angle
    ref, z = 0.0, 0.0
    max_step = rate_limit * dt
    kz = k[2] if len(k) == 3 else 0.0
    zmax = integral_limit / abs(kz) if kz != 0 else 0.0
    out = {"angle": [], "torque": [], "integrator": []}
    for i in range(steps):
        t = i * dt
        target = min(max(setpoint_fn(t), -angle_limit), angle_limit)
        step = min(max(target - ref, -max_step), max_step)
        rate_ref = step / dt
        e = [x[0] - rate_ref, x[1] - ref]
        u = -(k[0] * e[0] + k[1] * e[1]) - kz * z
        if len(k) == 3:
            z = z + irow[0] * e[0] + irow[1] * e[1]
            z = min(max(z, -zmax), zmax)
        d = dist_fn(t)
        x = a2 @ x + b2 * (u + d)
        ref += step
        out["angle"].append(float(x[1]))
        out["torque"].append(float(u))
        out["integrator"].append(float(z))
    return out


def step_metrics(angle, dt, target, start_index):
    a = np.asarray(angle[start_index:])
    band = 0.02 * abs(target)
    outside = np.nonzero(np.abs(a - target) > band)[0]
    settle = (outside[-1] + 1) * dt if len(outside) else 0.0
    overshoot = max(0.0, (a.max() - target) / target * 100.0)
    return settle, overshoot


def main():
    cfg = tomllib.loads((ROOT / "config" / "rig.toml").read_text())
    # The double-integrator design of the shipped weights with R_d = 8 (the default before the
    # delay-aware design; tests/control/test_loop_linear.cpp flies that configuration, the
    # delay-aware one is checked against tools/python/make_robustness_reference.py).
    for axis in ("roll", "pitch", "yaw"):
        cfg["design"]["game"][axis]["rd"] = 8.0
    dt = cfg["loop"]["period_s"]
    inertia = {"roll": cfg["rig"]["ixx"], "pitch": cfg["rig"]["iyy"], "yaw": cfg["rig"]["izz"]}
    ctl = cfg["control"]
    result = {
        "generator": "tools/python/make_loop_reference.py",
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "config": "config/rig.toml",
        "dt": dt,
        "step_deg": STEP_DEG,
        "step_at_s": STEP_AT_S,
        "step_duration_s": STEP_DURATION_S,
        "disturbance_nm": DIST_NM,
        "disturbance_at_s": DIST_AT_S,
        "disturbance_duration_s": DIST_DURATION_S,
        "sample_every": SAMPLE_EVERY,
        "axes": {},
    }
    for ai, axis in enumerate(AXES):
        g = cfg["design"]["game"][axis]
        lq = cfg["design"]["lqr"][axis]
        a = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        b = np.array([[1.0 / inertia[axis]], [0.0], [0.0]])
        ad, bd = zoh(a, b, dt)
        q3 = np.diag(g["q"])
        k_game, margin = game_gain(ad, bd, q3, g["r"], g["rd"])
        k_lqir = lqr_gain(ad, bd, q3, g["r"])
        k_lqr = lqr_gain(ad[:2, :2], bd[:2], np.diag(lq["q"]), lq["r"])
        irow = [float(ad[2, 0]), float(ad[2, 1])]  # no torque term: controller.hpp
        deg = math.pi / 180.0
        limits = (ctl["angle_limit_deg"][ai] * deg, ctl["rate_limit_dps"][ai] * deg,
                  ctl["integral_limit_nm"][ai])
        target = STEP_DEG * deg
        entry = {
            "gains": {"lqdg": k_game.tolist(), "lqir": k_lqir.tolist(), "lqr": k_lqr.tolist()},
            "saddle_margin": margin,
            "integrator_row": irow,
            "controllers": {},
        }
        for name, k in (("lqdg", k_game), ("lqir", k_lqir), ("lqr", k_lqr)):
            n_step = int(round(STEP_DURATION_S / dt))
            s = simulate(ad, bd, k, irow, dt, limits, n_step,
                         lambda t: target if t >= STEP_AT_S - 1e-12 else 0.0, lambda t: 0.0,
                         inertia[axis])
            start = int(round(STEP_AT_S / dt))
            settle, overshoot = step_metrics(s["angle"], dt, target, start)
            n_dist = int(round(DIST_DURATION_S / dt))
            dsim = simulate(ad, bd, k, irow, dt, limits, n_dist, lambda t: 0.0,
                            lambda t: DIST_NM if t >= DIST_AT_S - 1e-12 else 0.0, inertia[axis])
            entry["controllers"][name] = {
                "step": {
                    "settling_time_s": settle,
                    "overshoot_pct": overshoot,
                    "peak_torque_nm": float(np.max(np.abs(s["torque"]))),
                    "angle": s["angle"][::SAMPLE_EVERY],
                    "torque": s["torque"][::SAMPLE_EVERY],
                },
                "disturbance": {
                    "peak_deviation_rad": float(np.max(np.abs(dsim["angle"]))),
                    "final_angle_rad": dsim["angle"][-1],
                    "final_integrator": dsim["integrator"][-1],
                    "angle": dsim["angle"][::SAMPLE_EVERY],
                },
            }
        result["axes"][axis] = entry
    out = ROOT / "tests" / "data" / "loop_reference.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    for axis, e in result["axes"].items():
        for name, c in e["controllers"].items():
            st = c["step"]
            print(f"{axis:5s} {name:4s} settle {st['settling_time_s']:.3f} s  overshoot "
                  f"{st['overshoot_pct']:.2f} %  peak torque {st['peak_torque_nm']:.3f} N m  "
                  f"disturbance peak {c['disturbance']['peak_deviation_rad']:.5f} rad, final "
                  f"{c['disturbance']['final_angle_rad']:.2e} rad")
    print(f"wrote {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
