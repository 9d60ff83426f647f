"""lqdg-ident --weights (ctest "ident_weights", run by test_ident_weights.sh; pytest runs it too):
the rule that keeps the designed closed loop when the identified inertias replace the config's.

The weights [design.game.<axis>] r, rd and [design.lqr.<axis>] r are in torque units. With
torque = I x angular acceleration the design depends on I only through r I^2 and rd I^2, so
lqdg-ident scales them by (I_config / I_identified)^2. Checked here on a hand-made config:

* the writer: the patch and the merged config hold exactly the scaled weights (from the
  inertia as written, so the rounding of the patch does not move the loop), the comments say
  why, --weights keep writes none, an axis not identified and --solve coefficients are left
  alone, a config with a bad weight is refused by name, --weights without an output is a
  usage error;
* the claim itself, with an independent design (scipy's solve_discrete_are on the models of
  tools/python/make_robustness_reference.py, none of lqdg-ident's code): on the delay-aware
  and the double-integrator models, the game (LQIR-DG), its plain LQR gain (LQIR) and the LQR
  baseline designed on the identified inertia with the scaled weights have the closed-loop
  poles of the config's design and gains x I_id / I_cfg on rate, angle and integral (equal on
  the torque and command history); the game's margin (rd - E'PE) / rd is the config's. With
  the weights kept the poles move (so the check can fail).

    python tests/ident/test_weights.py     (exit 0 if every check held)
"""
from __future__ import annotations

import contextlib
import copy
import io
import pathlib
import sys
import tempfile
import tomllib

import numpy as np
import scipy.linalg as sl

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tools" / "python"))

import make_robustness_reference as ref  # noqa: E402  (the independent design)
from lqdg_ident import cli, report  # noqa: E402
from lqdg_ident.fit import AxisFit, AxisModel, LsFit  # noqa: E402
from lqdg_ident.rig import ConfigError, load_rig, load_weights  # noqa: E402

# A hand-made rig: not the shipped one (other inertias, weights that differ per axis, a
# 30 ms rotor, 1.5 ms of latency: a history of m = 2 commands).
CONFIG = """\
[rig]
ixx = 0.025
iyy = 0.04
izz = 0.05
i_rotor = 4e-5
thrust_coeff = 3e-5
drag_coeff = 3e-6
omega_mean_rpm = 3000.0
arm_length = 0.2

[loop]
period_s = 0.002

[design]
augmentation = "angle_integral"
model = "delay_aware"
rotor_tau_s = 0.03
sensor_latency_s = 0.0015

[design.game.roll]
q = [4.0, 400.0, 2500.0]
r = 4.0                         # control weight R
rd = 20.0

[design.game.pitch]
q = [2.0, 300.0, 1000.0]
r = 3.0
rd = 12.0

[design.game.yaw]
q = [4.0, 400.0, 2500.0]
r = 5
rd = 30

[design.lqr.roll]
q = [4.0, 400.0]
r = 4.0

[design.lqr.pitch]
q = [2.0, 300.0]
r = 3.0

[design.lqr.yaw]
q = [4.0, 400.0]
r = 5.0

[esc]
full_scale_rpm = 6000.0
"""
# identified: roll 30 % heavier, pitch 25 % lighter, yaw not identified
IDENTIFIED = {0: 0.0325, 1: 0.03}


def write_config(d: pathlib.Path, text: str = CONFIG) -> str:
    p = d / "rig.toml"
    p.write_text(text, encoding="utf-8")
    return str(p)


def result(path: str, solve: str = "inertia") -> report.Result:
    rig = load_rig(path)
    fits = []
    for ax, i_id in IDENTIFIED.items():
        m = AxisModel(inertia=i_id if solve == "inertia" else rig.inertia[ax], friction=0.001,
                      tau=0.03, delay_s=0.0035)
        ci = AxisModel(inertia=1e-5, friction=1e-4, tau=1e-6, delay_s=1e-5)
        fits.append(AxisFit(ax, LsFit(i_id, 0.001, 0.0035, 1e-3, 0.01), m, ci, 0.03, 0.01, 0.001,
                            95.0, 99.0, True))
    fits.append(ValueError("yaw: too little excitation on this axis"))
    rotors = type("Rotors", (), {"measured": False, "s": 1.0, "s_ci": 0.0, "tau": [0.03] * 3,
                                 "rms": 0.0})()
    return report.Result(rig, rotors, fits, solve, "hand-made")


def scaled_of(path: str, solve: str = "inertia"):
    res = result(path, solve)
    values = res.patch_values([])
    return res, values, report.scale_weights(res, values, load_weights(path))


# --- the writer ---------------------------------------------------------------------------

def test_scale_factors_and_values():
    with tempfile.TemporaryDirectory() as t:
        res, values, scaled = scaled_of(write_config(pathlib.Path(t)))
    assert set(scaled) == {"roll", "pitch"}, scaled  # yaw was not identified: left alone
    for ax, j_cfg, j_id, r, rd, lr in (("roll", 0.025, 0.0325, 4.0, 20.0, 4.0),
                                       ("pitch", 0.04, 0.03, 3.0, 12.0, 3.0)):
        d = scaled[ax]
        f = (j_cfg / j_id) ** 2
        assert abs(d["factor"] / f - 1) < 1e-12, (ax, d["factor"], f)
        assert d["game_r"] == [r, report.sig(r * f, 6)], d
        assert d["game_rd"] == [rd, report.sig(rd * f, 6)], d
        assert d["lqr_r"] == [lr, report.sig(lr * f, 6)], d
    # the inertia written (5 digits) is the one the factor uses
    assert values["rig"]["ixx"] == 0.0325 and scaled["roll"]["inertia"] == 0.0325


def test_patch_and_merged_config():
    with tempfile.TemporaryDirectory() as t:
        t = pathlib.Path(t)
        path = write_config(t)
        res, values, scaled = scaled_of(path)
        report.write_patch(str(t / "patch.toml"), res, values, "hand-made", scaled)
        report.write_merged(str(t / "merged.toml"), res, values, scaled)
        ptext = (t / "patch.toml").read_text(encoding="utf-8")
        patch = tomllib.loads(ptext)
        mtext = (t / "merged.toml").read_text(encoding="utf-8")
        merged = tomllib.loads(mtext)
        report.write_patch(str(t / "keep.toml"), res, values, "hand-made", {})
        keep = tomllib.loads((t / "keep.toml").read_text(encoding="utf-8"))
        report.write_merged(str(t / "keep-merged.toml"), res, values, {})
        keep_merged = tomllib.loads((t / "keep-merged.toml").read_text(encoding="utf-8"))
    cfg = tomllib.loads(CONFIG)
    assert set(patch["design"]["game"]) == {"roll", "pitch"}, patch
    assert set(patch["design"]["lqr"]) == {"roll", "pitch"}, patch
    for ax in ("roll", "pitch"):
        assert patch["design"]["game"][ax] == {"r": scaled[ax]["game_r"][1],
                                               "rd": scaled[ax]["game_rd"][1]}
        assert patch["design"]["lqr"][ax] == {"r": scaled[ax]["lqr_r"][1]}
        g = merged["design"]["game"][ax]
        assert (g["r"], g["rd"], g["q"]) == (scaled[ax]["game_r"][1], scaled[ax]["game_rd"][1],
                                             cfg["design"]["game"][ax]["q"])
        assert merged["design"]["lqr"][ax]["r"] == scaled[ax]["lqr_r"][1]
    assert merged["design"]["game"]["yaw"] == cfg["design"]["game"]["yaw"]
    assert merged["design"]["rotor_tau_s"] == patch["design"]["rotor_tau_s"]
    assert "keeps the designed closed loop" in ptext and "--weights keep" in ptext, ptext
    assert "r I^2 and rd I^2" in ptext, ptext
    assert "control weight R; lqdg-ident: 4 x (0.025 / 0.0325)^2" in mtext, mtext
    # --weights keep: no weight in the patch, the config's in the merged config
    assert set(keep["design"]) == {"rotor_tau_s"}, keep
    assert keep_merged["design"]["game"] == cfg["design"]["game"]
    assert keep_merged["design"]["lqr"] == cfg["design"]["lqr"]


def test_coefficients_leave_the_weights():
    with tempfile.TemporaryDirectory() as t:
        _, _, scaled = scaled_of(write_config(pathlib.Path(t)), solve="coefficients")
    assert scaled == {}, scaled


def test_bad_weights_are_refused_by_name():
    for old, new, want in (("rd = 20.0", "rd = -1.0", "design.game.roll.rd: must be a positive"),
                           ("r = 3.0\nrd", "r = true\nrd", "design.game.pitch.r: must be a pos"),
                           ("[design.lqr.yaw]\nq = [4.0, 400.0]\nr = 5.0", "",
                            "design.lqr.yaw.r: missing")):
        assert old in CONFIG, old
        with tempfile.TemporaryDirectory() as t:
            path = write_config(pathlib.Path(t), CONFIG.replace(old, new))
            try:
                load_weights(path)
            except ConfigError as e:
                assert want in str(e), (want, str(e))
            else:
                raise AssertionError(f"{new!r} accepted")


def test_cli_usage():
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = cli.main(["no-such.csv", "--weights", "keep", "-q"])
    assert code == cli.EXIT_USAGE and "--weights applies to --write-config" in err.getvalue(), \
        (code, err.getvalue())
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            cli.main(["no-such.csv", "--weights", "bogus"])
    except SystemExit as e:
        assert e.code == cli.EXIT_USAGE and "invalid choice: 'bogus'" in err.getvalue(), \
            (e.code, err.getvalue())
    else:
        raise AssertionError("--weights bogus accepted")


# --- the claim, by an independent design --------------------------------------------------

def designs(cfg: dict, a: int):
    """(K, closed-loop poles) of lqdg, lqir and lqr on the config's model, and the game's
    margin (rd - E'PE) / rd; scipy only (make_robustness_reference's models)."""
    ax = ref.AXES[a]
    inertia = cfg["rig"][("ixx", "iyy", "izz")[a]]
    d, dt = cfg["design"], cfg["loop"]["period_s"]
    g, lq = d["game"][ax], d["lqr"][ax]
    if d["model"] == "delay_aware":
        A, B, E, _, _ = ref.delayed_plant(inertia, d["rotor_tau_s"],
                                          dt + d["sensor_latency_s"], dt, True)
        Al, Bl, _, _, _ = ref.delayed_plant(inertia, d["rotor_tau_s"],
                                            dt + d["sensor_latency_s"], dt, False)
    else:
        A, B = ref.zoh(np.array([[0, 0, 0], [1, 0, 0], [0, -1, 0]], float),
                       np.array([[1 / inertia], [0], [0]], float), dt)
        E, Al, Bl = B, A[:2, :2], B[:2]
    Q = np.zeros(A.shape)
    Q[0, 0], Q[1, 1], Q[2, 2] = g["q"]
    Ql = np.zeros(Al.shape)
    Ql[0, 0], Ql[1, 1] = lq["q"]
    out = {}
    for name, (AA, BB, EE, QQ, r, rd) in {"lqdg": (A, B, E, Q, g["r"], g["rd"]),
                                          "lqir": (A, B, None, Q, g["r"], None),
                                          "lqr": (Al, Bl, None, Ql, lq["r"], None)}.items():
        K = ref.dare_gain(AA, BB, EE, QQ, r, rd)
        out[name] = (K[0], np.sort_complex(np.linalg.eigvals(AA - BB @ K)))
    Bt = np.hstack([B, E])
    P = sl.solve_discrete_are(A, Bt, Q, np.diag([g["r"], -g["rd"]]))
    out["margin"] = (g["rd"] - (E.T @ P @ E)[0, 0]) / g["rd"]
    return out


def identified_config(model: str, scale: bool) -> tuple[dict, dict]:
    cfg = tomllib.loads(CONFIG)
    cfg["design"]["model"] = model
    ident = copy.deepcopy(cfg)
    with tempfile.TemporaryDirectory() as t:
        path = write_config(pathlib.Path(t))
        res, values, scaled = scaled_of(path)
    for k, v in values["rig"].items():
        ident["rig"][k] = v
    if scale:
        for ax, tpath, k, _, new in report.weight_items(scaled):
            ident[tpath[0]][tpath[1]][tpath[2]][k] = new
    return cfg, ident


def test_scaled_weights_keep_the_closed_loop():
    for model in ("delay_aware", "double_integrator"):
        cfg, ident = identified_config(model, scale=True)
        for a, i_id in IDENTIFIED.items():
            ratio = i_id / cfg["rig"][("ixx", "iyy", "izz")[a]]
            d0, d1 = designs(cfg, a), designs(ident, a)
            for name in ("lqdg", "lqir", "lqr"):
                (K0, p0), (K1, p1) = d0[name], d1[name]
                n = 3 if name != "lqr" else 2  # rate, angle (, integral): I x acceleration
                assert np.allclose(K1[:n], ratio * K0[:n], rtol=2e-6, atol=0), (model, name, K0, K1)
                assert np.allclose(K1[n:], K0[n:], rtol=2e-6, atol=1e-12), (model, name, K0, K1)
                assert np.max(np.abs(p1 - p0)) < 1e-6, (model, name, p0, p1)
            assert abs(d1["margin"] - d0["margin"]) < 1e-6, (model, d0["margin"], d1["margin"])


def test_kept_weights_move_the_closed_loop():
    cfg, ident = identified_config("delay_aware", scale=False)
    for a in IDENTIFIED:
        d0, d1 = designs(cfg, a), designs(ident, a)
        assert np.max(np.abs(d1["lqdg"][1] - d0["lqdg"][1])) > 1e-3, a
        assert abs(d1["margin"] - d0["margin"]) > 1e-3, (a, d0["margin"], d1["margin"])


def main() -> int:
    tests = [(n, f) for n, f in sorted(globals().items()) if n.startswith("test_") and callable(f)]
    failed = 0
    for name, f in tests:
        try:
            f()
        except Exception as e:  # noqa: BLE001  (report every failure, then exit 1)
            failed += 1
            print(f"FAIL {name}: {type(e).__name__}: {e}")
        else:
            print(f"ok   {name}")
    print(f"{len(tests) - failed}/{len(tests)} passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
