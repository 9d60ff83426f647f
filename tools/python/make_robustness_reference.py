#!/usr/bin/env python3
"""Generate tests/data/robustness_reference.json: what the implemented loop guarantees, by an
independent implementation (scipy, python-control, SLICOT through slycot), for the C++ tests of
src/robustness.cpp (tests/host/test_robustness.cpp).

Nothing here is shared with the C++ code: the models are built again from docs/design-math.md §9
and docs/robustness.md, the gains are designed again with scipy's solve_discrete_are, and the
norms and margins are computed by other methods:

* H-infinity norm of the discrete closed loop: a dense frequency sweep of sigma_max(G(e^jθ))
  (4,000 log-spaced points up to π plus 2,000 linear ones), the best point refined by
  scipy.optimize.minimize_scalar (bounded, xatol 1e-13); cross-checked against SLICOT AB13DD
  (control.norm(sys, 'inf', method='slycot')) to 1e-6 relative, or the case is refused.
  The band of frequencies around the peak where sigma_max is within 1e-6 of the norm is stored
  too: a flat peak's frequency is ill-determined, and the test accepts any peak inside it.
* Gain and phase margins of the discrete return ratio L = -C(z) P(z) at the plant input
  (a python-control StateSpace, evaluated by it): every phase and gain crossing on a 20,000-point
  log grid solved by scipy.optimize.brentq; the upper gain margin is the smallest crossing
  above 1, the lower the largest below 1; the phase margin the smallest |PM|; the delay margin
  min PM/ω. control.stability_margins(L) is stored beside them (it falls back to a coarse FRD
  method on these loops, so it is not the reference).
* Symmetric disk margin: control.disk_margins(L, omega, skew=0) on 30,000 log-spaced
  frequencies up to the Nyquist frequency.

Models (per axis, control period dt; docs/design-math.md §9):
  plant (the loop with its delays): x = [rate, angle, T, u(k-1) .. u(k-m)],
    rate' = (T + d)/I, angle' = rate, T' = (u(t - Td) - T)/tau, exact ZOH with the delay
    Td = dt + sensor latency split as (m-1) dt + s (Astrom & Wittenmark §2.3);
  double-integrator design model: x = [rate, angle], ZOH, d enters like u;
  controllers exactly as include/lqdg/control/controller.hpp at a zero reference:
    u = -k_rate rate - k_angle angle - k_z z - k_T That - sum k_hi h_i,
    z+ = z - dt^2/2 rate - dt angle, That+ = a That + b_recent u(k-m+1) + b_old u(k-m),
    h1+ = u, h(i+1)+ = h_i.
  performance output z = [sqrt(q_rate) rate, sqrt(q_angle) angle, sqrt(q_z) z, sqrt(r) u]
  (the game's weights; LQR: its own [rate, angle] weights and no z).

Cases: overrides of config/rig.toml (or config/paper-table1.toml) applied by the C++ test to
lqdg::default_rig_config() the same way.

Run: tools/scripts/make-reference-data.sh (or .venv/bin/python tools/python/make_robustness_reference.py)
"""
import json
import math
import pathlib
import sys
import tomllib
import warnings

import control as ct
import numpy as np
import scipy.linalg as sl
import scipy.optimize as so

ROOT = pathlib.Path(__file__).resolve().parents[2]
AXES = ["roll", "pitch", "yaw"]


def zoh(A, B, h):
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = sl.expm(M * h)
    return E[:n, :n], E[:n, n:]


def delayed_plant(I, tau, Td, dt, integral):
    """Discrete plant with the lag and the input delay; returns A, B (u), E (d), m, torque row."""
    if integral:
        Ac = np.array([[0, 0, 0, 1 / I], [1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 0, -1 / tau]], float)
        Bc = np.array([[0], [0], [0], [1 / tau]], float)
        Ec = np.array([[1 / I], [0], [0], [0]], float)
    else:
        Ac = np.array([[0, 0, 1 / I], [1, 0, 0], [0, 0, -1 / tau]], float)
        Bc = np.array([[0], [0], [1 / tau]], float)
        Ec = np.array([[1 / I], [0], [0]], float)
    n = Ac.shape[0]
    m = max(1, math.ceil(Td / dt - 1e-9))
    s = Td - (m - 1) * dt
    Phi, _ = zoh(Ac, Bc, dt)
    _, Ed = zoh(Ac, Ec, dt)
    rest = dt - s
    if rest > 1e-9 * dt:
        Phir, Ga = zoh(Ac, Bc, rest)
    else:
        Phir, Ga = np.eye(n), np.zeros((n, 1))
    _, Gs = zoh(Ac, Bc, s)
    Gb = Phir @ Gs
    N = n + m
    A = np.zeros((N, N))
    B = np.zeros((N, 1))
    E = np.zeros((N, 1))
    A[:n, :n] = Phi
    A[:n, n + m - 1] += Gb[:, 0]
    if m >= 2:
        A[:n, n + m - 2] += Ga[:, 0]
    else:
        B[:n, 0] += Ga[:, 0]
    B[n, 0] = 1.0
    for i in range(1, m):
        A[n + i, n + i - 1] = 1.0
    E[:n] = Ed
    row = dict(a=math.exp(-dt / tau), b_recent=(1 - math.exp(-rest / tau)) if rest > 1e-9 * dt else 0.0,
               b_old=(math.exp(-rest / tau) if rest > 1e-9 * dt else 1.0) * (1 - math.exp(-s / tau)))
    return A, B, E, m, row


def dare_gain(A, B, E, Q, r, rd):
    if E is None:
        P = sl.solve_discrete_are(A, B, Q, np.array([[r]]))
        return np.linalg.solve(r + B.T @ P @ B, B.T @ P @ A)
    Bt = np.hstack([B, E])
    Rt = np.diag([r, -rd])
    P = sl.solve_discrete_are(A, Bt, Q, Rt)
    G = np.linalg.solve(Rt + Bt.T @ P @ Bt, Bt.T @ P @ A)
    assert rd - (E.T @ P @ E)[0, 0] > 0, "no saddle point"
    return G[:1]


def design_axis(cfg, a):
    """Gains in the controller's layout [rate, angle, z, T, h1..] and the controller rows."""
    I = cfg["rig"][["ixx", "iyy", "izz"][a]]
    dt = cfg["loop"]["period_s"]
    d = cfg["design"]
    g = d["game"][AXES[a]]
    lq = d["lqr"][AXES[a]]
    out = {}
    if d["model"] == "delay_aware":
        Td = dt + d["sensor_latency_s"]
        tau = d["rotor_tau_s"]
        A, B, E, m, row = delayed_plant(I, tau, Td, dt, True)
        Q = np.zeros(A.shape)
        Q[0, 0], Q[1, 1], Q[2, 2] = g["q"][:3]
        out["lqdg"] = list(dare_gain(A, B, E, Q, g["r"], g["rd"])[0])
        out["lqir"] = list(dare_gain(A, B, None, Q, g["r"], None)[0])
        Al, Bl, El, ml, _ = delayed_plant(I, tau, Td, dt, False)
        Ql = np.zeros(Al.shape)
        Ql[0, 0], Ql[1, 1] = lq["q"]
        k = list(dare_gain(Al, Bl, None, Ql, lq["r"], None)[0])
        out["lqr"] = k[:2] + [0.0] + k[2:]
        out["history"] = m
        out["row"] = row
    else:
        Ac = np.array([[0, 0, 0], [1, 0, 0], [0, -1, 0]], float)
        Bc = np.array([[1 / I], [0], [0]], float)
        A, B = zoh(Ac, Bc, dt)
        Q = np.diag(g["q"][:3])
        out["lqdg"] = list(dare_gain(A, B, B, Q, g["r"], g["rd"])[0])
        out["lqir"] = list(dare_gain(A, B, None, Q, g["r"], None)[0])
        A2, B2 = A[:2, :2], B[:2]
        out["lqr"] = list(dare_gain(A2, B2, None, np.diag(lq["q"]), lq["r"], None)[0])
        out["history"] = 0
        out["row"] = dict(a=0.0, b_recent=0.0, b_old=0.0)
    out["i_rate"] = -dt * dt / 2
    out["i_angle"] = -dt
    return out


def controller(gains, kind):
    K = gains[kind]
    integ = kind != "lqr"
    m = gains["history"]
    nz, nt = (1 if integ else 0), (1 if m > 0 else 0)
    n = nz + nt + m
    Ak = np.zeros((n, n))
    Bk = np.zeros((n, 2))
    Ck = np.zeros((1, n))
    Dk = np.array([[-K[0], -K[1]]])
    if integ:
        Ck[0, 0] = -K[2]
        Ak[0, 0] = 1
        Bk[0] = [gains["i_rate"], gains["i_angle"]]
    if m > 0:
        it, ih = nz, nz + nt
        Ck[0, it] = -K[3]
        for i in range(m):
            Ck[0, ih + i] = -K[4 + i]
        r = gains["row"]
        Ak[it, it] = r["a"]
        Ak[it, ih + m - 1] += r["b_old"]
        if m >= 2:
            Ak[it, ih + m - 2] += r["b_recent"]
        else:
            Ak[it] += r["b_recent"] * Ck[0]
            Bk[it] += r["b_recent"] * Dk[0]
        Ak[ih] += Ck[0]
        Bk[ih] += Dk[0]
        for i in range(1, m):
            Ak[ih + i, ih + i - 1] = 1
    return Ak, Bk, Ck, Dk


def plant(I, tau, Td, dt):
    if Td > 0 and tau > 0:
        A, B, E, _, _ = delayed_plant(I, tau, Td, dt, False)
    else:
        A = np.array([[1, 0], [dt, 1]], float)
        B = np.array([[dt / I], [dt * dt / (2 * I)]])
        E = B.copy()
    C = np.zeros((2, A.shape[0]))
    C[0, 0] = C[1, 1] = 1
    return A, B, E, C


def hinf(A, B, C, D, dt):
    rho = max(abs(np.linalg.eigvals(A)))
    if rho >= 1:
        return None
    n = A.shape[0]

    def sig(th):
        G = C @ np.linalg.solve(np.exp(1j * th) * np.eye(n) - A, B) + D
        return np.linalg.svd(G, compute_uv=False)[0]

    grid = np.concatenate([np.pi * np.logspace(-7, 0, 4000), np.linspace(0, np.pi, 2000)])
    vals = np.array([sig(t) for t in grid])
    order = np.argsort(-vals)
    best_v, best_t = vals[order[0]], grid[order[0]]
    for i in order[:5]:
        t0 = grid[i]
        lo, hi = max(0.0, t0 * 0.98 - 1e-9), min(np.pi, t0 * 1.02 + 1e-9)
        r = so.minimize_scalar(lambda t: -sig(t), bounds=(lo, hi), method="bounded",
                               options=dict(xatol=1e-13, maxiter=500))
        if -r.fun > best_v:
            best_v, best_t = -r.fun, r.x
    # Where the peak is flat its frequency is ill-determined: the band around it in which
    # sigma_max stays within 1e-6 of the norm (grid points inside it, edges solved by brentq).
    thr = best_v * (1 - 1e-6)
    ts = np.sort(np.concatenate([grid, [best_t]]))
    vs = np.array([sig(t) for t in ts])
    k = int(np.searchsorted(ts, best_t))
    lo_i = k
    while lo_i > 0 and vs[lo_i - 1] >= thr:
        lo_i -= 1
    hi_i = k
    while hi_i + 1 < len(ts) and vs[hi_i + 1] >= thr:
        hi_i += 1
    f = lambda t: sig(t) - thr
    band_lo = so.brentq(f, ts[lo_i - 1], ts[lo_i], xtol=1e-14) if lo_i > 0 and f(ts[lo_i]) > 0 else ts[lo_i]
    band_hi = so.brentq(f, ts[hi_i], ts[hi_i + 1], xtol=1e-14) if hi_i + 1 < len(ts) and f(ts[hi_i]) > 0 else ts[hi_i]
    to_hz = 1 / (2 * np.pi * dt)
    band = dict(peak_band_hz=[band_lo * to_hz, band_hi * to_hz])
    sysd = ct.ss(A, B, C, D, dt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ab13 = ct.norm(sysd, p="inf", method="slycot")
    if not np.isfinite(ab13):
        # python-control refuses poles within its tolerance of the unit circle (the paper's yaw
        # weights leave one at |z| = 0.999993); the sweep alone stands for those.
        assert rho > 0.9999, f"AB13DD: infinite norm for a stable system (spectral radius {rho})"
        return dict(norm=best_v, peak_hz=best_t / (2 * np.pi * dt), ab13dd=None, sweep_vs_ab13dd=None,
                    **band)
    rel = abs(ab13 - best_v) / best_v
    assert rel < 1e-6, f"sweep {best_v} and AB13DD {ab13} disagree ({rel:.2e})"
    return dict(norm=best_v, peak_hz=best_t / (2 * np.pi * dt), ab13dd=ab13, sweep_vs_ab13dd=rel, **band)


def margins(Ap, Bp, Cp, Ak, Bk, Ck, Dk, dt):
    npl, nk = Ap.shape[0], Ak.shape[0]
    n = npl + nk
    A = np.zeros((n, n))
    A[:npl, :npl] = Ap
    A[npl:, :npl] = Bk @ Cp
    A[npl:, npl:] = Ak
    B = np.zeros((n, 1))
    B[:npl] = Bp
    U = np.hstack([Dk @ Cp, Ck])
    L = ct.ss(A, B, -U, 0, dt)

    def Lz(th):
        return complex(L(np.exp(1j * th)))

    # Crossings on a dense grid, each solved by scipy's brentq on python-control's response.
    grid = np.pi * np.logspace(-7, 0, 20000)
    vals = np.array([Lz(t) for t in grid])
    gms, pms, dms = [], [], []
    for i in range(len(grid) - 1):
        a, b = grid[i], grid[i + 1]
        if (vals[i].imag < 0) != (vals[i + 1].imag < 0):
            t = so.brentq(lambda x: Lz(x).imag, a, b, xtol=1e-15, rtol=1e-15)
            v = Lz(t)
            if v.real < 0:
                gms.append(-1 / v.real)
        if (abs(vals[i]) < 1) != (abs(vals[i + 1]) < 1):
            t = so.brentq(lambda x: abs(Lz(x)) - 1, a, b, xtol=1e-15, rtol=1e-15)
            ph = math.degrees(np.angle(Lz(t)))
            pm = ph - 180 if 180 + ph > 180 else 180 + ph
            pms.append(pm)
            dms.append(pm * math.pi / 180 / (t / dt) if pm > 0 else 0.0)
    v = Lz(np.pi)
    if abs(v.imag) < 1e-12 * max(1, abs(v)) and v.real < 0:
        gms.append(-1 / v.real)
    up = [g for g in gms if g > 1]
    down = [g for g in gms if g < 1]
    out = dict(gain_margin_up_db=20 * math.log10(min(up)) if up else None,
               gain_margin_down_db=20 * math.log10(max(down)) if down else None)
    if pms:
        out["phase_margin_deg"] = float(min(pms, key=abs))
        out["delay_margin_ms"] = 1e3 * min(dms)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm, pm, sm, wpc, wgc, wms = ct.stability_margins(L)
    # JSON has no infinity: an unbounded margin is stored as null.
    out["python_control_stability_margins"] = {
        k: (float(v) if np.isfinite(v) else None) for k, v in (("gm", gm), ("pm", pm))}
    omega = np.logspace(-6, math.log10(math.pi / dt * (1 - 1e-9)), 30000)
    dm, dgm, dpm = ct.disk_margins(L, omega, skew=0.0)
    out["disk_margin_alpha"] = float(dm)
    out["disk_phase_margin_deg"] = float(dpm)
    return out


def analyse(cfg):
    dt = cfg["loop"]["period_s"]
    d = cfg["design"]
    res = {}
    for a, name in enumerate(AXES):
        I = cfg["rig"][["ixx", "iyy", "izz"][a]]
        gains = design_axis(cfg, a)
        Td_real = dt + d["sensor_latency_s"]
        tau_real = d["rotor_tau_s"]
        loops = {"real": (tau_real, Td_real)}
        loops["design"] = (tau_real, Td_real) if d["model"] == "delay_aware" else (0.0, 0.0)
        ax = dict(gains={k: gains[k] for k in ("lqdg", "lqir", "lqr")}, history=gains["history"],
                  bound_sqrt_rd=math.sqrt(d["game"][name]["rd"]))
        for loop, (tau, Td) in loops.items():
            Ap, Bp, Ep, Cp = plant(I, tau, Td, dt)
            per = {}
            for kind in ("lqdg", "lqir", "lqr"):
                Ak, Bk, Ck, Dk = controller(gains, kind)
                npl, nk = Ap.shape[0], Ak.shape[0]
                n = npl + nk
                A = np.zeros((n, n))
                A[:npl, :npl] = Ap + Bp @ Dk @ Cp
                A[:npl, npl:] = Bp @ Ck
                A[npl:, :npl] = Bk @ Cp
                A[npl:, npl:] = Ak
                Bd = np.zeros((n, 1))
                Bd[:npl] = Ep
                U = np.hstack([Dk @ Cp, Ck])
                if kind == "lqr":
                    q = d["lqr"][name]["q"]
                    r = d["lqr"][name]["r"]
                    Cz = np.zeros((3, n))
                    Cz[0, 0], Cz[1, 1] = math.sqrt(q[0]), math.sqrt(q[1])
                    Cz[2] = math.sqrt(r) * U[0]
                else:
                    q = d["game"][name]["q"]
                    r = d["game"][name]["r"]
                    Cz = np.zeros((4, n))
                    Cz[0, 0], Cz[1, 1], Cz[2, npl] = math.sqrt(q[0]), math.sqrt(q[1]), math.sqrt(q[2])
                    Cz[3] = math.sqrt(r) * U[0]
                Ca = np.zeros((1, n))
                Ca[0, 1] = 1
                entry = dict(spectral_radius=float(max(abs(np.linalg.eigvals(A)))),
                             hinf_d_to_z=hinf(A, Bd, Cz, np.zeros((Cz.shape[0], 1)), dt),
                             hinf_d_to_angle=hinf(A, Bd, Ca, np.zeros((1, 1)), dt))
                if entry["spectral_radius"] < 1:
                    entry["margins"] = margins(Ap, Bp, Cp, Ak, Bk, Ck, Dk, dt)
                per[kind] = entry
            ax[loop] = per
        res[name] = ax
    return res


CASES = [
    ("shipped", "config/rig.toml", {}),
    ("double_integrator", "config/rig.toml", {"model": "double_integrator", "rd": 8.0}),
    ("slow_rotors", "config/rig.toml", {"rotor_tau_s": 0.08, "sensor_latency_s": 0.008, "rd": 64.0}),
    ("paper_table1", "config/paper-table1.toml", {}),
]


def main():
    cases = []
    for name, path, over in CASES:
        cfg = tomllib.loads((ROOT / path).read_text())
        for k, v in over.items():
            if k == "rd":
                for ax in AXES:
                    cfg["design"]["game"][ax]["rd"] = v
            else:
                cfg["design"][k] = v
        cases.append(dict(name=name, config=path, overrides=over, axes=analyse(cfg)))
        print(f"{name}: done", file=sys.stderr)
    out = dict(generator="tools/python/make_robustness_reference.py",
               versions=dict(numpy=np.__version__, scipy=__import__("scipy").__version__,
                             control=ct.__version__),
               cases=cases)
    dst = ROOT / "tests/data/robustness_reference.json"
    dst.write_text(json.dumps(out, indent=1, default=float, allow_nan=False) + "\n")
    print(f"wrote {dst}", file=sys.stderr)


if __name__ == "__main__":
    main()
