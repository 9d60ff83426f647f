"""The identification checked on the SIL (docs/identification.md, "Validation on the SIL").

For each perturbed rig (the SIL's [plant]: inertias off by up to 30 %, the rotor time constant
off by up to 2x, bearing friction, an ESC full scale or thrust/drag coefficients that differ
from the config), fly the chirp excitation (fit) and the PRBS one (validation) with lqdg-sil
against the rig while the gains come from the unchanged config, run lqdg-ident, and compare
with the true values: inertia (or coefficient scale) within 3 %, rotor time constant within
10 %. Then fly the default scenario on the nominal rig with the config's gains and on the
perturbed rig with: the config's gains; gains designed from the identified config with the
config's weights kept (lqdg-sil designs its gains from --config, as lqdg-design does); gains
from the identified config as lqdg-ident writes it by default (--weights scale: r and rd x
(I_config / I_identified)^2, which keeps the designed closed loop); the config with the true
values in place of the identified ones, weights scaled the same way (what a perfect
identification would give); with --design, the identified config with R_d
re-chosen as twice the smallest admissible. Report how far each
flight's metrics are from the nominal ones.

    python -m lqdg_ident.silcheck --sil build/ci/bin/lqdg-sil --out DIR [--quick]

Exit status: 0 every case recovered within the tolerances; 1 a case is not (or a flight or
the identification failed); 2 bad usage.
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import subprocess
import sys
import time
import tomllib

REPO = pathlib.Path(__file__).resolve().parents[3]
AXES = ("roll", "pitch", "yaw")
INERTIA_TOL, TAU_TOL, COEFF_TOL = 0.03, 0.10, 0.03

# name, [plant] of the true rig, --solve
CASES = [
    ("nominal", {}, "inertia"),
    ("I +30 %, tau x2", {"inertia_scale": [1.3, 1.3, 1.3], "rotor_tau_s": 0.04}, "inertia"),
    ("I -30 %, tau x0.5", {"inertia_scale": [0.7, 0.7, 0.7], "rotor_tau_s": 0.01}, "inertia"),
    ("mixed, friction", {"inertia_scale": [1.3, 0.75, 1.2], "rotor_tau_s": 0.04,
                         "viscous_nm_s": [0.002, 0.001, 0.003]}, "inertia"),
    ("mixed, ESC -5 %", {"inertia_scale": [0.8, 1.25, 0.7], "rotor_tau_s": 0.03,
                         "viscous_nm_s": [0.001, 0.001, 0.001], "esc_full_scale_scale": 0.95},
     "inertia"),
    ("b +15 %, d -10 %", {"thrust_coeff_scale": 1.15, "drag_coeff_scale": 0.9,
                          "rotor_tau_s": 0.025}, "coefficients"),
]
QUICK = ["I +30 %, tau x2", "mixed, ESC -5 %"]
METRICS = ("settling_time_s", "overshoot_pct", "peak_deviation_rad", "iae_rad_s")


def scenario_text(base: pathlib.Path, plant: dict, duration_scale: float) -> str:
    import tomlkit

    doc = tomlkit.parse(base.read_text(encoding="utf-8"))
    if duration_scale != 1.0:
        doc["scenario"]["duration_s"] = round(doc["scenario"]["duration_s"] * duration_scale, 3)
        for e in doc.get("excitation", []):
            e["duration_s"] = round(e["duration_s"] * duration_scale, 3)
    if plant:
        t = doc.setdefault("plant", tomlkit.table())
        for k, v in plant.items():
            t[k] = v
    return tomlkit.dumps(doc)


def run(cmd: list[str], log) -> subprocess.CompletedProcess:
    print("$", " ".join(str(c) for c in cmd), file=log, flush=True)
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    log.write(r.stdout + r.stderr)
    return r


def fly(sil: str, config: str, scenario: str, out: pathlib.Path, log, controller="lqdg"):
    r = run([sil, "--config", config, "--scenario", scenario, "--controller", controller,
             "--no-lcm", "--no-plots", "-q", "--out", out], log)
    if r.returncode != 0:
        raise RuntimeError(f"lqdg-sil failed (exit {r.returncode}): {r.stderr.strip()}")
    return out / f"{controller}.csv"


def truth(cfg: dict, plant: dict) -> dict:
    s = plant.get("inertia_scale", [1.0, 1.0, 1.0])
    return {"inertia": [cfg["rig"][k] * s[i] for i, k in enumerate(("ixx", "iyy", "izz"))],
            "rotor_tau_s": plant.get("rotor_tau_s", 0.02),
            "viscous": plant.get("viscous_nm_s", [0.0, 0.0, 0.0]),
            "coeff_scale": [plant.get("thrust_coeff_scale", 1.0)] * 2 +
                           [plant.get("drag_coeff_scale", 1.0)],
            "full_scale_rpm": cfg["esc"]["full_scale_rpm"] * plant.get("esc_full_scale_scale", 1.0)}


def rechoose_rd(design: str, config: pathlib.Path, out: pathlib.Path, log) -> dict:
    """config with each axis' game R_d set to twice its smallest admissible value on the
    model the loop flies (lqdg-design rig --json: delay_aware.rd_min), the config's own rule."""
    import tomlkit

    r = run([design, "rig", "--config", config, "--json"], log)
    try:
        d = json.loads(r.stdout)
    except ValueError:
        raise RuntimeError(f"lqdg-design rig failed (exit {r.returncode}): {r.stderr.strip()}")
    doc = tomlkit.parse(config.read_text(encoding="utf-8"))
    rds = {}
    for ax in AXES:
        a = d["axes"][ax]
        rd_min = (a.get("delay_aware") or {}).get("rd_min") or a["rd_min"]
        rds[ax] = round(2.0 * rd_min, 3)
        doc["design"]["game"][ax]["rd"] = rds[ax]
    out.write_text(tomlkit.dumps(doc), encoding="utf-8")
    return rds


def merged_keep(config: str, patch: dict) -> str:
    """config with the identified keys of `patch` replaced and its weights kept: what
    lqdg-ident --weights keep --merged-config writes."""
    import tomlkit

    doc = tomlkit.parse(pathlib.Path(config).read_text(encoding="utf-8"))
    for table, kv in patch.items():
        for k, v in kv.items():
            doc[table][k] = v
    return tomlkit.dumps(doc)


def merged_true(config: str, patch: dict, tr: dict, cfg: dict, solve: str) -> str:
    """config with the keys lqdg-ident identified set to the true rig's values instead, and
    the weights scaled as --weights scale does: the redesign a perfect identification would
    give, what the identified config is to be compared with (friction is no config key, the
    design does not model it)."""
    import tomlkit

    doc = tomlkit.parse(pathlib.Path(config).read_text(encoding="utf-8"))
    keys = ("ixx", "iyy", "izz")
    for k, v in patch.get("rig", {}).items():
        if k in keys:
            doc["rig"][k] = tr["inertia"][keys.index(k)]
        elif k == "thrust_coeff":
            doc["rig"][k] = cfg["rig"][k] * tr["coeff_scale"][0]
        elif k == "drag_coeff":
            doc["rig"][k] = cfg["rig"][k] * tr["coeff_scale"][2]
    if "rotor_tau_s" in patch.get("design", {}):
        doc["design"]["rotor_tau_s"] = tr["rotor_tau_s"]
    if "full_scale_rpm" in patch.get("esc", {}):
        doc["esc"]["full_scale_rpm"] = tr["full_scale_rpm"]
    if solve == "inertia":
        for i, ax in enumerate(AXES):
            f = (cfg["rig"][keys[i]] / tr["inertia"][i]) ** 2
            for kind, k in (("game", "r"), ("game", "rd"), ("lqr", "r")):
                doc["design"][kind][ax][k] = cfg["design"][kind][ax][k] * f
    return tomlkit.dumps(doc)


def true_rig_relative_to(doc: dict, plant: dict, tr: dict, cfg: dict) -> dict:
    """The [plant] under which lqdg-sil flies the true rig when its config is `doc` (the SIL
    scales the config's values): inertias, ESC full scale and coefficients as the ratios of the
    true values to doc's; the rotor time constant and the friction as they are."""
    rel = dict(plant)
    rel["inertia_scale"] = [tr["inertia"][i] / doc["rig"][k]
                            for i, k in enumerate(("ixx", "iyy", "izz"))]
    rel["esc_full_scale_scale"] = tr["full_scale_rpm"] / doc["esc"]["full_scale_rpm"]
    rel["thrust_coeff_scale"] = (cfg["rig"]["thrust_coeff"] * tr["coeff_scale"][0] /
                                 doc["rig"]["thrust_coeff"])
    rel["drag_coeff_scale"] = (cfg["rig"]["drag_coeff"] * tr["coeff_scale"][2] /
                               doc["rig"]["drag_coeff"])
    rel["rotor_tau_s"] = tr["rotor_tau_s"]
    return rel


def distance(m: dict, nominal: dict) -> float:
    """Mean relative distance of the lqdg flight's metrics from the nominal flight's."""
    d, n = 0.0, 0
    for ax in AXES:
        for k in METRICS:
            a, b = m["lqdg"][ax].get(k), nominal["lqdg"][ax].get(k)
            if a is None or b is None or b == 0:
                continue
            d += abs(a - b) / abs(b)
            n += 1
    return d / max(n, 1)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="lqdg-ident-silcheck", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sil", required=True, help="the lqdg-sil executable")
    p.add_argument("--out", required=True, help="scratch/output directory")
    p.add_argument("--config", default=str(REPO / "config" / "rig.toml"))
    p.add_argument("--design", default=None,
                   help="the lqdg-design executable: also redesign with R_d re-chosen by the "
                        "config's rule (twice the smallest admissible on the identified model)")
    p.add_argument("--quick", action="store_true",
                   help=f"CI: the cases {', '.join(QUICK)} with half-length flights")
    p.add_argument("--cases", default=None, help="comma list of case numbers (1..) to run")
    a = p.parse_args(argv)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = tomllib.loads(pathlib.Path(a.config).read_text(encoding="utf-8"))
    cases = CASES
    if a.quick:
        cases = [c for c in CASES if c[0] in QUICK]
    if a.cases:
        try:
            cases = [CASES[int(i) - 1] for i in a.cases.split(",")]
        except (ValueError, IndexError):
            p.error(f"--cases {a.cases}: numbers 1..{len(CASES)}")
    scale = 0.5 if a.quick else 1.0
    log = open(out / "silcheck.log", "w", encoding="utf-8")
    scen = REPO / "sil" / "scenarios"
    results, ok_all = [], True
    t0 = time.monotonic()
    nominal_metrics = None
    for n, (name, plant, solve) in enumerate(cases, start=1):
        d = out / f"case{n}"
        d.mkdir(exist_ok=True)
        print(f"[{n}/{len(cases)}] {name}: flying", file=sys.stderr, flush=True)
        try:
            files = {}
            for kind in ("chirp", "prbs"):
                sc = d / f"ident-{kind}.toml"
                sc.write_text(scenario_text(scen / f"ident-{kind}.toml", plant, scale),
                              encoding="utf-8")
                files[kind] = fly(a.sil, a.config, str(sc), d / kind, log)
            # the default --weights scale: the merged config keeps the designed closed loop
            r = run([sys.executable, "-m", "lqdg_ident", files["chirp"], "--validate",
                     files["prbs"], "--config", a.config, "--solve", solve, "--json",
                     d / "ident.json", "--merged-config", d / "identified-scaled.toml",
                     "--write-config", d / "patch.toml", "--report", d / "report", "-q"], log)
            if r.returncode not in (0, 3):
                raise RuntimeError(f"lqdg-ident failed (exit {r.returncode}): {r.stderr.strip()}")
            ident = json.loads((d / "ident.json").read_text())
            # the same identified keys with the config's weights (--weights keep)
            (d / "identified.toml").write_text(merged_keep(a.config, ident["patch"]),
                                               encoding="utf-8")
        except (RuntimeError, OSError, ValueError) as e:
            print(f"  FAIL: {e}", file=sys.stderr)
            results.append({"case": name, "error": str(e)})
            ok_all = False
            continue
        tr = truth(cfg, plant)
        rows, ok = [], True
        for row in ident["axes"]:
            i = AXES.index(row["axis"])
            if solve == "inertia":
                true_v, got, ci = tr["inertia"][i], row["inertia"], row["inertia_ci"]
                tol = INERTIA_TOL
            else:
                true_v, got, ci = tr["coeff_scale"][i], row["coeff_scale"], row["coeff_scale_ci"]
                tol = COEFF_TOL
            err = got / true_v - 1.0
            terr = row["rotor_tau_s"] / tr["rotor_tau_s"] - 1.0
            within = abs(err) <= tol and abs(terr) <= TAU_TOL
            ok &= within
            rows.append({"axis": row["axis"], "quantity": "inertia" if solve == "inertia"
                         else "coeff_scale", "true": true_v, "identified": got, "ci95": ci,
                         "error_pct": 100 * err, "covered": abs(got - true_v) <= ci,
                         "tau_true": tr["rotor_tau_s"], "tau": row["rotor_tau_s"],
                         "tau_ci95": row["rotor_tau_ci"], "tau_error_pct": 100 * terr,
                         "friction_true": tr["viscous"][i], "friction": row["friction"],
                         "friction_ci95": row["friction_ci"], "ok": within})
        if len(rows) != 3:
            ok = False
        fs = ident["patch"].get("esc", {}).get("full_scale_rpm")
        val = ident.get("validation", {})
        entry = {"case": name, "plant": plant, "solve": solve, "axes": rows,
                 "full_scale_rpm_true": tr["full_scale_rpm"], "full_scale_rpm": fs,
                 "validation": val.get("axes"), "ok": ok}
        # closed loop: the default scenario, nominal / mismatched / redesigned
        try:
            default = str(scen / "default.toml")
            if nominal_metrics is None:
                fly(a.sil, a.config, default, out / "nominal", log)
                nominal_metrics = json.loads((out / "nominal" / "metrics.json").read_text())
            pert = d / "default-perturbed.toml"
            pert.write_text(scenario_text(scen / "default.toml", plant, 1.0), encoding="utf-8")
            fly(a.sil, a.config, str(pert), d / "mismatched", log)
            # the same true rig, described relative to the identified config
            idc = tomllib.loads((d / "identified.toml").read_text(encoding="utf-8"))
            rel = true_rig_relative_to(idc, plant, tr, cfg)
            rd = d / "default-redesigned.toml"
            rd.write_text(scenario_text(scen / "default.toml", rel, 1.0), encoding="utf-8")
            fly(a.sil, str(d / "identified.toml"), str(rd), d / "redesigned", log)
            fly(a.sil, str(d / "identified-scaled.toml"), str(rd), d / "redesigned-scaled", log)
            # perfect identification: gains designed from the true values, on the same true rig
            (d / "true.toml").write_text(merged_true(a.config, ident["patch"], tr, cfg, solve),
                                         encoding="utf-8")
            tru = true_rig_relative_to(tomllib.loads((d / "true.toml").read_text(encoding="utf-8")),
                                       plant, tr, cfg)
            td = d / "default-true.toml"
            td.write_text(scenario_text(scen / "default.toml", tru, 1.0), encoding="utf-8")
            fly(a.sil, str(d / "true.toml"), str(td), d / "redesigned-true", log)
            mt = json.loads((d / "redesigned-true" / "metrics.json").read_text())
            mm = json.loads((d / "mismatched" / "metrics.json").read_text())
            mr = json.loads((d / "redesigned" / "metrics.json").read_text())
            ms = json.loads((d / "redesigned-scaled" / "metrics.json").read_text())
            entry["closed_loop"] = {
                "distance_mismatched": distance(mm, nominal_metrics),
                "distance_redesigned": distance(mr, nominal_metrics),
                "distance_scaled": distance(ms, nominal_metrics),
                "distance_true": distance(mt, nominal_metrics), "true": mt["lqdg"],
                "mismatched": mm["lqdg"], "redesigned": mr["lqdg"], "scaled": ms["lqdg"],
                "weights": ident.get("weights", {}).get("scaled", {}),
                "nominal": nominal_metrics["lqdg"]}
            if a.design:
                rds = rechoose_rd(a.design, d / "identified.toml", d / "identified-rd.toml", log)
                fly(a.sil, str(d / "identified-rd.toml"), str(rd), d / "redesigned-rd", log)
                mrd = json.loads((d / "redesigned-rd" / "metrics.json").read_text())
                entry["closed_loop"].update({"distance_redesigned_rd": distance(mrd, nominal_metrics),
                                             "redesigned_rd": mrd["lqdg"], "rd": rds})
        except (RuntimeError, OSError, ValueError, KeyError) as e:
            entry["closed_loop_error"] = str(e)
            ok = entry["ok"] = False
        ok_all &= ok
        results.append(entry)
        print(f"  {'ok' if ok else 'FAIL'}: " + "; ".join(
            f"{r['axis']} {r['quantity']} {r['error_pct']:+.2f} %, tau {r['tau_error_pct']:+.2f} %"
            for r in rows), file=sys.stderr, flush=True)
    (out / "recovery.json").write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    (out / "recovery.md").write_text(table(results, a.quick, time.monotonic() - t0),
                                     encoding="utf-8")
    print((out / "recovery.md").read_text(encoding="utf-8"))
    return 0 if ok_all else 1


def table(results: list, quick: bool, seconds: float) -> str:
    L = [f"Recovery on the SIL ({'quick: half-length flights' if quick else 'full'}; "
         f"{seconds:.0f} s). Tolerances: inertia and coefficient scale 3 %, rotor tau 10 %.", "",
         "| case | axis | quantity | true | identified | ±95 % | error | in interval | rotor τ true | identified | ±95 % | error | friction true | identified | ±95 % | ok |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in results:
        if "error" in e:
            L.append(f"| {e['case']} | — | — | — | — | — | — | — | — | — | — | — | — | — | — | FAIL: {e['error']} |")
            continue
        for r in e["axes"]:
            L.append(f"| {e['case']} | {r['axis']} | {r['quantity']} | {r['true']:.5g} | "
                     f"{r['identified']:.5g} | {r['ci95']:.2g} | {r['error_pct']:+.2f} % | "
                     f"{'yes' if r['covered'] else 'no'} | "
                     f"{r['tau_true']:.4g} | {r['tau']:.4g} | {r['tau_ci95']:.2g} | "
                     f"{r['tau_error_pct']:+.2f} % | {r['friction_true']:.3g} | "
                     f"{r['friction']:.3g} | {r['friction_ci95']:.2g} | "
                     f"{'yes' if r['ok'] else 'NO'} |")
    L += ["", "ESC full scale (rpm): " + "; ".join(
        f"{e['case']} true {e['full_scale_rpm_true']:.6g}, identified {e['full_scale_rpm']}"
        for e in results if "error" not in e), ""]
    L += ["Closed loop, default scenario (lqdg): mean relative distance of settling time, "
          "overshoot, peak deviation and IAE from the nominal flight", "",
          "| case | config gains on the true rig | identified config, weights kept | identified config, weights x (I_cfg/I_id)^2 (lqdg-ident's default) | the true values, weights x (I_cfg/I_true)^2 (perfect identification) | identified config, R_d = 2 x smallest admissible |",
          "|---|---|---|---|---|---|"]
    for e in results:
        c = e.get("closed_loop")
        if c:
            rd = (f"{100 * c['distance_redesigned_rd']:.1f} % (R_d " +
                  ", ".join(f"{v:g}" for v in c["rd"].values()) + ")"
                  if "distance_redesigned_rd" in c else "—")
            w = c.get("weights") or {}
            sc = (f"{100 * c['distance_scaled']:.1f} %" +
                  (" (R_d " + ", ".join(f"{w[ax]['game_rd'][1]:.4g}" for ax in AXES if ax in w)
                   + ")" if w else ""))
            L.append(f"| {e['case']} | {100 * c['distance_mismatched']:.1f} % | "
                     f"{100 * c['distance_redesigned']:.1f} % | {sc} | "
                     f"{100 * c['distance_true']:.1f} % | {rd} |")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    sys.exit(main())
