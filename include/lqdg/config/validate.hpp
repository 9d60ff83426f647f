// validate(): every value of a RigConfig checked (finite, positive, in range), the first problem
// reported with its dotted TOML key and a sentence saying what to change. Never allocates,
// never throws, so a microcontroller's constexpr configuration gets the same checks as a file.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>

#include "lqdg/base/message.hpp"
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

}  // namespace config_detail

/// Checks every value of `cfg`. Never allocates, never throws; the first problem found is
/// reported with its dotted TOML key. Checks: all values finite; inertias, rotor coefficients,
/// mean rotor speed and arm length > 0; loop.period_s in (0, 0.1]; game and LQR weights: the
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

  const double dt = cfg.loop.period_s;
  if (!std::isfinite(dt) || !(dt > 0.0) || !(dt <= 0.1)) {
    config_detail::fail(c, "loop.period_s", "must be in (0, 0.1] s", dt,
                        "Set it to the fixed control period, e.g. 0.002 for 500 Hz.");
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
      !config_detail::validate_commands(c, cfg)) {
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

}  // namespace config_detail

}  // namespace lqdg
