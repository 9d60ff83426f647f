// validate(): every value of a RigConfig checked (finite, positive, in range), the first problem
// reported with its dotted TOML key and a sentence saying what to change. Never allocates,
// never throws, so a microcontroller's constexpr configuration gets the same checks as a file.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>

#include "lqdg/base/message.hpp"
#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"

namespace lqdg {

/// Outcome of validate(): `key` is the dotted TOML path of the offending value
/// (e.g. "rig.ixx", "design.game.roll.q[2]"), `reason` a sentence saying what is wrong.
/// Both are the ConfigCheck's own storage.
struct ConfigCheck {
  bool ok = true;
  char key[48] = {};
  Message reason;
};

namespace config_detail {

/// Records a failure: copies `key` and formats "<what> <got>. <hint>" into the reason.
inline bool fail(ConfigCheck& c, const char* key, const char* what, double got, const char* hint) {
  c.ok = false;
  std::snprintf(c.key, sizeof c.key, "%s", key);
  c.reason.set("%s; got %g. %s", what, got, hint);
  return false;
}

/// `v` must be finite and > 0.
inline bool positive(ConfigCheck& c, const char* key, double v, const char* unit,
                     const char* hint) {
  char what[64];
  if (!std::isfinite(v)) {
    std::snprintf(what, sizeof what, "must be a finite number > 0 (%s)", unit);
    return fail(c, key, what, v, hint);
  }
  if (!(v > 0.0)) {
    std::snprintf(what, sizeof what, "must be > 0 (%s)", unit);
    return fail(c, key, what, v, hint);
  }
  return true;
}

/// `v` must be finite and >= 0.
inline bool non_negative(ConfigCheck& c, const char* key, double v, const char* what_state) {
  char what[96];
  if (!std::isfinite(v)) {
    std::snprintf(what, sizeof what, "must be a finite weight >= 0 on the %s state", what_state);
    return fail(c, key, what, v, "Replace it with a real number (0 leaves the state unweighted).");
  }
  if (!(v >= 0.0)) {
    std::snprintf(what, sizeof what, "must be >= 0 (weight on the %s state)", what_state);
    return fail(c, key, what, v, "Use a non-negative weight (0 leaves the state unweighted).");
  }
  return true;
}

/// Checks one diagonal Q: every used entry finite and >= 0, at least one > 0.
inline bool q_diagonal(ConfigCheck& c, const char* prefix, const char* axis, const double* q, int n,
                       const char* const* state_names) {
  char key[sizeof(ConfigCheck::key)];
  bool any_positive = false;
  for (int i = 0; i < n; ++i) {
    std::snprintf(key, sizeof key, "%s.%s.q[%d]", prefix, axis, i);
    if (!non_negative(c, key, q[i], state_names[i])) return false;
    any_positive = any_positive || q[i] > 0.0;
  }
  if (!any_positive) {
    c.ok = false;
    std::snprintf(c.key, sizeof c.key, "%s.%s.q", prefix, axis);
    c.reason.set(
                  "has no positive entry; make at least one of its %d state weights > 0 so "
                  "the design penalises some state.",
                  n);
    return false;
  }
  return true;
}

}  // namespace config_detail

namespace config_detail {

/// `v` must be finite and in [lo, hi] (`lo_open`: (lo, hi]).
inline bool in_range(ConfigCheck& c, const char* key, double v, double lo, double hi,
                     bool lo_open, const char* unit, const char* hint) {
  if (std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi) return true;
  char what[96];
  std::snprintf(what, sizeof what, "must be a finite number in %s%g, %g] %s", lo_open ? "(" : "[",
                lo, hi, unit);
  return fail(c, key, what, v, hint);
}

inline bool validate_control(ConfigCheck& c, const RigConfig& cfg);
inline bool validate_mixer(ConfigCheck& c, const RigConfig& cfg);
inline bool validate_failsafe(ConfigCheck& c, const RigConfig& cfg);
inline bool validate_can(ConfigCheck& c, const RigConfig& cfg);
inline bool validate_commands(ConfigCheck& c, const RigConfig& cfg);
inline bool validate_plausible(ConfigCheck& c, const RigConfig& cfg);
inline bool validate_authority(ConfigCheck& c, const RigConfig& cfg);

}  // namespace config_detail

/// Full scale of the ESC raw command (uavcan.equipment.esc.RawCommand's int14; control/mixer.hpp
/// uses the same).
inline constexpr int kEscRawFullScale = 8191;

/// The largest torque (N m) the rotors can give on `axis` (0 roll, 1 pitch, 2 yaw) alone, with
/// every rotor within [mixer.omega_min_rpm, mixer.omega_max_rpm] and the collective within
/// its band (mixer.collective_shift_max): what the mixer (control/mixer.hpp) allocates to a
/// demand beyond it. Roll and pitch: 2 b d_cg a, yaw: 4 d a, where a is the largest
/// difference of squared speeds the rotor pair can take about a collective c in the band,
/// min(Ω_max² − c, c − Ω_min²), at the best c.
[[nodiscard]] inline double axis_torque_authority(const RigConfig& cfg, int axis) {
  const double mean = cfg.rig.omega_mean_rpm * kRadPerSPerRpm;
  const double lo = cfg.mixer.omega_min_rpm * kRadPerSPerRpm;
  const double hi = cfg.mixer.omega_max_rpm * kRadPerSPerRpm;
  const double lo2 = lo * lo, hi2 = hi * hi, mean2 = mean * mean;
  const double shift = cfg.mixer.collective_shift_max;
  const double band_lo = std::max(lo2, mean2 * (1.0 - shift));
  const double band_hi = std::min(hi2, mean2 * (1.0 + shift));
  if (!(band_lo <= band_hi)) return 0.0;
  const double c = std::clamp(0.5 * (lo2 + hi2), band_lo, band_hi);
  const double a = std::max(0.0, std::min(hi2 - c, c - lo2));
  return axis == 2 ? 4.0 * cfg.rig.drag_coeff * a
                   : 2.0 * cfg.rig.thrust_coeff * cfg.rig.arm_length * a;
}

/// Checks every value of `cfg`. Never allocates, never throws; the first problem found is
/// reported with its dotted TOML key. Checks: all values finite; inertias, rotor coefficients,
/// mean rotor speed and arm length > 0 and within physically plausible ranges (a value many
/// orders of magnitude off is a typo or a wrong unit, not a rig: validate_plausible);
/// loop.period_s in [1e-4, 0.1] s and a whole number of microseconds (the loop's clock);
/// the control limits within what the rig can do (validate_authority: the integrator's share
/// at most the torque the rotors can give, the setpoint slew at most the AHRS's rate range,
/// the ESC command fine enough for the mixer's speed range); game and LQR weights: the
/// used diagonal entries of Q >= 0 with at least one > 0, R > 0, R_d > 0. For the game only the
/// first game_state_count() entries of q are looked at (q[3] is unused with angle_integral).
/// Whether the design built from these weights has a solution (stabilizability, the game's
/// saddle-point condition R_d − E'PE > 0) is the design step's business, not this one's.
[[nodiscard]] inline ConfigCheck validate(const RigConfig& cfg) {
  using config_detail::positive;
  ConfigCheck c;
  const RigParams& p = cfg.rig;
  constexpr const char* kInertia = "kg m^2";
  if (!positive(c, "rig.ixx", p.ixx, kInertia,
                "Set it to the roll-axis inertia of the rig (paper Table 2: 0.02839).") ||
      !positive(c, "rig.iyy", p.iyy, kInertia,
                "Set it to the pitch-axis inertia of the rig (paper Table 2: 0.03066).") ||
      !positive(c, "rig.izz", p.izz, kInertia,
                "Set it to the yaw-axis inertia of the rig (paper Table 2: 0.0439).") ||
      !positive(c, "rig.i_rotor", p.i_rotor, kInertia,
                "Set it to the rotor plus propeller inertia (paper Table 2: 4.4398e-5).") ||
      !positive(c, "rig.thrust_coeff", p.thrust_coeff, "N s^2/rad^2",
                "Set it to the rotor thrust coefficient b (paper Table 2: 3.13e-5).") ||
      !positive(c, "rig.drag_coeff", p.drag_coeff, "N m s^2/rad^2",
                "Set it to the rotor drag coefficient d (paper Table 2: 3.2e-6).") ||
      !positive(c, "rig.omega_mean_rpm", p.omega_mean_rpm, "rpm",
                "Set it to the mean rotor speed at the operating point (paper: 3000).") ||
      !positive(c, "rig.arm_length", p.arm_length, "m",
                "Set it to the rotor-axis to gimbal-centre distance d_cg (paper: 0.2).")) {
    return c;
  }

  if (!config_detail::validate_plausible(c, cfg)) return c;

  const double dt = cfg.loop.period_s;
  if (!std::isfinite(dt) || !(dt >= 1e-4) || !(dt <= 0.1)) {
    config_detail::fail(c, "loop.period_s", "must be in [0.0001, 0.1] s (10 kHz to 10 Hz)", dt,
                        "Set it to the fixed control period, e.g. 0.002 for 500 Hz; a shorter "
                        "one is more than the rig's bus and the design or the simulation can "
                        "run in reasonable time.");
    return c;
  }
  if (std::abs(dt * 1e6 - std::round(dt * 1e6)) > 1e-6) {
    config_detail::fail(c, "loop.period_s", "must be a whole number of microseconds (the loop runs "
                        "on a microsecond clock; the design would use another period than the "
                        "loop)", dt, "Round it to the microsecond, e.g. 0.002 or 0.0025.");
    return c;
  }

  const DesignConfig& d = cfg.design;
  if (d.augmentation != Augmentation::angle_integral &&
      d.augmentation != Augmentation::paper_4state) {
    config_detail::fail(c, "design.augmentation", "is not a known augmentation",
                        static_cast<double>(static_cast<int>(d.augmentation)),
                        "Use angle_integral or paper_4state.");
    return c;
  }
  if (d.model != DesignModel::double_integrator && d.model != DesignModel::delay_aware) {
    config_detail::fail(c, "design.model", "is not a known design model",
                        static_cast<double>(static_cast<int>(d.model)),
                        "Use delay_aware or double_integrator.");
    return c;
  }
  // The delay-aware model carries the rotor lag and ceil((period + latency)/period) commands:
  // at most 8 (design/delay_model.hpp, kMaxDelaySteps).
  if (!(d.rotor_tau_s > 0.0) || !(d.rotor_tau_s <= 0.5)) {
    config_detail::fail(c, "design.rotor_tau_s", "must be in (0, 0.5] s", d.rotor_tau_s,
                        "Set the rotors' first-order time constant (measured, or 0.02 as "
                        "estimated for this rig).");
    return c;
  }
  if (!(d.sensor_latency_s >= 0.0) || !(d.sensor_latency_s <= 7.0 * dt)) {
    config_detail::fail(c, "design.sensor_latency_s",
                        "must be in [0, 7 x loop.period_s] s (the delay-aware model holds at "
                        "most 8 periods of delay)",
                        d.sensor_latency_s,
                        "Set the AHRS latency: measurement to its first frame on the bus.");
    return c;
  }
  static constexpr const char* kIntegralStates[] = {"rate", "angle",
                                                    "integral of (angle_ref - angle)"};
  static constexpr const char* kPaperStates[] = {"rate", "angle", "integral of rate",
                                                 "integral of angle"};
  static constexpr const char* kLqrStates[] = {"rate", "angle"};
  const char* const* game_states =
      d.augmentation == Augmentation::paper_4state ? kPaperStates : kIntegralStates;
  const int n = d.game_state_count();
  char key[sizeof(ConfigCheck::key)];
  for (int a = 0; a < kAxisCount; ++a) {
    const char* axis = kAxisNames[static_cast<std::size_t>(a)];
    const GameAxisWeights& g = d.game[static_cast<std::size_t>(a)];
    if (!config_detail::q_diagonal(c, "design.game", axis, g.q.data(), n, game_states)) return c;
    std::snprintf(key, sizeof key, "design.game.%s.r", axis);
    if (!positive(c, key, g.r, "control weight R",
                  "Use a positive control weight (the paper uses 1.0).")) {
      return c;
    }
    std::snprintf(key, sizeof key, "design.game.%s.rd", axis);
    if (!positive(c, key, g.rd, "disturbance weight R_d",
                  "Use a positive disturbance weight (the paper uses 1.2577).")) {
      return c;
    }
  }
  for (int a = 0; a < kAxisCount; ++a) {
    const char* axis = kAxisNames[static_cast<std::size_t>(a)];
    const LqrAxisWeights& l = d.lqr[static_cast<std::size_t>(a)];
    if (!config_detail::q_diagonal(c, "design.lqr", axis, l.q.data(), 2, kLqrStates)) return c;
    std::snprintf(key, sizeof key, "design.lqr.%s.r", axis);
    if (!positive(c, key, l.r, "control weight R",
                  "Use a positive control weight (the paper uses 1.0).")) {
      return c;
    }
  }
  if (!config_detail::validate_control(c, cfg) || !config_detail::validate_mixer(c, cfg) ||
      !config_detail::validate_failsafe(c, cfg) || !config_detail::validate_can(c, cfg) ||
      !config_detail::validate_commands(c, cfg) || !config_detail::validate_authority(c, cfg)) {
    return c;
  }
  return c;
}

namespace config_detail {

inline bool validate_control(ConfigCheck& c, const RigConfig& cfg) {
  const ControlConfig& k = cfg.control;
  if (static_cast<int>(k.controller) >= kControllerKindCount) {
    return fail(c, "control.controller", "is not a known controller",
                static_cast<double>(static_cast<int>(k.controller)),
                "Use one of lqdg, lqir, lqr, none.");
  }
  char key[sizeof(ConfigCheck::key)];
  for (std::size_t a = 0; a < static_cast<std::size_t>(kAxisCount); ++a) {
    std::snprintf(key, sizeof key, "control.angle_limit_deg[%zu]", a);
    if (!in_range(c, key, k.angle_limit_deg[a], 0.0, 180.0, true, "deg",
                  "Set the largest |angle setpoint| of this axis (180 on yaw: any heading).")) {
      return false;
    }
    std::snprintf(key, sizeof key, "control.rate_limit_dps[%zu]", a);
    if (!positive(c, key, k.rate_limit_dps[a], "deg/s",
                  "Set how fast the reference may move towards a changed setpoint, e.g. 30.")) {
      return false;
    }
    std::snprintf(key, sizeof key, "control.integral_limit_nm[%zu]", a);
    if (!std::isfinite(k.integral_limit_nm[a]) || !(k.integral_limit_nm[a] >= 0.0)) {
      return fail(c, key, "must be a finite torque >= 0 (N m)", k.integral_limit_nm[a],
                  "Bound the integrator's share of the torque, e.g. 0.5 (0 turns it off).");
    }
  }
  return positive(c, "control.bumpless_tau_s", k.bumpless_tau_s, "s",
                  "Set the decay time of the torque offset after a controller switch, e.g. 0.5.");
}

inline bool validate_mixer(ConfigCheck& c, const RigConfig& cfg) {
  const MixerConfig& m = cfg.mixer;
  const double mean = cfg.rig.omega_mean_rpm;
  if (!std::isfinite(m.omega_min_rpm) || !(m.omega_min_rpm >= 0.0) || !(m.omega_min_rpm < mean)) {
    return fail(c, "mixer.omega_min_rpm", "must be a finite speed in [0, rig.omega_mean_rpm) (rpm)",
                m.omega_min_rpm, "Set the idle speed below the mean so that torque has room.");
  }
  if (!std::isfinite(m.omega_max_rpm) || !(m.omega_max_rpm > mean)) {
    return fail(c, "mixer.omega_max_rpm", "must be a finite speed above rig.omega_mean_rpm (rpm)",
                m.omega_max_rpm, "Set the fastest speed the rotors may be commanded.");
  }
  if (!in_range(c, "mixer.collective_shift_max", m.collective_shift_max, 0.0, 0.9, false, "",
                "Set how far (fraction of Omega_mean^2) the mixer may move the collective.")) {
    return false;
  }
  const double fs = cfg.esc.full_scale_rpm;
  if (!std::isfinite(fs) || !(fs >= m.omega_max_rpm)) {
    return fail(c, "esc.full_scale_rpm", "must be a finite speed >= mixer.omega_max_rpm (rpm)", fs,
                "Set the calibrated rotor speed at raw command 8191.");
  }
  return true;
}

inline bool validate_failsafe(ConfigCheck& c, const RigConfig& cfg) {
  const FailsafeConfig& f = cfg.failsafe;
  const double dt = cfg.loop.period_s;
  if (!std::isfinite(f.ahrs_timeout_s) || !(f.ahrs_timeout_s >= dt) || !(f.ahrs_timeout_s <= 1.0)) {
    return fail(c, "failsafe.ahrs_timeout_s", "must be in [loop.period_s, 1] s", f.ahrs_timeout_s,
                "Set how old the newest AHRS sample may be before the rig fails safe, e.g. 0.02.");
  }
  if (!std::isfinite(f.esc_timeout_s) || !(f.esc_timeout_s >= dt) || !(f.esc_timeout_s <= 10.0)) {
    return fail(c, "failsafe.esc_timeout_s", "must be in [loop.period_s, 10] s", f.esc_timeout_s,
                "Set how long an ESC may be silent before it counts as missing, e.g. 0.1.");
  }
  if (!std::isfinite(f.loop_late_s) || !(f.loop_late_s > dt) || !(f.loop_late_s <= 1.0)) {
    return fail(c, "failsafe.loop_late_s", "must be in (loop.period_s, 1] s", f.loop_late_s,
                "Set the longest tolerated time between two loop steps, e.g. 5 periods.");
  }
  if (!in_range(c, "failsafe.arming_ramp_s", f.arming_ramp_s, 0.0, 60.0, false, "s",
                "Set how long ARMING ramps the rotors from idle to Omega_mean, e.g. 2.")) {
    return false;
  }
  if (!std::isfinite(f.operator_timeout_s) || !(f.operator_timeout_s >= 2.0 * dt) ||
      !(f.operator_timeout_s <= 10.0)) {
    return fail(c, "failsafe.operator_timeout_s", "must be in [2 loop.period_s, 10] s",
                f.operator_timeout_s,
                "Set how long the operator may be silent while armed, e.g. 0.5 (lqdg-cmd hold "
                "sends 10 heartbeats a second).");
  }
  return in_range(c, "failsafe.rest_rate_dps", f.rest_rate_dps, 0.0, 360.0, true, "deg/s",
                  "Set the body rate below which the rig counts as at rest, e.g. 5.");
}

inline bool validate_commands(ConfigCheck& c, const RigConfig& cfg) {
  const CommandConfig& k = cfg.commands;
  return in_range(c, "commands.time_window_s", k.time_window_s, 0.0, 3600.0, true, "s",
                  "Set how far the operator's clock may be from the board's, e.g. 2 (keep both "
                  "synchronized with NTP).") &&
         in_range(c, "commands.max_rate_hz", k.max_rate_hz, 1.0, 100000.0, false, "per s",
                  "Set how many commands a second the firmware checks, e.g. 200.");
}

/// A DroneCAN node ID in [lo, 127] (lo is 1, or 0 where 0 means "any node").
inline bool node_id(ConfigCheck& c, const char* key, int v, int lo, const char* hint) {
  if (v >= lo && v <= 127) return true;
  char what[64];
  std::snprintf(what, sizeof what, "must be a DroneCAN node ID in [%d, 127]", lo);
  return fail(c, key, what, static_cast<double>(v), hint);
}

inline bool validate_can(ConfigCheck& c, const RigConfig& cfg) {
  const CanConfig& b = cfg.can;
  if (!node_id(c, "can.node_id", b.node_id, 1,
               "Set the controller's own node ID, unique on the bus, e.g. 10.") ||
      !node_id(c, "can.ahrs_node_id", b.ahrs_node_id, 1,
               "Set the node ID of the AHRS (its DroneCAN parameters or GUI tool show it).")) {
    return false;
  }
  if (b.ahrs_node_id == b.node_id) {
    return fail(c, "can.ahrs_node_id", "must differ from can.node_id (the controller's own)",
                static_cast<double>(b.ahrs_node_id), "Two nodes cannot share one node ID.");
  }
  char key[sizeof(ConfigCheck::key)];
  for (std::size_t i = 0; i < b.esc_node_ids.size(); ++i) {
    std::snprintf(key, sizeof key, "can.esc_node_ids[%zu]", i);
    const int id = b.esc_node_ids[i];
    if (!node_id(c, key, id, 0, "Set the node ID of the ESC for this rotor, or 0 for any node.")) {
      return false;
    }
    if (id == b.node_id || id == b.ahrs_node_id) {
      return fail(c, key, "must differ from can.node_id and can.ahrs_node_id",
                  static_cast<double>(id), "An ESC cannot share a node ID with another node.");
    }
  }
  if (!positive(c, "can.ahrs_max_rate_dps", b.ahrs_max_rate_dps, "deg/s",
                "Set the AHRS gyro's full scale, e.g. 2000.") ||
      !in_range(c, "can.ahrs_max_norm_error", b.ahrs_max_norm_error, 0.0, 0.5, true, "",
                "Set how far from 1 the quaternion's norm may be, e.g. 0.01.") ||
      !in_range(c, "can.ahrs_max_age_s", b.ahrs_max_age_s, 0.0, 1.0, true, "s",
                "Set how old an AHRS sample may be when it is parsed, e.g. 0.01.")) {
    return false;
  }
  if (b.ahrs_time_base != AhrsTimeBase::reception && b.ahrs_time_base != AhrsTimeBase::message) {
    return fail(c, "can.ahrs_time_base", "is not a known time base",
                static_cast<double>(static_cast<int>(b.ahrs_time_base)),
                "Use reception or message.");
  }
  return true;
}

/// The rig's physical parameters within ranges that span every attitude rig from a 30 g
/// micro quadrotor (I ~ 1.5e-5 kg m^2) to a several-metre frame: a value outside is many orders
/// of magnitude off (a typo, grams for kilograms, rad/s for rpm) and the design would be made
/// for a rig that does not exist. Positivity and finiteness are checked before.
inline bool validate_plausible(ConfigCheck& c, const RigConfig& cfg) {
  const RigParams& p = cfg.rig;
  constexpr const char* kOff = "Check the unit: a value this far off is not a rig.";
  const double inertia_min = std::min({p.ixx, p.iyy, p.izz});
  if (!in_range(c, "rig.ixx", p.ixx, 1e-6, 100.0, false, "kg m^2", kOff) ||
      !in_range(c, "rig.iyy", p.iyy, 1e-6, 100.0, false, "kg m^2", kOff) ||
      !in_range(c, "rig.izz", p.izz, 1e-6, 100.0, false, "kg m^2", kOff)) {
    return false;
  }
  if (!(p.i_rotor < inertia_min)) {
    return fail(c, "rig.i_rotor", "must be below the smallest rig inertia (one rotor cannot be "
                "harder to turn than the whole rig) (kg m^2)", p.i_rotor,
                "Set it to one rotor's inertia with its propeller (paper: 4.4398e-5).");
  }
  return in_range(c, "rig.thrust_coeff", p.thrust_coeff, 1e-10, 1e-2, false, "N s^2/rad^2",
                  kOff) &&
         in_range(c, "rig.drag_coeff", p.drag_coeff, 1e-12, 1e-3, false, "N m s^2/rad^2", kOff) &&
         in_range(c, "rig.omega_mean_rpm", p.omega_mean_rpm, 100.0, 100000.0, false, "rpm",
                  kOff) &&
         in_range(c, "rig.arm_length", p.arm_length, 0.01, 10.0, false, "m", kOff);
}

/// The configured limits within what the rig can do: a limit the rig can never reach would
/// never act, and the ESC command must be fine enough for the speeds the mixer commands.
inline bool validate_authority(ConfigCheck& c, const RigConfig& cfg) {
  char key[sizeof(ConfigCheck::key)];
  char what[160];
  for (int a = 0; a < kAxisCount; ++a) {
    const auto i = static_cast<std::size_t>(a);
    const double authority = axis_torque_authority(cfg, a);
    if (!(cfg.control.integral_limit_nm[i] <= authority)) {
      std::snprintf(key, sizeof key, "control.integral_limit_nm[%zu]", i);
      std::snprintf(what, sizeof what,
                    "must be at most the %.4g N m the rotors can give on %s within the mixer's "
                    "speed limits (a bound above it never binds)",
                    authority, kAxisNames[i]);
      return fail(c, key, what, cfg.control.integral_limit_nm[i],
                  "Lower it, or give the rotors more room (mixer.omega_min_rpm, omega_max_rpm).");
    }
    if (!(cfg.control.rate_limit_dps[i] <= cfg.can.ahrs_max_rate_dps)) {
      std::snprintf(key, sizeof key, "control.rate_limit_dps[%zu]", i);
      return fail(c, key, "must be at most can.ahrs_max_rate_dps (a slew that fast would be "
                  "refused as a broken AHRS sample) (deg/s)",
                  cfg.control.rate_limit_dps[i], "Set the setpoint slew, e.g. 20.");
    }
  }
  const double step_rpm = cfg.esc.full_scale_rpm / kEscRawFullScale;
  const double span_rpm = cfg.mixer.omega_max_rpm - cfg.mixer.omega_min_rpm;
  if (!(step_rpm <= 0.01 * span_rpm)) {
    std::snprintf(what, sizeof what,
                  "gives %.4g rpm per raw command step, more than 1 %% of the mixer's speed range "
                  "(%.4g rpm): the commands would be rounded away (rpm)",
                  step_rpm, span_rpm);
    return fail(c, "esc.full_scale_rpm", what, cfg.esc.full_scale_rpm,
                "Set the calibrated rotor speed at raw command 8191.");
  }
  return true;
}

}  // namespace config_detail

}  // namespace lqdg
