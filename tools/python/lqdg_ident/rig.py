"""The rig model lqdg-ident fits: the parameters of a config file (config/rig.toml)."""
from __future__ import annotations

import dataclasses
import pathlib
import tomllib

RPM = 2.0 * 3.141592653589793 / 60.0  # rad/s per rpm
AXES = ("roll", "pitch", "yaw")
INERTIA_KEYS = ("ixx", "iyy", "izz")


class ConfigError(Exception):
    pass


@dataclasses.dataclass
class Rig:
    inertia: list[float]  # kg m^2, [ixx, iyy, izz]
    i_rotor: float
    thrust_coeff: float
    drag_coeff: float
    arm_length: float
    rotor_tau_s: float  # design.rotor_tau_s
    full_scale_rpm: float  # esc.full_scale_rpm
    period_s: float  # loop.period_s
    sensor_latency_s: float  # design.sensor_latency_s (may be 0)
    path: str = ""


def load_rig(path: str) -> Rig:
    p = pathlib.Path(path)
    if not p.is_file():
        raise ConfigError(f"{path}: not a readable file")
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ConfigError(f"{path}: {e}") from None

    def get(table: str, key: str, zero_ok: bool = False) -> float:
        try:
            v = doc[table][key]
        except KeyError:
            raise ConfigError(f"{path}: {table}.{key}: missing") from None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                v > 0 or (zero_ok and v == 0)) or v != v or v == float("inf"):
            raise ConfigError(f"{path}: {table}.{key}: must be a positive number, is {v!r}")
        return float(v)

    return Rig(inertia=[get("rig", k) for k in INERTIA_KEYS], i_rotor=get("rig", "i_rotor"),
               thrust_coeff=get("rig", "thrust_coeff"), drag_coeff=get("rig", "drag_coeff"),
               arm_length=get("rig", "arm_length"), rotor_tau_s=get("design", "rotor_tau_s"),
               full_scale_rpm=get("esc", "full_scale_rpm"), period_s=get("loop", "period_s"),
               sensor_latency_s=get("design", "sensor_latency_s", zero_ok=True), path=str(path))


@dataclasses.dataclass
class Weights:
    """One axis' design weights that carry torque units: the game's R and R_d
    ([design.game.<axis>] r, rd) and the LQR baseline's R ([design.lqr.<axis>] r)."""
    game_r: float
    game_rd: float
    lqr_r: float


def load_weights(path: str) -> dict[str, Weights]:
    """axis -> its weights, from the config (checked as load_rig checks its numbers)."""
    try:
        doc = tomllib.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ConfigError(f"{path}: {e}") from None

    def get(kind: str, axis: str, key: str) -> float:
        name = f"design.{kind}.{axis}.{key}"
        try:
            v = doc["design"][kind][axis][key]
        except (KeyError, TypeError):
            raise ConfigError(f"{path}: {name}: missing (--weights scale scales it; "
                              "--weights keep leaves the weights alone)") from None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or \
                v == float("inf"):
            raise ConfigError(f"{path}: {name}: must be a positive number, is {v!r}")
        return float(v)

    return {ax: Weights(get("game", ax, "r"), get("game", ax, "rd"), get("lqr", ax, "r"))
            for ax in AXES}
