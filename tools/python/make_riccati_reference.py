#!/usr/bin/env python3
"""Generate tests/data/riccati_reference.json: reference Riccati solutions for the C++ tests.

Every case is a problem in the input format of ``lqdg-design solve`` plus the expected
P, K (and Kd for games), computed with SciPy and cross-checked with SLICOT (through
slycot, the library python-control uses; an independent solver).  A case is kept only if it
passes every check listed under "Acceptance checks" below.

Conventions (the C++ solver must use exactly these)
---------------------------------------------------
Matrices are stored as lists of rows.  n states, m control inputs, q disturbance inputs.

discrete LQR      x+ = A x + B u,  u = -K x
                  P = Q + A'PA - A'PB (R + B'PB)^-1 B'PA,   K = (R + B'PB)^-1 B'PA
discrete game     x+ = A x + B u + E d,  J = sum x'Qx + u'Ru - d'Rd d,  min_u max_d
                  Bt = [B E],  Rt = blockdiag(R, -Rd)
                  P = Q + A'PA - A'PBt (Rt + Bt'PBt)^-1 Bt'PA
                  [K; -Kd] = (Rt + Bt'PBt)^-1 Bt'PA   (K is m x n, Kd is q x n)
                  u = -K x,  worst-case disturbance d = Kd x
continuous LQR    A'P + PA - P B R^-1 B' P + Q = 0,   K = R^-1 B'P
continuous game   A'P + PA - P (B R^-1 B' - E Rd^-1 E') P + Q = 0,
                  K = R^-1 B'P,  Kd = Rd^-1 E'P
"time": "continuous" together with "dt":
                  (A, [B E]) is discretized by exact zero-order hold,
                  the top block row of expm([[A, B, E], [0, 0, 0]] * dt) is
                  [Ad, Bd, Ed], and the DISCRETE problem (Ad, Bd, Ed, Q, R, Rd) is solved; the stored
                  P/K/Kd are the discrete ones.  Q and R are used unchanged (per-step cost).

Acceptance checks (a stored case must pass all; see "Gamma cases" for the bisection)
-----------------------------------------------------------------------------------
* scipy.linalg.solve_discrete_are / solve_continuous_are(A, Bt, Q, Rt) succeeds (both
  accept an indefinite, nonsingular Rt) and returns a finite P;
* slycot.sg02ad (SLICOT SG02AD, extended-pencil solver, general scaling of Q/R on, same
  stacked Bt and indefinite Rt) agrees on P, K, Kd to 1e-9 relative (Frobenius norm).
  python-control's control.dare / control.care (same SLICOT code, but called without
  scaling) are also run on every stored case and their deviation is reported on stderr;
  they are not used as the acceptance check because unscaled SLICOT is off by up to
  ~5e-7 on the stiff rig pitch problems, where SciPy and scaled SG02AD both match a
  60-digit Newton solution to ~1e-11;
* the Riccati residual is below 1e-9 * ||P||_F;
* P is symmetric positive semidefinite;
* the closed loops A - BK and (games) A - BK + E Kd are Schur (discrete) / Hurwitz
  (continuous);
* discrete: R + B'PB > 0 and (games) the saddle-point condition Rd - E'PE > 0.

Gamma cases
-----------
For a game problem, "s_min" is the smallest s such that the game with Rd replaced by s*Rd
passes all acceptance checks.  It is found by bisection in log space to 1e-7 relative;
the value stored is the admissible end of the final bracket (so s_min itself passes, and
s_min * (1 - 1e-7) may or may not).  The bracket starts at s = 1 and halves; if s = 1 is
not admissible (the rig pitch games), it doubles until admissible instead.

Inside the bisection the two purely numerical tolerances (SciPy/SLICOT agreement and the
Riccati residual) are relaxed from 1e-9 to 1e-4; the structural checks (solvable, P >= 0,
stability, saddle condition) are unchanged.  Reason: near a continuous-time boundary the
problem becomes ill-conditioned (P grows without bound, poles approach the axis) and every
solver loses accuracy, so with 1e-9 the numerical checks
fail first and bias s_min upward (by 0.18% on the continuous rig roll game, whose exact
value is R/Rd = 1/1.2577, and by 1.5% on one random 12-state game).  With 1e-4 the
bisection stops at the structural boundary: the continuous rig roll game then gives
1/1.2577 to ~1e-7.  In discrete time the saddle condition binds long before and the
relaxation changes nothing.

Cases
-----
a) random problems (dlqr_*, clqr_*, dgame_*, cgame_*, and c{lqr,game}_zoh_dt* solved after
   ZOH): random A = V J V^-1 with chosen spectra (unstable and near-boundary eigenvalues),
   PBH-checked stabilizable B, Q = C'C + small I or random SPD, R random SPD; games have
   E random or E == B ("_eb") and Rd = f * s* * W, W random SPD, f uniform in [1.5, 4],
   s* the smallest admissible scale of W.
b) the rig axes (rig_<axis>_{game,lqr}_dt*, rig_<axis>_lqr2_dt0.002, rig_<axis>_game_cont),
   3-state augmented model x = [rate, angle, int(angle_ref - angle)]; rig problems that
   fail a check are listed with the reason in the top-level "rig_dropped".
c) for every E == B game the script asserts P = P_lqr(Reff), K = R^-1 Reff K_lqr(Reff),
   Kd = Rd^-1 Reff K_lqr(Reff), Reff = (R^-1 - Rd^-1)^-1 (scalar: K = (Reff/R) K_lqr).

Determinism: every random case draws from its own numpy Generator seeded with
SeedSequence([seed, case_number]); numbers are written with Python's repr (shortest
string that round-trips the double exactly).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings

import numpy as np
import scipy
import scipy.linalg as sla

import control

import slycot

SLYCOT_VERSION = slycot.__version__

GENERATOR = "tools/python/make_riccati_reference.py"
DEFAULT_SEED = 20261212

AGREE_TOL = 1e-9  # scipy vs slycot SG02AD, relative
RESID_TOL = 1e-9  # Riccati residual relative to ||P||
PSD_TOL = 1e-10  # min eig(P) >= -PSD_TOL * ||P||
BISECT_TOL = 1e-7  # relative width of the final s_min bracket
BISECT_NUM_TOL = 1e-4  # agreement / residual tolerance inside the s_min bisection

# ----------------------------------------------------------------------------------------
# Rig model (docs/references.md §2 Rig parameters, §3 Controller weights)
# ----------------------------------------------------------------------------------------
RIG_INERTIA = {"roll": 0.02839, "pitch": 0.03066, "yaw": 0.0439}
# Paper weights on [rate, angle, int rate, int angle] folded onto the 3-state model
# [rate, angle, int(angle_ref - angle)] (rate and int-rate weights fold into the angle).
RIG_Q3 = {
    "roll": [7.91, 631.86, 214.28],
    "pitch": [9853.09, 0.13, 873.93],
    "yaw": [1.81e-4, 4.53e-4, 1.7e-5],
}
RIG_R = 1.0
RIG_RD = 1.2577
RIG_DTS = [0.001, 0.002, 0.004]
RIG_LQR2_DT = 0.002


def sym(M):
    """Exactly symmetric copy of M (IEEE addition is commutative)."""
    M = np.asarray(M, dtype=float)
    return (M + M.T) / 2.0


# ----------------------------------------------------------------------------------------
# Problem handling
# ----------------------------------------------------------------------------------------
def make_problem(name, kind, time, A, B, Q, R, E=None, Rd=None, dt=None):
    """A problem dict in the lqdg-design CLI input layout (numpy arrays inside)."""
    prob = {"name": name, "kind": kind, "time": time,
            "A": np.array(A, dtype=float), "B": np.array(B, dtype=float),
            "Q": sym(Q), "R": sym(R)}
    if kind == "game":
        prob["E"] = np.array(E, dtype=float)
        prob["Rd"] = sym(Rd)
    if dt is not None:
        assert time == "continuous", "dt is only meaningful for continuous problems"
        prob["dt"] = float(dt)
    return prob


def with_rd_scaled(prob, s):
    p = dict(prob)
    p["Rd"] = sym(s * prob["Rd"])
    return p


def zoh(A, Bt, dt):
    """Exact zero-order-hold discretization of x' = A x + Bt w."""
    n, k = Bt.shape
    M = np.zeros((n + k, n + k))
    M[:n, :n] = A
    M[:n, n:] = Bt
    Phi = sla.expm(M * dt)
    return Phi[:n, :n], Phi[:n, n:]


def solve_form(prob):
    """Return (time_of_solve, A, B, E, Q, R, Rd) of the Riccati equation actually solved.

    For games E/Rd are arrays, for LQR they are None.  A continuous problem with "dt"
    is discretized by ZOH and reported as time_of_solve = "discrete"."""
    A, B, Q, R = prob["A"], prob["B"], prob["Q"], prob["R"]
    game = prob["kind"] == "game"
    E = prob["E"] if game else None
    Rd = prob["Rd"] if game else None
    time = prob["time"]
    if "dt" in prob:
        Bt = np.hstack([B, E]) if game else B
        Ad, Btd = zoh(A, Bt, prob["dt"])
        m = B.shape[1]
        A, B = Ad, Btd[:, :m]
        E = Btd[:, m:] if game else None
        time = "discrete"
    return time, A, B, E, Q, R, Rd


def stacked(B, E, R, Rd):
    """Bt = [B E], Rt = blockdiag(R, -Rd) (LQR: B, R)."""
    if E is None:
        return B, R
    m, q = B.shape[1], E.shape[1]
    Rt = np.zeros((m + q, m + q))
    Rt[:m, :m] = R
    Rt[m:, m:] = -Rd
    return np.hstack([B, E]), sym(Rt)


def gains_from_P(time, A, B, E, R, Rd, P):
    """K (and Kd, or None) from P with the conventions of the module docstring."""
    m = B.shape[1]
    Bt, Rt = stacked(B, E, R, Rd)
    if time == "discrete":
        Kt = np.linalg.solve(Rt + Bt.T @ P @ Bt, Bt.T @ P @ A)
        K = Kt[:m]
        Kd = -Kt[m:] if E is not None else None
    else:
        K = np.linalg.solve(R, B.T @ P)
        Kd = np.linalg.solve(Rd, E.T @ P) if E is not None else None
    return K, Kd


def solve_scipy(time, A, B, E, Q, R, Rd):
    Bt, Rt = stacked(B, E, R, Rd)
    if time == "discrete":
        P = sla.solve_discrete_are(A, Bt, Q, Rt)
    else:
        P = sla.solve_continuous_are(A, Bt, Q, Rt)
    K, Kd = gains_from_P(time, A, B, E, R, Rd, P)
    return P, K, Kd


def solve_slycot(time, A, B, E, Q, R, Rd):
    """Independent solve with SLICOT SG02AD (through slycot) on the same stacked problem.

    General scaling of Q and R is switched on (SCAL='G'): python-control's control.dare /
    control.care call SLICOT without it, which loses up to ~5e-7 relative accuracy on the
    stiff rig problems (checked against a 60-digit Newton solution), while the scaled
    SG02AD agrees with the 60-digit solution to ~3e-11, like SciPy."""
    Bt, Rt = stacked(B, E, R, Rd)
    n, k = Bt.shape
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = slycot.sg02ad("D" if time == "discrete" else "C", "B", "N", "U", "Z", "G",
                            "S", "R", n, k, 0, A, np.eye(n), Bt, Q, Rt, np.zeros((n, k)))
    P = sym(np.asarray(out[1], dtype=float))
    K, Kd = gains_from_P(time, A, B, E, R, Rd, P)
    return P, K, Kd


def solve_control(time, A, B, E, Q, R, Rd):
    """python-control's own entry points (control.dare / control.care, stacked B and
    indefinite R).  Only reported, not required to agree (see solve_slycot)."""
    Bt, Rt = stacked(B, E, R, Rd)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if time == "discrete":
            P, _, _ = control.dare(A, Bt, Q, Rt)
        else:
            P, _, _ = control.care(A, Bt, Q, Rt)
    P = np.asarray(P, dtype=float)
    K, Kd = gains_from_P(time, A, B, E, R, Rd, P)
    return P, K, Kd


def max_rel_diff(game, a, b):
    """Largest relative difference over (P, K, Kd) of two solutions."""
    d = max(rel_diff(a[0], b[0]), rel_diff(a[1], b[1]))
    return max(d, rel_diff(a[2], b[2])) if game else d


def riccati_residual(time, A, B, E, Q, R, Rd, P):
    Bt, Rt = stacked(B, E, R, Rd)
    if time == "discrete":
        BtPA = Bt.T @ P @ A
        return Q + A.T @ P @ A - BtPA.T @ np.linalg.solve(Rt + Bt.T @ P @ Bt, BtPA) - P
    return A.T @ P + P @ A - P @ Bt @ np.linalg.solve(Rt, Bt.T @ P) + Q


def rel_diff(X, Y):
    nx = np.linalg.norm(X)
    d = np.linalg.norm(X - Y)
    return d / nx if nx > 0 else d


def is_stable(time, M):
    ev = np.linalg.eigvals(M)
    if time == "discrete":
        return float(np.max(np.abs(ev))) < 1.0
    return float(np.max(ev.real)) < 0.0


def is_pd(M):
    try:
        np.linalg.cholesky(sym(M))
        return True
    except np.linalg.LinAlgError:
        return False


def evaluate(prob, num_tol=None):
    """Solve prob and run every acceptance check.

    num_tol overrides the two purely numerical tolerances (SciPy/SLICOT agreement and
    the Riccati residual, both 1e-9 by default); find_s_min relaxes them.

    Returns (result, failures): result = dict(P=, K=, Kd=) from SciPy (None if SciPy
    failed), failures = list of human-readable reasons (empty means accepted)."""
    time, A, B, E, Q, R, Rd = solve_form(prob)
    game = E is not None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            P, K, Kd = solve_scipy(time, A, B, E, Q, R, Rd)
    except (np.linalg.LinAlgError, ValueError) as exc:
        return None, [f"scipy failed: {exc}"]
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(K))
            and (Kd is None or np.all(np.isfinite(Kd)))):
        return None, ["scipy returned non-finite values"]
    result = {"P": P, "K": K, "Kd": Kd}
    failures = []

    try:
        agree = max_rel_diff(game, (P, K, Kd), solve_slycot(time, A, B, E, Q, R, Rd))
        if not agree < (num_tol or AGREE_TOL):
            failures.append(f"scipy and slycot SG02AD disagree: rel diff {agree:.3g}")
    except Exception as exc:  # slycot raises several exception types
        failures.append(f"slycot SG02AD failed: {type(exc).__name__}: {exc}")

    nP = np.linalg.norm(P)
    res = np.linalg.norm(riccati_residual(time, A, B, E, Q, R, Rd, P)) / max(nP, 1e-300)
    if not res < (num_tol or RESID_TOL):
        failures.append(f"Riccati residual {res:.3g} relative to ||P||")
    if np.min(np.linalg.eigvalsh(sym(P))) < -PSD_TOL * nP:
        failures.append("P is not positive semidefinite")

    if not is_stable(time, A - B @ K):
        failures.append("A - BK is not " + ("Schur" if time == "discrete" else "Hurwitz"))
    if game and not is_stable(time, A - B @ K + E @ Kd):
        failures.append("A - BK + E Kd is not " + ("Schur" if time == "discrete" else "Hurwitz"))
    if time == "discrete":
        if not is_pd(R + B.T @ P @ B):
            failures.append("R + B'PB is not positive definite")
        if game:
            S = Rd - E.T @ P @ E
            if not is_pd(S):
                failures.append(
                    f"no saddle point: Rd - E'PE not positive definite "
                    f"(min eig {np.min(np.linalg.eigvalsh(sym(S))):.6g})")
    return result, failures


def admissible(prob, num_tol=None):
    _, failures = evaluate(prob, num_tol)
    return not failures


def find_s_min(prob, rel_tol=BISECT_TOL):
    """Smallest s such that the game with s*Rd is admissible (bisection in log s).

    Every check is applied, but the two numerical tolerances are BISECT_NUM_TOL instead
    of 1e-9, see the module docstring."""
    def ok(s):
        return admissible(with_rd_scaled(prob, s), BISECT_NUM_TOL)

    hi = 1.0
    if ok(hi):
        lo = 0.5
        while ok(lo):
            hi, lo = lo, lo / 2.0
            if lo < 2.0 ** -80:
                raise RuntimeError(f"{prob['name']}: admissible for every s tried")
    else:
        while not ok(hi):
            hi *= 2.0
            if hi > 2.0 ** 80:
                raise RuntimeError(f"{prob['name']}: not admissible for any s tried")
        lo = hi / 2.0
    while hi / lo - 1.0 > rel_tol:
        mid = math.sqrt(lo * hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


# ----------------------------------------------------------------------------------------
# Random problems
# ----------------------------------------------------------------------------------------
def random_orthogonal(rng, k):
    Qo, Ro = np.linalg.qr(rng.standard_normal((k, k)))
    return Qo * np.sign(np.diag(Ro))


def random_spd(rng, k, lo=0.3, hi=3.0):
    """SPD matrix with eigenvalues log-uniform in [lo, hi]."""
    U = random_orthogonal(rng, k)
    ev = np.exp(rng.uniform(math.log(lo), math.log(hi), k))
    return sym((U * ev) @ U.T)


def random_eigs(rng, n, time, flavor):
    """Real Jordan blocks: list of 1x1 / 2x2 blocks with a chosen spectrum.

    flavor "unstable": at least one unstable eigenvalue (pair);
    flavor "marginal": at least one eigenvalue (pair) within 1e-3 of the unit circle /
    imaginary axis (either side), plus possibly unstable ones."""
    def pick(category):
        # returns (real_part_or_radius, is_complex, angle_or_imag)
        if time == "discrete":
            r = {"stable": lambda: rng.uniform(0.2, 0.95),
                 "unstable": lambda: rng.uniform(1.02, 1.4),
                 "marginal": lambda: 1.0 + rng.uniform(-1e-3, 1e-3)}[category]()
            return r
        return {"stable": lambda: -rng.uniform(0.2, 3.0),
                "unstable": lambda: rng.uniform(0.05, 1.0),
                "marginal": lambda: rng.uniform(-1e-3, 1e-3)}[category]()

    blocks = []
    remaining = n
    first = True
    while remaining > 0:
        if first:
            category = flavor
            first = False
        else:
            category = rng.choice(["stable", "stable", "unstable", "marginal"])
        cplx = remaining >= 2 and rng.random() < 0.45
        v = pick(category)
        if time == "discrete":
            if cplx:
                th = rng.uniform(0.1, 2.8)
                a, b = v * math.cos(th), v * math.sin(th)
                blocks.append(np.array([[a, b], [-b, a]]))
            else:
                sign = -1.0 if rng.random() < 0.25 else 1.0
                blocks.append(np.array([[sign * v]]))
        else:
            if cplx:
                w = rng.uniform(0.3, 3.0)
                blocks.append(np.array([[v, w], [-w, v]]))
            else:
                blocks.append(np.array([[v]]))
        remaining -= blocks[-1].shape[0]
    return blocks


def random_A(rng, n, time, flavor):
    J = sla.block_diag(*random_eigs(rng, n, time, flavor))
    # V = U1 diag(s) U2 with s in [0.5, 2]: cond(V) <= 4, so the spectrum stays as chosen
    V = random_orthogonal(rng, n) @ np.diag(np.exp(rng.uniform(-0.69, 0.69, n))) \
        @ random_orthogonal(rng, n)
    return np.linalg.solve(V.T, (V @ J).T).T  # V J V^-1


def pbh_stabilizable(A, B, time, margin=1e-3):
    """PBH test on the (nearly) unstable modes, with a safety margin."""
    n = A.shape[0]
    scale = np.linalg.norm(np.hstack([A, B]), 2)
    for lam in np.linalg.eigvals(A):
        unstable = abs(lam) >= 0.99 if time == "discrete" else lam.real >= -0.01
        if unstable:
            M = np.hstack([A - lam * np.eye(n), B])
            if np.linalg.svd(M, compute_uv=False)[-1] < margin * scale:
                return False
    return True


def random_Q(rng, n, qtype):
    if qtype == "cc":  # C'C + small*I
        p = int(rng.integers(1, n + 1))
        C = rng.standard_normal((p, n))
        return sym(C.T @ C + rng.uniform(1e-3, 1e-2) * np.eye(n))
    return random_spd(rng, n, 0.1, 10.0)


def random_problem(rng, name, kind, time, n, m, q, e_eq_b, flavor, qtype, dt=None):
    """A random stabilizable LQR/game problem; for games Rd = f * s* * W (f in [1.5, 4])
    with W random SPD and s* the smallest admissible scale of W."""
    sys_time = time  # eigenvalues are placed for the model's own time base
    for _ in range(50):
        A = random_A(rng, n, sys_time, flavor)
        B = rng.standard_normal((n, m))
        if not pbh_stabilizable(A, B, sys_time):
            continue
        Q = random_Q(rng, n, qtype)
        R = random_spd(rng, m, 0.3, 3.0)
        if kind == "lqr":
            prob = make_problem(name, kind, time, A, B, Q, R, dt=dt)
            if admissible(prob):
                return prob
            continue
        E = B.copy() if e_eq_b else rng.uniform(0.3, 1.0) * rng.standard_normal((n, q))
        W = random_spd(rng, q, 0.3, 3.0)
        trial = make_problem(name, kind, time, A, B, Q, R, E=E, Rd=W, dt=dt)
        try:
            s_star = find_s_min(trial)
        except RuntimeError:
            continue
        f = rng.uniform(1.5, 4.0)
        prob = with_rd_scaled(trial, f * s_star)
        if admissible(prob):
            return prob
    raise RuntimeError(f"could not generate an acceptable problem for {name}")


# (n, m) for LQR, (n, m, q, E == B) for games
DLQR_SPECS = [(1, 1), (2, 1), (2, 2), (3, 1), (3, 2), (4, 2), (4, 3), (6, 2), (6, 4),
              (8, 3), (12, 1), (12, 4)]
CLQR_SPECS = [(1, 1), (2, 1), (3, 3), (4, 2), (4, 4), (6, 1), (6, 3), (8, 2), (8, 4),
              (12, 3)]
DGAME_SPECS = [(1, 1, 1, False), (2, 1, 1, True), (2, 1, 2, False), (3, 2, 1, False),
               (3, 1, 1, True), (4, 2, 2, False), (4, 1, 4, False), (4, 2, 2, True),
               (6, 2, 2, False), (6, 3, 4, False), (8, 4, 2, False), (8, 2, 1, False),
               (12, 4, 4, False), (12, 4, 4, True)]
CGAME_SPECS = [(1, 1, 1, False), (2, 1, 1, True), (2, 2, 1, False), (3, 1, 2, False),
               (4, 2, 4, False), (4, 2, 2, True), (6, 2, 2, False), (6, 4, 1, False),
               (8, 3, 2, False), (12, 2, 4, False), (12, 4, 4, True)]
# continuous models solved in discrete time after ZOH: (kind, n, m, q, E == B, dt)
ZOH_SPECS = [("lqr", 3, 1, 0, False, 0.05), ("lqr", 6, 2, 0, False, 0.01),
             ("game", 4, 2, 1, False, 0.02), ("game", 3, 1, 1, True, 0.1)]


def random_cases(seed):
    """All random problems, with their names; deterministic for a given seed."""
    specs = []
    for n, m in DLQR_SPECS:
        specs.append(("lqr", "discrete", n, m, 0, False, None))
    for n, m in CLQR_SPECS:
        specs.append(("lqr", "continuous", n, m, 0, False, None))
    for n, m, q, eb in DGAME_SPECS:
        specs.append(("game", "discrete", n, m, q, eb, None))
    for n, m, q, eb in CGAME_SPECS:
        specs.append(("game", "continuous", n, m, q, eb, None))
    for kind, n, m, q, eb, dt in ZOH_SPECS:
        specs.append((kind, "continuous", n, m, q, eb, dt))

    probs = []
    for idx, (kind, time, n, m, q, eb, dt) in enumerate(specs, start=1):
        rng = np.random.default_rng(np.random.SeedSequence([seed, idx]))
        flavor = "unstable" if idx % 2 else "marginal"
        qtype = "cc" if idx % 3 else "spd"
        prefix = ("d" if time == "discrete" else "c") + kind
        if dt is not None:
            prefix += f"_zoh_dt{dt:g}"
        name = f"{prefix}_n{n}_m{m}" + (f"_q{q}" if kind == "game" else "") \
            + ("_eb" if eb else "") + f"_{idx:02d}"
        sys.stderr.write(f"  generating {name}\n")
        probs.append(random_problem(rng, name, kind, time, n, m, q, eb, flavor, qtype, dt))
    return probs


# ----------------------------------------------------------------------------------------
# Rig problems
# ----------------------------------------------------------------------------------------
def rig_problem(axis, kind, dt, states=3):
    I = RIG_INERTIA[axis]
    if states == 3:
        A = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]
        B = [[1.0 / I], [0.0], [0.0]]
        Q = np.diag(RIG_Q3[axis])
    else:
        A = [[0.0, 0.0], [1.0, 0.0]]
        B = [[1.0 / I], [0.0]]
        Q = np.diag(RIG_Q3[axis][:2])
    tag = {"game": "game", "lqr": "lqr" if states == 3 else "lqr2"}[kind]
    name = f"rig_{axis}_{tag}_" + (f"dt{dt:g}" if dt is not None else "cont")
    if kind == "game":
        return make_problem(name, kind, "continuous", A, B, Q, [[RIG_R]],
                            E=B, Rd=[[RIG_RD]], dt=dt)
    return make_problem(name, kind, "continuous", A, B, Q, [[RIG_R]], dt=dt)


def rig_cases():
    """Rig cases to evaluate, in output order."""
    probs = []
    for axis in RIG_INERTIA:
        for dt in RIG_DTS:
            probs.append(rig_problem(axis, "game", dt))
            probs.append(rig_problem(axis, "lqr", dt))
        probs.append(rig_problem(axis, "lqr", RIG_LQR2_DT, states=2))
        probs.append(rig_problem(axis, "game", None))
    return probs


# ----------------------------------------------------------------------------------------
# Convention sanity check (E == B identity)
# ----------------------------------------------------------------------------------------
def check_e_equals_b_identity(prob, result):
    """For E == B the game is LQR with Reff = (R^-1 - Rd^-1)^-1:
    P_game = P_lqr(Reff), K = R^-1 Reff K_lqr(Reff), Kd = Rd^-1 Reff K_lqr(Reff)
    (scalar: K = (Reff/R) K_lqr).  Asserts it numerically."""
    time, A, B, E, Q, R, Rd = solve_form(prob)
    assert np.array_equal(E, B)
    Reff = sym(np.linalg.inv(np.linalg.inv(R) - np.linalg.inv(Rd)))
    P_l, K_l, _ = solve_scipy(time, A, B, None, Q, Reff, None)
    if B.shape[1] == 1:
        K_pred = (Reff[0, 0] / R[0, 0]) * K_l
        Kd_pred = (Reff[0, 0] / Rd[0, 0]) * K_l
    else:
        K_pred = np.linalg.solve(R, Reff @ K_l)
        Kd_pred = np.linalg.solve(Rd, Reff @ K_l)
    errs = (rel_diff(result["P"], P_l), rel_diff(result["K"], K_pred),
            rel_diff(result["Kd"], Kd_pred))
    assert max(errs) < 1e-8, f"E == B identity fails for {prob['name']}: {errs}"
    return max(errs)


# ----------------------------------------------------------------------------------------
# Output
# ----------------------------------------------------------------------------------------
def problem_fields(prob):
    out = {"name": prob["name"], "kind": prob["kind"], "time": prob["time"]}
    for key in ("A", "B", "Q", "R", "E", "Rd"):
        if key in prob:
            out[key] = prob[key]
    if "dt" in prob:
        out["dt"] = prob["dt"]
    return out


def source_of(prob):
    solver = "scipy.linalg.solve_continuous_are"
    if prob["time"] == "discrete" or "dt" in prob:
        solver = "scipy.linalg.solve_discrete_are"
    if "dt" in prob:
        solver = "scipy.linalg.expm (ZOH) + " + solver
    return f"{solver}; cross-checked with slycot sg02ad (SLICOT, scaled)"


def case_entry(prob, result):
    out = problem_fields(prob)
    out["P"] = result["P"]
    out["K"] = result["K"]
    if prob["kind"] == "game":
        out["Kd"] = result["Kd"]
    out["source"] = source_of(prob)
    return out


def to_jsonable(x):
    if isinstance(x, np.ndarray):
        x = x.tolist()
    if isinstance(x, dict):
        return {k: to_jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v) for v in x]
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if not math.isfinite(x):
            raise ValueError("non-finite number in output")
        return x
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def dumps(x, indent=0):
    """JSON text with one matrix row per line; floats via repr (exact round trip)."""
    pad = " " * indent
    if isinstance(x, dict):
        if not x:
            return "{}"
        items = [f'{pad}  {json.dumps(k)}: {dumps(v, indent + 2)}' for k, v in x.items()]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}"
    if isinstance(x, list):
        if all(not isinstance(v, (dict, list)) for v in x):
            return "[" + ", ".join(json.dumps(v, allow_nan=False) for v in x) + "]"
        rows = [f"{pad}  {dumps(v, indent + 2)}" for v in x]
        return "[\n" + ",\n".join(rows) + f"\n{pad}]"
    return json.dumps(x, allow_nan=False)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="output JSON path")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help="random seed")
    args = ap.parse_args(argv)
    log = sys.stderr.write

    # --- a) random problems
    log("random problems:\n")
    random_probs = random_cases(args.seed)
    cases = []
    identity_checked = []
    control_dev = []  # (name, rel diff) of python-control's own dare/care vs SciPy

    def note_control(prob, result):
        time, A, B, E, Q, R, Rd = solve_form(prob)
        try:
            d = max_rel_diff(E is not None, (result["P"], result["K"], result["Kd"]),
                             solve_control(time, A, B, E, Q, R, Rd))
        except Exception as exc:  # reported only
            d = float("inf")
            log(f"  python-control failed on {prob['name']}: {exc}\n")
        control_dev.append((prob["name"], d))

    for prob in random_probs:
        result, failures = evaluate(prob)
        assert not failures, (prob["name"], failures)
        note_control(prob, result)
        cases.append(case_entry(prob, result))
        # --- c) E == B identity (every E == B game; at least one discrete with m == 1)
        if prob["kind"] == "game" and np.array_equal(prob["E"], prob["B"]):
            err = check_e_equals_b_identity(prob, result)
            identity_checked.append(prob)
            log(f"  E == B identity holds for {prob['name']} (max rel err {err:.2e})\n")
    assert any(p["time"] == "discrete" and "dt" not in p and p["B"].shape[1] == 1
               for p in identity_checked), "no discrete m == 1 E == B case checked"

    # --- b) rig
    log("rig problems:\n")
    rig_dropped = []
    for prob in rig_cases():
        result, failures = evaluate(prob)
        if failures:
            rig_dropped.append({"name": prob["name"], "kind": prob["kind"],
                                "dt": prob.get("dt"), "reason": "; ".join(failures)})
            log(f"  DROPPED {prob['name']}: {'; '.join(failures)}\n")
            continue
        note_control(prob, result)
        cases.append(case_entry(prob, result))
        log(f"  kept {prob['name']}\n")

    # --- gamma cases
    log("gamma bisections:\n")
    gamma_probs = [rig_problem(axis, "game", dt)
                   for dt in (0.002, 0.004) for axis in RIG_INERTIA]
    gamma_probs.append(rig_problem("roll", "game", None))
    random_games = [p for p in random_probs if p["kind"] == "game"]
    gamma_probs += random_games[::2]
    gamma = []
    s_min_by_name = {}
    for prob in gamma_probs:
        s_min = find_s_min(prob)
        s_min_by_name[prob["name"]] = s_min
        entry = problem_fields(prob)
        entry["name"] = "gamma_" + prob["name"]
        entry["s_min"] = s_min
        gamma.append(entry)
        rd_min = s_min * prob["Rd"]
        _, below = evaluate(with_rd_scaled(prob, s_min * (1.0 - 2.0 * BISECT_TOL)),
                            BISECT_NUM_TOL)
        log(f"  {entry['name']}: s_min = {s_min!r}"
            + (f" (Rd_min = {float(rd_min[0, 0])!r})" if rd_min.size == 1 else "")
            + f"; just below: {'; '.join(below) or 'still admissible'}\n")

    roll = s_min_by_name["rig_roll_game_dt0.002"] * RIG_RD
    inside = 1.05 < roll <= RIG_RD
    log(f"rig roll, dt = 2 ms: smallest admissible Rd = s_min * {RIG_RD} = {roll!r} -> "
        f"{'lies' if inside else 'does NOT lie'} in (1.05, {RIG_RD}]\n")

    doc = {
        "generator": GENERATOR,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "control": control.__version__,
        "slycot": SLYCOT_VERSION,
        "seed": args.seed,
        "cases": cases,
        "gamma": gamma,
        "rig_dropped": rig_dropped,
    }
    bad = [(nm, d) for nm, d in control_dev if not d < AGREE_TOL]
    log(f"python-control control.dare/care vs SciPy: {len(control_dev) - len(bad)} of "
        f"{len(control_dev)} stored cases agree to {AGREE_TOL:g}; worst: "
        + ", ".join(f"{nm} {d:.2g}" for nm, d in sorted(bad, key=lambda t: -t[1])[:8]) + "\n")
    text = dumps(to_jsonable(doc)) + "\n"

    # round-trip check: the file must parse back to exactly the same numbers
    assert json.loads(text) == to_jsonable(doc)
    names = [c["name"] for c in cases] + [g["name"] for g in gamma]
    assert len(names) == len(set(names)), "duplicate case names"

    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    tmp = args.out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, args.out)
    n_by = {}
    for c in cases:
        key = c["name"].split("_")[0] if not c["name"].startswith("rig_") else "rig"
        if "dt" in c and not c["name"].startswith("rig_"):
            key += "+zoh"
        n_by[key] = n_by.get(key, 0) + 1
    log(f"wrote {args.out}: {len(cases)} cases {n_by}, {len(gamma)} gamma cases, "
        f"{len(rig_dropped)} rig cases dropped\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
