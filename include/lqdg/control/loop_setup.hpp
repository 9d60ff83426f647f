// Start-up of the control loop: configuration -> designed gains -> LoopSetup.
//
// Runs once, before the loop starts (bounded time, no heap: the Riccati solvers are
// allocation-free). A configuration that fails validate(), or whose design has no valid gain
// (not stabilizable, no saddle point at this loop period, ...), still gives a LoopSetup, with
// gains_ok = false and the reason: the loop then refuses to arm and says why, and a program
// can print the reason and stop. No gain of a refused design reaches the loop (all zero).
#pragma once

#include <cmath>
#include <cstdint>

#include "lqdg/base/message.hpp"
#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg/config/validate.hpp"
#include "lqdg/control/loop.hpp"
#include "lqdg/design/axis_design.hpp"

namespace lqdg {

static_assert(kEscRawMax == kEscRawFullScale, "validate() checks the mixer's raw command scale");

namespace setup_detail {

template <typename Sol>
bool record_design(const Sol& sol, const char* axis, const char* controller, Message& reason) {
  if (sol.ok()) return true;
  reason.set("the %s %s design failed (%s): %s", axis, controller, to_string(sol.status),
             sol.message.c_str());
  return false;
}

}  // namespace setup_detail

/// Builds everything the loop needs from `cfg`. Check `gains_ok` (and `reason`).
template <typename S>
LoopSetup<S> make_loop_setup(const RigConfig& cfg) {
  LoopSetup<S> s;
  const ConfigCheck check = validate(cfg);
  if (!check.ok) {
    s.reason.set("configuration value %s %s", check.key, check.reason.c_str());
    return s;
  }
  s.dt = static_cast<S>(cfg.loop.period_s);
  s.period_us = static_cast<std::uint64_t>(std::llround(cfg.loop.period_s * 1e6));
  s.mixer = MixerParams<S>::from_config(cfg);
  s.bumpless_tau_s = static_cast<S>(cfg.control.bumpless_tau_s);
  s.initial_controller = cfg.control.controller;
  const auto to_us = [](double seconds) {
    return static_cast<std::uint64_t>(std::llround(seconds * 1e6));
  };
  s.ahrs_timeout_us = to_us(cfg.failsafe.ahrs_timeout_s);
  s.esc_timeout_us = to_us(cfg.failsafe.esc_timeout_s);
  s.loop_late_us = to_us(cfg.failsafe.loop_late_s);
  s.operator_timeout_us = to_us(cfg.failsafe.operator_timeout_s);
  s.rest_rate = static_cast<S>(cfg.failsafe.rest_rate_dps * kRadPerDeg);
  s.arming_steps =
      static_cast<std::uint32_t>(std::ceil(cfg.failsafe.arming_ramp_s / cfg.loop.period_s - 1e-9));
  for (int a = 0; a < kAxisCount; ++a) {
    const auto i = static_cast<std::size_t>(a);
    AxisLimits<S>& l = s.limits[i];
    l.wraps = static_cast<Axis>(a) == Axis::yaw;
    l.angle_limit = static_cast<S>(cfg.control.angle_limit_deg[i] * kRadPerDeg);
    l.rate_limit = static_cast<S>(cfg.control.rate_limit_dps[i] * kRadPerDeg);
    l.integral_limit = static_cast<S>(cfg.control.integral_limit_nm[i]);
  }

  const RigDesign<S> d = design_rig<S>(cfg);
  bool ok = true;
  for (int a = 0; a < kAxisCount && ok; ++a) {
    const char* axis = kAxisNames[static_cast<std::size_t>(a)];
    ok = setup_detail::record_design(d.lqdg[a], axis, "LQIR-DG", s.reason) &&
         setup_detail::record_design(d.lqir[a], axis, "LQIR", s.reason) &&
         setup_detail::record_design(d.lqr[a], axis, "LQR", s.reason);
    if (ok && d.model == DesignModel::delay_aware) {
      const DelayAxisDesign& da = d.delay[static_cast<std::size_t>(a)];
      ok = setup_detail::record_design(da.lqdg, axis, "delay-aware LQIR-DG", s.reason) &&
           setup_detail::record_design(da.lqir, axis, "delay-aware LQIR", s.reason) &&
           setup_detail::record_design(da.lqr, axis, "delay-aware LQR", s.reason);
    }
  }
  if (!ok) return s;  // every gain stays zero

  for (int a = 0; a < kAxisCount; ++a) {
    const auto i = static_cast<std::size_t>(a);
    AxisGains<S>& g = s.gains[i];
    if (d.model == DesignModel::delay_aware) {
      // [rate, angle, z, T, h..] for the integrating designs, [rate, angle, T, h..] for LQR:
      // the LQR gain moves up one place past the integrator's (empty) entry.
      const DelayAxisDesign& da = d.delay[i];
      const auto n = static_cast<std::size_t>(da.lqdg.K.cols());
      for (std::size_t j = 0; j < n && j < g.lqdg.size(); ++j) {
        g.lqdg[j] = static_cast<S>(da.lqdg.K(0, static_cast<Eigen::Index>(j)));
        g.lqir[j] = static_cast<S>(da.lqir.K(0, static_cast<Eigen::Index>(j)));
      }
      const auto nl = static_cast<std::size_t>(da.lqr.K.cols());
      for (std::size_t j = 0; j < nl && j + 1 < g.lqr.size(); ++j)
        g.lqr[j < 2 ? j : j + 1] = static_cast<S>(da.lqr.K(0, static_cast<Eigen::Index>(j)));
      g.history = da.row.steps;
      g.torque_a = static_cast<S>(da.row.a);
      g.torque_recent = static_cast<S>(da.row.b_recent);
      g.torque_old = static_cast<S>(da.row.b_old);
    } else {
      for (int j = 0; j < 3; ++j) {
        g.lqdg[static_cast<std::size_t>(j)] = d.lqdg[a].K(0, j);
        g.lqir[static_cast<std::size_t>(j)] = d.lqir[a].K(0, j);
      }
      g.lqr[0] = d.lqr[a].K(0, 0);
      g.lqr[1] = d.lqr[a].K(0, 1);
    }
    // The integrator row of the model the gains were designed for.
    const auto model = axis_game_model3<S>(static_cast<S>(cfg.rig.inertia(static_cast<Axis>(a))),
                                           cfg.design.game[i]);
    RiccatiProblem<S, 3, 1, 1> disc;
    if (!discretize_problem(model, s.dt, disc)) {
      s.reason.set("the %s model could not be discretized at loop.period_s = %g s", kAxisNames[i],
                   cfg.loop.period_s);
      s.gains = {};
      return s;
    }
    g.i_rate = disc.A(2, 0);
    g.i_angle = disc.A(2, 1);  // (the torque term disc.B(2, 0) is left out: controller.hpp)
  }
  s.gains_ok = true;
  return s;
}

}  // namespace lqdg
