"""lqdg-ident: the command line."""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import shlex
import sys
import time

EXIT_OK, EXIT_INPUT, EXIT_USAGE, EXIT_VALIDATION = 0, 1, 2, 3
REPO_CONFIG = pathlib.Path(__file__).resolve().parents[3] / "config" / "rig.toml"


def default_config() -> str | None:
    """The rig config the programs use when none is given: this source tree's (when run from
    it), a checkout's in the current directory, else the installed /etc/lqdg/rig.toml."""
    for c in (REPO_CONFIG, pathlib.Path("config") / "rig.toml", pathlib.Path("/etc/lqdg/rig.toml")):
        if c.is_file():
            return str(c)
    return None

DESCRIPTION = """\
Identify the rig's parameters from a recorded flight: per axis the inertia (or the scale of
the thrust/drag coefficients), the viscous bearing friction, the rotor time constant and the
loop's measurement delay, with 95 % confidence intervals; the ESC full scale from the rotor
speeds. Method: equation-error least squares on the rigid-body equations with the rotor
speeds, then output-error refinement on the measured rates and angles (Klein & Morelli,
Aircraft System Identification, AIAA 2006, ch. 5-6). docs/identification.md explains it.

FLIGHT is lqdg-sil's CSV (<out>/lqdg.csv) or an LCM log (recorded with lqdg-log record or
lcm-logger; read with the lqdg_log package, choose the flight with --flight). Fly an
excitation for it: lqdg-sil --scenario sil/scenarios/ident-chirp.toml (docs/identification.md
for a real rig).

examples:
  lqdg-sil --scenario sil/scenarios/ident-chirp.toml --out fit
  lqdg-sil --scenario sil/scenarios/ident-prbs.toml --out val
  lqdg-ident fit/lqdg.csv --validate val/lqdg.csv --report ident --write-config patch.toml
  (the patch scales the design weights to keep the designed closed loop; --weights keep
  leaves them as configured)

exit status:
  0  identified (and the validation flight, if given, fits at least --min-fit)
  1  an input cannot be used: unreadable or malformed flight, log or config, too short, no
     excitation on an axis asked for with --axes, no axis identifiable, an output that cannot
     be written
  2  bad usage (unknown option, a value out of its range)
  3  identified, but the validation flight fits below --min-fit: the model does not predict a
     flight it was not fitted on (outputs are still written)
"""


def axes_arg(s: str) -> list[int]:
    from lqdg_ident.rig import AXES

    out = []
    for a in s.split(","):
        if a not in AXES:
            raise argparse.ArgumentTypeError(f"{a!r}: expected a comma list of roll, pitch, yaw")
        if AXES.index(a) in out:
            raise argparse.ArgumentTypeError(f"{a!r} given twice")
        out.append(AXES.index(a))
    return sorted(out)


def ranged(lo: float, hi: float, unit: str):
    def parse(s: str) -> float:
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{s!r} is not a number") from None
        if not (math.isfinite(v) and lo <= v <= hi):
            raise argparse.ArgumentTypeError(f"{s} is outside [{lo:g}, {hi:g}] {unit}")
        return v
    return parse


def positive_int(s: str) -> int:
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r} is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{s} must be >= 1")
    return v


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lqdg-ident", description=DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("flight", metavar="FLIGHT", help="the flight to fit: lqdg-sil CSV or LCM log")
    p.add_argument("--validate", metavar="FLIGHT2",
                   help="a second flight, not used for the fit, to check the prediction on")
    p.add_argument("--config", default=None,
                   help="the rig config the flight was flown with (default: the source tree's "
                        "config/rig.toml, else ./config/rig.toml, else /etc/lqdg/rig.toml)")
    p.add_argument("--axes", type=axes_arg, default=None,
                   help="comma list of roll, pitch, yaw to identify (default: every axis the "
                        "flight excites; one asked for here and not excited is an error)")
    p.add_argument("--solve", choices=("inertia", "coefficients"), default="inertia",
                   help="the rigid-body equations only give coefficient scale / inertia: "
                        "'inertia' holds the thrust/drag coefficients at the config's (measured "
                        "on a thrust stand) and identifies the inertias; 'coefficients' holds "
                        "the inertias and identifies the scale of b (roll, pitch) and d (yaw). "
                        "Default: inertia")
    p.add_argument("--flight", dest="flight_index", type=positive_int, default=None,
                   help="LCM log: the flight to use, 1.. in log order (needed if it has several)")
    p.add_argument("--validate-flight", type=positive_int, default=None,
                   help="LCM log: the flight of FLIGHT2 to use")
    p.add_argument("--types", default=None,
                   help="LCM log: the generated Python types (default: build/{ci,dev,asan}/lcm/python)")
    p.add_argument("--segment-s", type=ranged(0.1, 10.0, "s"), default=1.0,
                   help="output error: the length of the simulated segments, in [0.1, 10] s "
                        "(default 1; each starts from the state that fits it best)")
    p.add_argument("--cutoff-hz", type=ranged(1.0, 100.0, "Hz"), default=10.0,
                   help="least squares: the zero-phase low-pass on both sides of the equation, "
                        "in [1, 100] Hz, at most 0.4 x the loop rate (default 10)")
    p.add_argument("--max-ci", type=ranged(0.01, 100.0, "%"), default=3.0,
                   help="an axis counts as identified only if its inertia's (or coefficient "
                        "scale's) 95 %% interval is at most this share of it, in [0.01, 100] %% "
                        "(default 3), and its model explains at least half of the measured rate")
    p.add_argument("--min-fit", type=ranged(0.0, 100.0, "%"), default=80.0,
                   help="validation: the smallest acceptable fit of rate and angle, in [0, 100] "
                        "%% (default 80)")
    p.add_argument("--write-config", metavar="PATCH.toml",
                   help="write the identified keys only (rig inertias or coefficients, "
                        "design.rotor_tau_s, esc.full_scale_rpm) as TOML, and the design "
                        "weights as --weights says")
    p.add_argument("--merged-config", metavar="RIG.toml",
                   help="write the whole --config with the identified keys replaced (comments "
                        "kept), the weights as --weights says")
    p.add_argument("--weights", choices=("scale", "keep"), default=None,
                   help="the design weights in torque units ([design.game.<axis>] r, rd and "
                        "[design.lqr.<axis>] r) in --write-config / --merged-config: 'scale' "
                        "multiplies them by (I_config / I_identified)^2 per axis, which keeps "
                        "the closed loop the config designed (the design depends on I only "
                        "through r I^2 and rd I^2) and the game's R_d margin; 'keep' leaves "
                        "them, so the same weights design a different loop on the identified "
                        "inertias. Default: scale")
    p.add_argument("--report", metavar="DIR",
                   help="write DIR/identification.md with the fit plots (PNG)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON ('-': stdout)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    return p


def main(argv: list[str] | None = None) -> int:
    a = parser().parse_args(argv)
    say = (lambda *m: None) if a.quiet else (lambda *m: print("lqdg-ident:", *m, file=sys.stderr))

    def fail(msg: str, code: int = EXIT_INPUT) -> int:
        print(f"lqdg-ident: {msg}", file=sys.stderr)
        return code

    if a.validate_flight is not None and a.validate is None:
        return fail("--validate-flight needs --validate", EXIT_USAGE)
    if a.weights is not None and not (a.write_config or a.merged_config):
        return fail("--weights applies to --write-config and --merged-config", EXIT_USAGE)
    weights_mode = a.weights or "scale"
    try:
        import numpy  # noqa: F401
        import scipy  # noqa: F401
    except ImportError as e:
        return fail(f"{e}: lqdg-ident needs the packages of tools/python/requirements.txt "
                    "(source tools/scripts/venv.sh; run it with .venv/bin/python)")
    from lqdg_ident import fit, report
    from lqdg_ident.flight import FlightError, read_flight
    from lqdg_ident.rig import AXES, ConfigError, load_rig, load_weights

    config = a.config or default_config()
    if config is None:
        return fail("no config: give --config (the rig config the flight was flown with)",
                    EXIT_USAGE)
    t0 = time.monotonic()
    try:
        rig = load_rig(config)
        weights = (load_weights(config) if weights_mode == "scale"
                   and (a.write_config or a.merged_config) else None)
        if a.cutoff_hz > 0.4 / rig.period_s:
            return fail(f"--cutoff-hz {a.cutoff_hz:g} is above 0.4 x the loop rate "
                        f"({0.4 / rig.period_s:g} Hz)", EXIT_USAGE)
        say(f"reading {a.flight}")
        f = read_flight(a.flight, a.flight_index, a.types)
        if abs(f.dt - rig.period_s) > 0.01 * rig.period_s:
            return fail(f"{a.flight}: the flight's step is {f.dt:g} s, the config's "
                        f"loop.period_s {rig.period_s:g} s: was it flown with {config}?")
        g = read_flight(a.validate, a.validate_flight, a.types) if a.validate else None
    except (FlightError, ConfigError) as e:
        return fail(str(e))
    for x in (f, g) if g is not None else (f,):
        say(f"{x.name}: {x.duration:.1f} s, {len(x.t)} steps"
            + (f" in {len(x.runs)} gap-free runs ({x.missing} steps missing)" if x.missing else "")
            + f"; rotor speeds {'measured' if x.omega is not None else 'not recorded'}")
    axes = a.axes or [0, 1, 2]
    try:
        rotors, fits, _ = fit.identify(f, rig, axes, a.segment_s, a.cutoff_hz, a.max_ci)
    except fit.IdentError as e:
        return fail(f"{a.flight}: {e}")
    res = report.Result(rig, rotors, fits, a.solve, f.name)
    for e in res.failed:
        say(f"not identified: {e}")
    if a.axes and res.failed:
        return fail("an axis asked for with --axes could not be identified (above)")
    if not res.axes:
        return fail(f"{a.flight}: no axis could be identified")
    for r in res.rows:
        say(f"{r['axis']}: inertia {r['inertia']:.5g} +- {r['inertia_ci']:.2g} kg m^2, "
            f"coeff scale {r['coeff_scale']:.4f}, friction {r['friction']:.3g} +- "
            f"{r['friction_ci']:.2g} N m s/rad, rotor tau {r['rotor_tau_s']:.4g} s, delay "
            f"{r['delay_s'] * 1e3:.2f} ms; fit rate {r['fit_rate_pct']:.1f} %, angle "
            f"{r['fit_angle_pct']:.1f} %")
    warnings: list[str] = []
    values = res.patch_values(warnings)
    for w in warnings:
        say("warning:", w)
    scaled = report.scale_weights(res, values, weights) if weights is not None else {}
    for ax, d in scaled.items():
        say(f"{ax}: weights r {d['game_r'][0]:g} -> {d['game_r'][1]:g}, rd {d['game_rd'][0]:g} "
            f"-> {d['game_rd'][1]:g} (x (I_config / I_identified)^2 = {d['factor']:.4g}: the "
            "designed loop kept; --weights keep leaves them)")
    validation = None
    code = EXIT_OK
    if g is not None:
        try:
            per = fit.validate(g, rig, rotors, fits, a.segment_s, a.cutoff_hz)
        except fit.IdentError as e:
            return fail(f"{a.validate}: {e}")
        worst = min(min(d["fit_rate"], d["fit_angle"]) for d in per.values())
        validation = {"flight": g.name, "per_axis": per, "min_fit": worst,
                      "min_required": a.min_fit, "ok": worst >= a.min_fit}
        for ax, d in sorted(per.items()):
            say(f"validation {AXES[ax]}: fit rate {d['fit_rate']:.1f} % (config "
                f"{d['config_fit_rate']:.1f} %), angle {d['fit_angle']:.1f} % (config "
                f"{d['config_fit_angle']:.1f} %)")
        if not validation["ok"]:
            print(f"lqdg-ident: validation on {g.name}: the worst fit is {worst:.1f} %, below "
                  f"--min-fit {a.min_fit:g} %", file=sys.stderr)
            code = EXIT_VALIDATION
    command = "lqdg-ident " + " ".join(shlex.quote(x) for x in (argv if argv is not None
                                                                 else sys.argv[1:]))
    try:
        if a.write_config:
            report.write_patch(a.write_config, res, values, f.name, scaled)
            say(f"wrote {a.write_config}")
        if a.merged_config:
            report.write_merged(a.merged_config, res, values, scaled)
            say(f"wrote {a.merged_config}")
        if a.report:
            d = pathlib.Path(a.report)
            d.mkdir(parents=True, exist_ok=True)
            plots = []
            prep = _prep_series(f, rig, rotors, fits, a.segment_s, a.cutoff_hz)
            report.plot_fit(d / "fit.png", f"fit: {f.name}", seg_times(f, prep), prep)
            plots.append("fit.png")
            if validation is not None:
                per_axis = {ax: (v["series"][1], *v["series"][2:]) for ax, v in
                            validation["per_axis"].items()}
                report.plot_fit(d / "validation.png", f"validation: {g.name} (not fitted)",
                                seg_times(g, per_axis), per_axis)
                plots.append("validation.png")
            (d / "identification.md").write_text(
                report.markdown(res, values, validation, plots, warnings, command, scaled,
                                weights_mode),
                encoding="utf-8")
            say(f"wrote {d / 'identification.md'} and {', '.join(plots)}")
        if a.json:
            text = json.dumps(report.to_json(res, values, validation, scaled, weights_mode),
                              indent=2)
            if a.json == "-":
                print(text)
            else:
                pathlib.Path(a.json).write_text(text + "\n", encoding="utf-8")
    except OSError as e:
        return fail(f"cannot write an output: {e}")
    say(f"done in {time.monotonic() - t0:.1f} s")
    return code


def seg_times(f, per_axis):
    import numpy as np

    from lqdg_ident.flight import segments

    seg = next(iter(per_axis.values()))[0]
    return np.stack([f.t[a:b] for a, b in segments(f.runs, seg)])


def _prep_series(f, rig, rotors, fits, segment_s, cutoff_hz):
    from lqdg_ident import fit

    inertia = list(rig.inertia)
    for x in fits:
        if isinstance(x, fit.AxisFit):
            inertia[x.axis] = x.model.inertia
    prep = fit.Prepared(f, rig, inertia, rotors, segment_s, cutoff_hz)
    s = rotors.s if rotors.measured else 1.0
    out = {}
    for x in fits:
        if isinstance(x, fit.AxisFit):
            prep.sw[x.axis], prep.sx[x.axis] = x.sigma_rate, x.sigma_angle
            W, X = prep.run(rig, x.axis, x.model, s)
            Wm, Xm = prep.measured(x.axis)
            out[x.axis] = (prep.seg, Wm, W, Xm, X, None, None)
    return out


if __name__ == "__main__":
    sys.exit(main())
