"""The identification: rotor lag, equation-error least squares, output-error refinement.

Model per axis a with rate w, angle x (docs/identification.md, the SIL's plant sil/plant.hpp):
    rotors:  Omega_i' = (s C_i - Omega_i) / tau          (C_i the loop's command, s the ESC gain)
    torque:  u = kappa k_a . Omega^2   (k_roll = b L [0, 1, 0, -1], k_pitch = b L [1, 0, -1, 0],
                                        k_yaw = d [1, -1, 1, -1]; b, d, L from the config)
    body:    I w'(t) = u(t - delta) + g(t) - c w(t)     (g: the gyroscopic and Euler terms from
                                                          the other axes' measured rates)
    angle:   x' = w + k(t)                               (k: the Euler kinematics' cross terms)
I and kappa only appear as kappa / I: a flight identifies one of the two given the other
(--solve inertia: kappa = 1, the configured b and d; --solve coefficients: I as configured).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import butter, filtfilt, lfilter

from lqdg_ident.flight import Flight, segments
from lqdg_ident.rig import AXES, Rig

ROTOR_SIGNS = {0: (0.0, 1.0, 0.0, -1.0), 1: (1.0, 0.0, -1.0, 0.0), 2: (1.0, -1.0, 1.0, -1.0)}
Z95 = 1.959963984540054


class IdentError(Exception):
    pass


def torque_gain(rig: Rig, axis: int) -> np.ndarray:
    k = rig.thrust_coeff * rig.arm_length if axis < 2 else rig.drag_coeff
    return k * np.array(ROTOR_SIGNS[axis])


def axis_rotors(axis: int) -> list[int]:
    return [i for i, s in enumerate(ROTOR_SIGNS[axis]) if s != 0.0]


# ---------------------------------------------------------------------------------------------
# Rotors


def rotor_sim_runs(f: Flight, rot: list[int], tau: float, s: float) -> np.ndarray:
    """rotor_sim over each gap-free run, started from the measured speed (or s C) there."""
    out = np.empty((len(f.t), len(rot)))
    for a, b in f.runs:
        om0 = f.omega[a, rot] if f.omega is not None else s * f.cmd[a, rot]
        out[a:b] = rotor_sim(f.cmd[a:b][:, rot], om0, tau, s, f.dt)
    return out


def rotor_sim(cmd: np.ndarray, omega0: np.ndarray, tau: float, s: float, dt: float) -> np.ndarray:
    """Omega at every step (exact for commands held over a step), from omega0 at step 0."""
    a = math.exp(-dt / tau)
    x = s * cmd
    # y[k] = a y[k-1] + (1 - a) x[k-1]  with y[0] = omega0
    zi = (a * omega0)[None, :]
    y = lfilter([1.0 - a], [1.0, -a], x[:-1], axis=0, zi=zi)[0]
    return np.vstack([omega0[None, :], y])


def mean_square(omega: np.ndarray, cmd: np.ndarray, tau: float, s: float, dt: float) -> np.ndarray:
    """Mean of Omega^2 over each step [k, k+1) for the exponential approach to s C_k."""
    r = dt / tau
    m1 = -math.expm1(-r) / r
    m2 = -math.expm1(-2.0 * r) / (2.0 * r)
    c = s * cmd
    e = omega - c
    return c * c + 2.0 * c * e * m1 + e * e * m2


@dataclasses.dataclass
class RotorFit:
    measured: bool
    tau: list[float]  # per axis (the axis' rotors)
    tau_ci: list[float]  # 95 % half-widths
    s: float  # ESC gain: speed reached / speed commanded
    s_ci: float
    rms: float  # rad/s
    omega: np.ndarray  # the fitted rotor speeds at every step


def fit_rotors(f: Flight, rig: Rig) -> RotorFit:
    """tau per axis and the common ESC gain s from the rotor speeds (output error)."""
    if f.omega is None:
        omega = rotor_sim_runs(f, [0, 1, 2, 3], rig.rotor_tau_s, 1.0)
        nan = float("nan")
        return RotorFit(False, [rig.rotor_tau_s] * 3, [nan] * 3, 1.0, nan, nan, omega)
    idx = np.flatnonzero(f.omega_new)
    if np.ptp(f.cmd[:, 0]) < 1.0:
        raise IdentError("the rotor commands hardly move (< 1 rad/s): the flight has no "
                         "excitation (fly sil/scenarios/ident-chirp.toml)")

    def resid(x, rotors):
        tau, s = x
        sim = rotor_sim_runs(f, rotors, tau, s)
        return (sim[idx] - f.omega[idx][:, rotors]).ravel()

    taus, cis = [], []
    s_all = []
    for axis in range(3):
        rot = axis_rotors(axis)
        r = least_squares(resid, [rig.rotor_tau_s, 1.0], args=(rot,), x_scale=[0.01, 0.01],
                          bounds=([1e-4, 0.3], [1.0, 3.0]), method="trf")
        ci = intervals(r.jac, r.fun, 2)
        taus.append(float(r.x[0]))
        cis.append(float(ci[0]))
        s_all.append((float(r.x[1]), float(ci[1])))
    allr = [0, 1, 2, 3]
    r = least_squares(resid, [float(np.mean(taus)), s_all[2][0]], args=(allr,),
                      x_scale=[0.01, 0.01], bounds=([1e-4, 0.3], [1.0, 3.0]), method="trf")
    ci = intervals(r.jac, r.fun, 2)
    omega = rotor_sim_runs(f, allr, float(r.x[0]), float(r.x[1]))
    if idx.size == len(f.t):
        omega = f.omega.copy()  # measured at every step: use the measurement itself
    return RotorFit(True, taus, cis, float(r.x[1]), float(ci[1]),
                    float(np.sqrt(np.mean(r.fun ** 2))), omega)


def intervals(jac, fun, n_par: int) -> np.ndarray:
    """95 % half-widths from the Jacobian and the residual variance, inflated for residuals
    correlated in time (AR(1): variance x (1 + rho) / (1 - rho))."""
    j = np.asarray(jac)
    dof = max(len(fun) - n_par, 1)
    s2 = float(fun @ fun) / dof
    rho = 0.0
    if len(fun) > 2 and np.std(fun) > 0:
        rho = float(np.clip(np.corrcoef(fun[:-1], fun[1:])[0, 1], 0.0, 0.999))
    try:
        cov = np.linalg.inv(j.T @ j) * s2 * (1.0 + rho) / (1.0 - rho)
    except np.linalg.LinAlgError:
        return np.full(n_par, np.inf)
    return Z95 * np.sqrt(np.clip(np.diag(cov), 0.0, None))


# ---------------------------------------------------------------------------------------------
# The body: per-axis inputs


def kinematic_terms(f: Flight) -> np.ndarray:
    """Euler rate minus body rate, per axis, from the measured angles and rates (N, 3)."""
    phi, theta = f.angle[:, 0], f.angle[:, 1]
    p, q, r = f.rate.T
    ct = np.cos(theta)
    ct = np.copysign(np.maximum(np.abs(ct), 1e-3), ct)
    a = q * np.sin(phi) + r * np.cos(phi)
    return np.stack([a * np.tan(theta), q * np.cos(phi) - r * np.sin(phi) - q, a / ct - r], 1)


def coupling(f: Flight, rig: Rig, inertia: list[float], omega: np.ndarray) -> np.ndarray:
    """The gyroscopic and Euler torques on each axis from the measured rates (N, 3), N m."""
    p, q, r = f.rate.T
    h = rig.i_rotor * (-omega[:, 0] + omega[:, 1] - omega[:, 2] + omega[:, 3])
    ix, iy, iz = inertia
    return np.stack([(iy - iz) * q * r - q * h, (iz - ix) * p * r + p * h, (ix - iy) * p * q], 1)


@dataclasses.dataclass
class AxisData:
    axis: int
    torque: np.ndarray  # mean torque over each step with the measured/fitted rotor speeds
    g: np.ndarray  # coupling torque
    kin: np.ndarray


def shifted(x: np.ndarray, samples: float) -> np.ndarray:
    """x delayed by `samples` (fractional; the first value held before the start)."""
    n = np.arange(len(x), dtype=float)
    return np.interp(n - samples, n, x)


def shifted_runs(f: Flight, x: np.ndarray, samples: float) -> np.ndarray:
    out = np.empty_like(x)
    for a, b in f.runs:
        out[a:b] = shifted(x[a:b], samples)
    return out


# ---------------------------------------------------------------------------------------------
# Equation error


@dataclasses.dataclass
class LsFit:
    inertia: float  # effective: I / kappa
    friction: float
    delay_s: float
    rel_se: float  # relative standard error of 1/I
    rms: float


def equation_error(f: Flight, torque: np.ndarray, g: np.ndarray, axis: int,
                   cutoff_hz: float) -> LsFit:
    """Least squares on I (w[k+1] - w[k]) / dt = u_k(t - delta) + g_k - c w_k, both sides
    through the same zero-phase low-pass; delta on a grid of quarter steps."""
    b, a = butter(4, min(cutoff_hz, 0.4 / f.dt), fs=1.0 / f.dt)
    edge = int(0.25 / f.dt)  # the filter's start and end transients, cut off each run
    runs = [(r0, r1) for r0, r1 in f.runs if r1 - r0 > 4 * edge + 2]
    if not runs:
        raise IdentError(f"{AXES[axis]}: no gap-free stretch of the flight is longer than "
                         f"{4 * edge * f.dt:g} s")

    def lowpassed(x: np.ndarray) -> np.ndarray:
        return np.concatenate([filtfilt(b, a, x[r0:r1])[edge:-edge] for r0, r1 in runs])

    w = f.rate[:, axis]
    dw = np.r_[np.diff(w) / f.dt, 0.0]  # (w[k+1] - w[k]) / dt; the last of a run is dropped
    wm = np.r_[0.5 * (w[1:] + w[:-1]), w[-1]]
    runs = [(r0, r1 - 1) for r0, r1 in runs]
    y = lowpassed(dw)
    wf = lowpassed(wm)
    gf = lowpassed(g)
    sl = slice(None)
    best = None
    for q4 in range(0, 25):
        d = 0.25 * q4
        uf = lowpassed(shifted_runs(f, torque, d))
        X = np.stack([uf + gf, wf], 1)[sl]
        th, res, rank, _ = np.linalg.lstsq(X, y[sl], rcond=None)
        if rank < 2 or not th[0] > 0:
            continue
        rss = float(res[0]) if res.size else float(np.sum((X @ th - y[sl]) ** 2))
        if best is None or rss < best[0]:
            best = (rss, d, th, X)
    if best is None:
        raise IdentError(f"{AXES[axis]}: the least squares have no positive inertia: the torque "
                         "and the rate do not move together (no excitation on this axis?)")
    rss, d, th, X = best
    n = X.shape[0]
    cov = rss / (n - 2) * np.linalg.inv(X.T @ X)
    return LsFit(inertia=1.0 / th[0], friction=-th[1] / th[0], delay_s=d * f.dt,
                 rel_se=float(math.sqrt(cov[0, 0]) / th[0]), rms=math.sqrt(rss / n))


# ---------------------------------------------------------------------------------------------
# Output error


@dataclasses.dataclass
class AxisModel:
    inertia: float  # effective I / kappa
    friction: float
    tau: float
    delay_s: float


def simulate(f: Flight, rig: Rig, axis: int, m: AxisModel, s: float, g: np.ndarray,
             kin: np.ndarray, seg: int, Wm: np.ndarray, Xm: np.ndarray, sw: float, sx: float):
    """Rate and angle predicted over segments of `seg` steps (multiple shooting); (rate, angle)
    of shape (segments, seg). Each segment's initial rate and angle are the ones that fit its
    measurement best (they enter linearly: solved in closed form, variable projection, so the
    nonlinear fit sees only the physical parameters)."""
    rot = axis_rotors(axis)
    cmd = f.cmd[:, rot]
    omega = rotor_sim_runs(f, rot, m.tau, s)
    u = mean_square(omega, cmd, m.tau, s, f.dt) @ torque_gain(rig, axis)[rot]
    u = shifted_runs(f, u, m.delay_s / f.dt) + g
    segs = segments(f.runs, seg)
    U = np.stack([u[a:b] for a, b in segs])
    K = np.stack([kin[a:b] for a, b in segs])
    dt = f.dt
    r = m.friction * dt / m.inertia
    e = math.exp(-r)
    gain = dt / m.inertia * (-math.expm1(-r) / r if abs(r) > 1e-12 else 1.0)
    # forced response from rest: w[j+1] = e w[j] + gain U[j], x[j+1] = x[j] + dt (w[j] + w[j+1])/2
    y = lfilter([gain], [1.0, -e], U[:, :-1], axis=1)
    Wf = np.hstack([np.zeros((len(segs), 1)), y])
    Xf = np.hstack([np.zeros((len(segs), 1)),
                    np.cumsum(0.5 * dt * (Wf[:, 1:] + Wf[:, :-1]) + dt * K[:, :-1], axis=1)])
    # free response to a unit initial rate; the initial angle adds a constant
    phw = e ** np.arange(seg, dtype=float)
    phx = np.r_[0.0, np.cumsum(0.5 * dt * (phw[1:] + phw[:-1]))]
    A = np.zeros((2 * seg, 2))
    A[:seg, 0] = phw / sw
    A[seg:, 0] = phx / sx
    A[seg:, 1] = 1.0 / sx
    target = np.hstack([(Wm - Wf) / sw, (Xm - Xf) / sx])
    coef = target @ np.linalg.pinv(A).T  # (segments, 2): initial rate, initial angle
    W = Wf + coef[:, :1] * phw
    X = Xf + coef[:, :1] * phx + coef[:, 1:]
    return W, X


@dataclasses.dataclass
class AxisFit:
    axis: int
    ls: LsFit
    model: AxisModel
    ci: AxisModel  # 95 % half-widths
    rotor_tau_ls: float
    sigma_rate: float
    sigma_angle: float
    fit_rate: float  # NRMSE fit % on the fitting flight
    fit_angle: float
    ok: bool
    note: str = ""


class Prepared:
    """Everything the output error needs of one flight, for every axis."""

    def __init__(self, f: Flight, rig: Rig, inertia: list[float], rotors: RotorFit,
                 segment_s: float, cutoff_hz: float):
        self.f = f
        self.seg = max(int(round(segment_s / f.dt)), 20)
        if len(segments(f.runs, self.seg)) < 2:
            raise IdentError(f"{f.name}: fewer than two gap-free segments of {segment_s:g} s")
        self.g = coupling(f, rig, inertia, rotors.omega)
        self.kin = kinematic_terms(f)
        self.sw = [1.0] * 3  # residual weights (set by output_error)
        self.sx = [1.0] * 3

    def run(self, rig: Rig, axis: int, m: AxisModel, s: float):
        Wm, Xm = self.measured(axis)
        return simulate(self.f, rig, axis, m, s, self.g[:, axis], self.kin[:, axis], self.seg,
                        Wm, Xm, self.sw[axis], self.sx[axis])

    def measured(self, axis: int):
        segs = segments(self.f.runs, self.seg)
        W = np.stack([self.f.rate[a:b, axis] for a, b in segs])
        X = np.stack([self.f.angle[a:b, axis] for a, b in segs])
        return W, X


def nrmse_fit(meas: np.ndarray, pred: np.ndarray) -> float:
    """100 (1 - |y - yhat| / |y - mean y|)."""
    y, p = meas.ravel(), pred.ravel()
    den = np.linalg.norm(y - y.mean())
    return float(100.0 * (1.0 - np.linalg.norm(y - p) / den)) if den > 0 else float("nan")


def output_error(prep: Prepared, rig: Rig, axis: int, start: AxisModel, s: float,
                 fit_tau: bool) -> tuple[AxisModel, AxisModel, float, float]:
    Wm, Xm = prep.measured(axis)
    # weights: the two channels' residual RMS at the start (rate and angle then count alike);
    # the angle's first, with the rate weighted by its measured spread
    prep.sw[axis] = float(np.std(Wm))
    prep.sx[axis] = float(np.std(Xm))
    W, X = prep.run(rig, axis, start, s)
    sw = max(float(np.sqrt(np.mean((W - Wm) ** 2))), 1e-12)
    sx = max(float(np.sqrt(np.mean((X - Xm) ** 2))), 1e-12)
    prep.sw[axis], prep.sx[axis] = sw, sx

    names = ["inertia", "friction", "tau"] if fit_tau else ["inertia", "friction", "delay_s"]

    def model(x):
        d = dataclasses.asdict(start)
        d.update(zip(names, x))
        return AxisModel(**d)

    def resid(x):
        W, X = prep.run(rig, axis, model(x), s)
        return np.concatenate([((W - Wm) / sw).ravel(), ((X - Xm) / sx).ravel()])

    x0 = [getattr(start, n) for n in names]
    scale = {"inertia": 0.001 * start.inertia, "friction": 1e-4, "tau": 1e-3, "delay_s": 1e-4}
    lo = {"inertia": 1e-6, "friction": -1.0, "tau": 1e-4, "delay_s": 0.0}
    hi = {"inertia": 100.0, "friction": 1.0, "tau": 1.0, "delay_s": 0.05}
    x0 = [min(max(v, lo[n] + 1e-9), hi[n] - 1e-9) for v, n in zip(x0, names)]
    r = least_squares(resid, x0, x_scale=[scale[n] for n in names],
                      bounds=([lo[n] for n in names], [hi[n] for n in names]),
                      diff_step=1e-4, method="trf", max_nfev=200)
    # the rate and angle residuals are correlated differently: the larger inflation of the two
    n = len(r.fun) // 2
    n_free = 2 * Wm.shape[0]  # the segments' initial states (projected out)
    ci_w = intervals(r.jac[:n], r.fun[:n], len(names) + n_free // 2)
    ci_x = intervals(r.jac[n:], r.fun[n:], len(names) + n_free // 2)
    ci_all = intervals(r.jac, r.fun, len(names) + n_free)
    ci = np.maximum(ci_all, np.minimum(ci_w, ci_x))
    cid = {k: float("nan") for k in ("inertia", "friction", "tau", "delay_s")}
    cid.update({k: float(v) for k, v in zip(names, ci)})
    return model(r.x), AxisModel(**cid), sw, sx


def identify(f: Flight, rig: Rig, axes: list[int], segment_s: float = 1.0,
             cutoff_hz: float = 10.0, max_ci_pct: float = 3.0, min_fit_pct: float = 50.0):
    """Identifies `axes`; an axis whose inertia's 95 % interval is wider than max_ci_pct of it,
    or whose model explains less than min_fit_pct of the measured rate, is returned as an
    IdentError (not excited enough: closed-loop noise alone gives an estimate, not a good one)."""
    rotors = fit_rotors(f, rig)
    s = rotors.s if rotors.measured else 1.0
    inertia = list(rig.inertia)
    torque = {}
    for axis in range(3):
        rot = axis_rotors(axis)
        tau = rotors.tau[axis]
        om = rotors.omega[:, rot]
        torque[axis] = mean_square(om, f.cmd[:, rot], tau, s, f.dt) @ torque_gain(rig, axis)[rot]
    # two passes: the coupling terms with the configured inertias, then with the estimates
    ls = {}
    for _ in range(2):
        g = coupling(f, rig, inertia, rotors.omega)
        for axis in range(3):
            try:
                ls[axis] = equation_error(f, torque[axis], g[:, axis], axis, cutoff_hz)
            except IdentError as e:
                ls[axis] = e
        inertia = [ls[a].inertia if isinstance(ls[a], LsFit) else rig.inertia[a] for a in range(3)]
    prep = Prepared(f, rig, inertia, rotors, segment_s, cutoff_hz)
    fits = []
    for axis in axes:
        e = ls[axis]
        if isinstance(e, IdentError):
            fits.append(e)
            continue
        if e.rel_se > 0.1:
            fits.append(IdentError(f"{AXES[axis]}: the least squares leave the inertia "
                                   f"{100 * e.rel_se:.0f} % uncertain (1 sigma): too little "
                                   "excitation on this axis (fly an excitation on it, "
                                   "sil/scenarios/ident-chirp.toml)"))
            continue
        start = AxisModel(e.inertia, e.friction, rotors.tau[axis], e.delay_s)
        if not rotors.measured:  # the loop's delay as the design model has it (config)
            start.delay_s = rig.sensor_latency_s + rig.period_s
        # Measured rotor speeds fix tau (the body response cannot tell the rotor lag from the
        # measurement delay: both delay the torque); without them the body response gives tau
        # with the delay held at the least squares' value.
        m, ci, sw, sx = output_error(prep, rig, axis, start, s, fit_tau=not rotors.measured)
        if rotors.measured:
            ci.tau = rotors.tau_ci[axis]
        W, X = prep.run(rig, axis, m, s)
        Wm, Xm = prep.measured(axis)
        fr = nrmse_fit(Wm, W)
        rel = 100.0 * ci.inertia / m.inertia
        if not (rel <= max_ci_pct and fr >= min_fit_pct):
            fits.append(IdentError(
                f"{AXES[axis]}: the 95 % interval of the inertia is +-{rel:.2g} % (at most "
                f"{max_ci_pct:g} % accepted, --max-ci) and the model explains {fr:.0f} % of the "
                f"measured rate (at least {min_fit_pct:g} %): too little excitation on this "
                "axis (fly an excitation on it, sil/scenarios/ident-chirp.toml)"))
            continue
        fits.append(AxisFit(axis=axis, ls=e, model=m, ci=ci, rotor_tau_ls=rotors.tau[axis],
                            sigma_rate=sw, sigma_angle=sx, fit_rate=fr,
                            fit_angle=nrmse_fit(Xm, X), ok=True))
    return rotors, fits, prep


def validate(f: Flight, rig: Rig, rotors_fit: RotorFit, fits: list, segment_s: float,
             cutoff_hz: float):
    """Fit % of rate and angle on another flight: identified model vs the config's."""
    s = rotors_fit.s if rotors_fit.measured else 1.0
    ident_inertia = list(rig.inertia)
    for a in fits:
        if isinstance(a, AxisFit):
            ident_inertia[a.axis] = a.model.inertia
    omega = rotor_sim_runs(f, [0, 1, 2, 3],
                           float(np.nanmean([a.model.tau for a in fits if isinstance(a, AxisFit)])),
                           s)
    r = RotorFit(False, [], [], s, float("nan"), float("nan"), omega)
    prep = Prepared(f, rig, ident_inertia, r, segment_s, cutoff_hz)
    prep_cfg = Prepared(f, rig, list(rig.inertia), r, segment_s, cutoff_hz)
    out = {}
    for a in fits:
        if not isinstance(a, AxisFit):
            continue
        for pr in (prep, prep_cfg):  # the fit's weights for the segments' initial states
            pr.sw[a.axis], pr.sx[a.axis] = a.sigma_rate, a.sigma_angle
        Wm, Xm = prep.measured(a.axis)
        W, X = prep.run(rig, a.axis, a.model, s)
        cfg = AxisModel(rig.inertia[a.axis], 0.0, rig.rotor_tau_s, a.model.delay_s)
        Wc, Xc = prep_cfg.run(rig, a.axis, cfg, 1.0)
        out[a.axis] = {"fit_rate": nrmse_fit(Wm, W), "fit_angle": nrmse_fit(Xm, X),
                       "config_fit_rate": nrmse_fit(Wm, Wc), "config_fit_angle": nrmse_fit(Xm, Xc),
                       "series": (prep.f.t, prep.seg, Wm, W, Xm, X, Wc, Xc)}
    return out
