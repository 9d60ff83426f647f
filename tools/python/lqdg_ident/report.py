"""lqdg-ident's outputs: the config patch (tomlkit), the merged config, the markdown report and
its fit plots (matplotlib, Agg: no display needed), the JSON summary."""
from __future__ import annotations

import math
import pathlib

import numpy as np

from lqdg_ident.fit import AxisFit
from lqdg_ident.rig import AXES, INERTIA_KEYS, Rig, Weights

WEIGHTS_WHY = ("the weights are in torque units and the design (double integrator or delay "
               "aware) depends on an axis' inertia I only through r I^2 and rd I^2, so "
               "scaling r and rd by (I_config / I_identified)^2 keeps the designed closed loop "
               "(the same poles; gains on rate, angle and integral x I_identified / I_config) "
               "and the game's margin rd / rd_min (docs/identification.md, \"Redesign\")")


def sig(x: float, n: int = 5) -> float:
    """x rounded to n significant digits (what the patch writes)."""
    if x == 0 or not math.isfinite(x):
        return x
    return float(f"{x:.{n}g}")


class Result:
    """The identified values, in config terms."""

    def __init__(self, rig: Rig, rotors, fits: list, solve: str, flight_name: str):
        self.rig, self.rotors, self.solve, self.flight = rig, rotors, solve, flight_name
        self.axes = [a for a in fits if isinstance(a, AxisFit)]
        self.failed = [a for a in fits if not isinstance(a, AxisFit)]
        self.rows = []
        for a in self.axes:
            i_cfg = rig.inertia[a.axis]
            ie, ie_ci = a.model.inertia, a.ci.inertia
            kappa = i_cfg / ie if solve == "coefficients" else 1.0
            row = {"axis": AXES[a.axis],
                   "inertia_config": i_cfg,
                   "inertia": ie if solve == "inertia" else i_cfg,
                   "inertia_ci": ie_ci if solve == "inertia" else 0.0,
                   "coeff_scale": kappa,
                   "coeff_scale_ci": kappa * ie_ci / ie if solve == "coefficients" else 0.0,
                   "friction": a.model.friction * kappa, "friction_ci": a.ci.friction * kappa,
                   "rotor_tau_s": a.model.tau, "rotor_tau_ci": a.ci.tau,
                   "delay_s": a.model.delay_s, "delay_ci": a.ci.delay_s,
                   "ls_inertia": a.ls.inertia, "ls_friction": a.ls.friction,
                   "ls_delay_s": a.ls.delay_s,
                   "fit_rate_pct": a.fit_rate, "fit_angle_pct": a.fit_angle}
            self.rows.append(row)

    def patch_values(self, warnings: list[str]) -> dict[str, dict[str, float]]:
        """table -> key -> value: only what was identified."""
        out: dict[str, dict[str, float]] = {}
        if self.solve == "inertia":
            for r in self.rows:
                out.setdefault("rig", {})[INERTIA_KEYS[AXES.index(r["axis"])]] = sig(r["inertia"])
        else:
            rp = [r for r in self.rows if r["axis"] != "yaw"]
            if rp:
                w = np.array([1.0 / max(r["coeff_scale_ci"], 1e-12) ** 2 for r in rp])
                k = float(np.sum(w * [r["coeff_scale"] for r in rp]) / np.sum(w))
                out.setdefault("rig", {})["thrust_coeff"] = sig(self.rig.thrust_coeff * k)
            for r in self.rows:
                if r["axis"] == "yaw":
                    out.setdefault("rig", {})["drag_coeff"] = sig(self.rig.drag_coeff *
                                                                  r["coeff_scale"])
        taus = [(r["rotor_tau_s"], r["rotor_tau_ci"]) for r in self.rows]
        if taus:
            w = np.array([1.0 / max(c, 1e-12) ** 2 if math.isfinite(c) else 1.0 for _, c in taus])
            tau = float(np.sum(w * [t for t, _ in taus]) / np.sum(w))
            if 0.0 < tau <= 0.5:
                out.setdefault("design", {})["rotor_tau_s"] = sig(tau, 4)
            else:
                warnings.append(f"design.rotor_tau_s {tau:.4g} s is outside the config's (0, 0.5] "
                                "s: not written")
        if self.rotors.measured:
            fs = self.rig.full_scale_rpm * self.rotors.s
            out.setdefault("esc", {})["full_scale_rpm"] = sig(fs, 6)
        return out

    def friction_comment(self) -> list[str]:
        return [f"{r['axis']}: viscous friction {sig(r['friction'], 3)} +- "
                f"{sig(r['friction_ci'], 2)} N m s/rad" for r in self.rows]


def scale_weights(res: Result, values: dict, weights: dict[str, Weights]) -> dict:
    """axis -> the config's weights in torque units scaled by (I_config / I_identified)^2,
    with I_identified as written in the patch (so the designed loop is the config's exactly).
    Only the axes whose inertia was identified (--solve inertia): with --solve coefficients
    the inertias are the config's and the identified coefficients correct the torque itself."""
    out = {}
    for r in res.rows:
        key = INERTIA_KEYS[AXES.index(r["axis"])]
        i_id = values.get("rig", {}).get(key) if res.solve == "inertia" else None
        if i_id is None:
            continue
        i_cfg = res.rig.inertia[AXES.index(r["axis"])]
        f = (i_cfg / i_id) ** 2
        w = weights[r["axis"]]
        out[r["axis"]] = {"inertia_config": i_cfg, "inertia": i_id, "factor": f,
                          "game_r": [w.game_r, sig(w.game_r * f, 6)],
                          "game_rd": [w.game_rd, sig(w.game_rd * f, 6)],
                          "lqr_r": [w.lqr_r, sig(w.lqr_r * f, 6)]}
    return out


def weight_items(scaled: dict):
    """(axis, table path, key, old, new) for every scaled weight."""
    for ax, d in scaled.items():
        yield ax, ("design", "game", ax), "r", *d["game_r"]
        yield ax, ("design", "game", ax), "rd", *d["game_rd"]
        yield ax, ("design", "lqr", ax), "r", *d["lqr_r"]


def write_patch(path: str, res: Result, values: dict, source: str,
                scaled: dict | None = None) -> None:
    import tomlkit

    doc = tomlkit.document()
    doc.add(tomlkit.comment(f"lqdg-ident: the identified keys of {res.rig.path} from {source}"))
    doc.add(tomlkit.comment("(95 % intervals in the comments; docs/identification.md). Merge "
                            "into the rig config, or use --merged-config."))
    doc.add(tomlkit.comment("Not config keys (for the SIL's [plant].viscous_nm_s):"))
    for line in res.friction_comment():
        doc.add(tomlkit.comment("  " + line))
    ci = {("rig", INERTIA_KEYS[AXES.index(r["axis"])]): r["inertia_ci"] for r in res.rows}
    for table, kv in values.items():
        t = tomlkit.table()
        for k, v in kv.items():
            t.add(k, v)
            c = ci.get((table, k))
            if c:
                t[k].comment(f"+- {sig(c, 2)} (95 %)")
        doc.add(table, t)
    if scaled:
        # the weights scaled to keep the designed closed loop (--weights scale)
        if "design" not in doc:
            doc.add("design", tomlkit.table())
        for kind in ("game", "lqr"):
            sup = tomlkit.table(is_super_table=True)
            for ax, d in scaled.items():
                t = tomlkit.table()
                if kind == "game":
                    t.add(tomlkit.comment(f"{ax}: r and rd x ({sig(d['inertia_config'])} / "
                                          f"{sig(d['inertia'])})^2 = {d['factor']:.5g} (were "
                                          f"{d['game_r'][0]:g} and {d['game_rd'][0]:g}): keeps "
                                          "the designed closed loop."))
                    if ax == next(iter(scaled)):
                        for line in _wrap("Why: " + WEIGHTS_WHY + ". lqdg-ident --weights keep "
                                          "leaves the weights as they are."):
                            t.add(tomlkit.comment(line))
                    t.add("r", d["game_r"][1])
                    t.add("rd", d["game_rd"][1])
                else:
                    t.add(tomlkit.comment(f"{ax}: the LQR baseline's r x {d['factor']:.5g} "
                                          f"(was {d['lqr_r'][0]:g}), the same rule"))
                    t.add("r", d["lqr_r"][1])
                sup.add(ax, t)
            doc["design"].add(kind, sup)
    pathlib.Path(path).write_text(tomlkit.dumps(doc), encoding="utf-8")


def _wrap(text: str, width: int = 94) -> list[str]:
    import textwrap

    return textwrap.wrap(text, width)


def write_merged(path: str, res: Result, values: dict, scaled: dict | None = None) -> None:
    """The whole config with the identified keys replaced (its comments kept), and the weights
    scaled if `scaled` (their comment then says by how much)."""
    import tomlkit

    doc = tomlkit.parse(pathlib.Path(res.rig.path).read_text(encoding="utf-8"))
    for table, kv in values.items():
        for k, v in kv.items():
            doc[table][k] = v
    for ax, tpath, k, old, new in weight_items(scaled or {}):
        t = doc
        for name in tpath:
            t = t[name]
        was = t[k].trivia.comment.lstrip("#").strip()
        item = tomlkit.item(new)
        d = scaled[ax]
        item.comment((was + "; " if was else "") +
                     f"lqdg-ident: {old:g} x ({sig(d['inertia_config'])} / {sig(d['inertia'])})^2,"
                     " keeps the designed loop")
        t[k] = item
    pathlib.Path(path).write_text(tomlkit.dumps(doc), encoding="utf-8")


def to_json(res: Result, values: dict, validation: dict | None,
            scaled: dict | None = None, weights_mode: str = "scale") -> dict:
    out = {"flight": res.flight, "config": res.rig.path, "solve": res.solve,
           "rotors": {"measured": res.rotors.measured, "esc_gain": res.rotors.s,
                      "esc_gain_ci": res.rotors.s_ci,
                      "tau_per_axis": dict(zip(AXES, res.rotors.tau)),
                      "rms_rad_s": res.rotors.rms},
           "axes": res.rows, "not_identified": [str(e) for e in res.failed], "patch": values,
           "weights": {"mode": weights_mode, "scaled": scaled or {}}}
    if validation is not None:
        out["validation"] = {k: v for k, v in validation.items() if k != "per_axis"}
        out["validation"]["axes"] = {AXES[a]: {k: x for k, x in d.items() if k != "series"}
                                     for a, d in validation["per_axis"].items()}
    return json_safe(out)


def json_safe(x):
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (np.floating, np.integer)):
        return json_safe(x.item())
    return x


def plot_fit(path: pathlib.Path, title: str, T: np.ndarray, per_axis: dict) -> None:
    """per_axis: axis -> (seg, Wm, W, Xm, X, Wc | None, Xc | None), rows of segments; T the
    segments' times (same shape). Segments are drawn apart (a gap between them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = sorted(per_axis)
    fig, ax = plt.subplots(len(axes), 2, figsize=(13, 2.6 * len(axes) + 0.6), squeeze=False,
                           sharex=True)
    for row, a in enumerate(axes):
        seg, Wm, W, Xm, X, Wc, Xc = per_axis[a]

        def flat(M):
            return np.hstack([M, np.full((M.shape[0], 1), np.nan)]).ravel()

        tt = flat(T)
        for col, (m, p, c, unit, scale) in enumerate(((Wm, W, Wc, "deg/s", 57.29577951308232),
                                                       (Xm, X, Xc, "deg", 57.29577951308232))):
            h = ax[row][col]
            h.plot(tt, flat(m) * scale, lw=0.6, color="0.5", label="measured")
            if c is not None:
                h.plot(tt, flat(c) * scale, lw=0.6, color="tab:red", alpha=0.7,
                       label="predicted, config")
            h.plot(tt, flat(p) * scale, lw=0.7, color="tab:blue", label="predicted, identified")
            h.set_ylabel(f"{AXES[a]} {'rate' if col == 0 else 'angle'} ({unit})")
            h.grid(alpha=0.3)
            if row == 0 and col == 0:
                h.legend(loc="upper right", fontsize=8)
    for h in ax[-1]:
        h.set_xlabel("t (s)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def markdown(res: Result, values: dict, validation: dict | None, plots: list[str],
             warnings: list[str], command: str, scaled: dict | None = None,
             weights_mode: str = "scale") -> str:
    L = ["# Rig identification", "",
         f"Flight: `{res.flight}`; config: `{res.rig.path}`; solved for: "
         f"{'the inertias (thrust/drag coefficients as configured)' if res.solve == 'inertia' else 'the thrust/drag coefficient scale (inertias as configured)'}.",
         "", f"Command: `{command}`", "",
         "Method: rotor lag and ESC gain from the rotor speeds (output error); per axis, least "
         "squares on the rigid-body equation with the rotor speeds (equation error), then "
         "output error on the measured rate and angle over 1 s segments "
         "(scipy.optimize.least_squares). Intervals: 95 %, from the Jacobian and the residual "
         "variance, widened for residuals correlated in time (docs/identification.md).", "",
         "## Identified", "",
         "| axis | inertia config (kg m²) | inertia | ±95 % | coeff. scale | ±95 % | viscous friction (N m s/rad) | ±95 % | rotor τ (s) | ±95 % | delay (s) | fit rate / angle (%) |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res.rows:
        L.append(f"| {r['axis']} | {r['inertia_config']:.5g} | {r['inertia']:.5g} | "
                 f"{r['inertia_ci']:.2g} | {r['coeff_scale']:.4f} | {r['coeff_scale_ci']:.2g} | "
                 f"{r['friction']:.3g} | {r['friction_ci']:.2g} | {r['rotor_tau_s']:.4g} | "
                 f"{r['rotor_tau_ci']:.2g} | {r['delay_s']:.4f} | "
                 f"{r['fit_rate_pct']:.1f} / {r['fit_angle_pct']:.1f} |")
    L += ["", "Least squares (the output error's start): " + "; ".join(
        f"{r['axis']} I/κ {r['ls_inertia']:.5g}, friction {r['ls_friction']:.3g}, delay "
        f"{r['ls_delay_s']:.4f} s" for r in res.rows), ""]
    ro = res.rotors
    if ro.measured:
        L += [f"Rotors: ESC gain (speed reached / commanded) {ro.s:.5f} ± {ro.s_ci:.2g}, so "
              f"esc.full_scale_rpm {res.rig.full_scale_rpm:g} → {res.rig.full_scale_rpm * ro.s:.6g}; "
              "τ from each axis' rotors " + ", ".join(
                  f"{AXES[i]} {t:.5g} s" for i, t in enumerate(ro.tau)) +
              f"; residual {ro.rms:.3g} rad/s RMS.", ""]
    else:
        L += ["Rotors: no rotor speeds in the flight; the rotor time constant comes from the "
              "body response, with the loop's delay held at design.sensor_latency_s + "
              "loop.period_s.", ""]
    for e in res.failed:
        L.append(f"- not identified: {e}")
    for w in warnings:
        L.append(f"- warning: {w}")
    L += ["", "## Config patch", "", "```toml"]
    for table, kv in values.items():
        L.append(f"[{table}]")
        L += [f"{k} = {v!r}" for k, v in kv.items()]
    for ax, tpath, k, old, new in weight_items(scaled or {}):
        L.append(f"{'.'.join(tpath)}.{k} = {new!r}  # was {old!r}")
    L += ["```", ""]
    if scaled:
        L += ["Design weights (`--weights scale`, the default): " + WEIGHTS_WHY + ". " +
              "; ".join(f"{ax} x {d['factor']:.5g}" for ax, d in scaled.items()) + ".", ""]
    elif weights_mode == "keep":
        L += ["Design weights: kept as configured (`--weights keep`); the identified "
              "inertias then change the designed closed loop.", ""]
    if validation is not None:
        L += ["## Validation on a second flight", "",
              f"Flight: `{validation['flight']}` (not used for the fit). Fit % = 100 (1 − "
              "‖y − ŷ‖ / ‖y − mean y‖) of the predicted rate and angle over the same segments.",
              "",
              "| axis | rate, identified | rate, config | angle, identified | angle, config |",
              "|---|---|---|---|---|"]
        for a, d in sorted(validation["per_axis"].items()):
            L.append(f"| {AXES[a]} | {d['fit_rate']:.1f} | {d['config_fit_rate']:.1f} | "
                     f"{d['fit_angle']:.1f} | {d['config_fit_angle']:.1f} |")
        L.append("")
        L.append(f"Smallest identified fit: {validation['min_fit']:.1f} % (required: "
                 f"{validation['min_required']:g} %): **{'pass' if validation['ok'] else 'FAIL'}**.")
        L.append("")
    L += ["## Plots", ""] + [f"![{p}]({p})" for p in plots] + [""]
    return "\n".join(L)
