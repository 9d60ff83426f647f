// Test harness: the control loop closed around the linear design model of the rig.
//
// Per axis the plant is the double integrator the gains were designed for, stepped exactly
// (ZOH) over each period, driven by the torque the ESC commands actually produce (rotor
// speed = esc_speed(command), torque = the paper's forward mixing) plus a disturbance torque.
// The AHRS sample is the plant state at the step, the ESCs report every step.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "lqdg/config/defaults.hpp"
#include "lqdg/control/loop.hpp"

namespace lqdg::test {

template <typename S>
struct LinearRig {
  explicit LinearRig(const LoopSetup<S>& s, const RigConfig& cfg = default_rig_config())
      : loop(s), setup(s),
        inertia{cfg.rig.ixx, cfg.rig.iyy, cfg.rig.izz} {
    in.command.controller = s.initial_controller;
    in.command.heartbeat = true;  // an operator who is always there (the watchdog's tests clear it)
    for (auto& e : in.esc) e.seen = true;
  }

  /// One period: sample, loop step, plant update. `d` is the disturbance torque (N m).
  void step() {
    in.now_us = t_us;
    in.ahrs.valid = true;
    in.ahrs.t_us = t_us;
    for (int a = 0; a < kAxisCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      in.ahrs.angle[i] = static_cast<S>(angle[i]);
      in.ahrs.rate[i] = static_cast<S>(rate[i]);
    }
    for (auto& e : in.esc) e.last_us = t_us;
    if (before_step) before_step(*this);
    loop.step(in, out);
    in.command.request = Request::none;  // a request acts once
    std::array<S, kRotorCount> w{};
    for (int r = 0; r < kRotorCount; ++r) {
      w[static_cast<std::size_t>(r)] = esc_speed(setup.mixer, out.esc_command[static_cast<std::size_t>(r)]);
    }
    const auto u = torques_from_speeds(setup.mixer, w);
    const double dt = static_cast<double>(setup.dt);
    for (int a = 0; a < kAxisCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      const double tau = static_cast<double>(u[i]) + disturbance[i];
      angle[i] += rate[i] * dt + tau / (2 * inertia[i]) * dt * dt;
      rate[i] += tau / inertia[i] * dt;
    }
    t_us += period_us();
  }

  [[nodiscard]] std::uint64_t period_us() const {
    return static_cast<std::uint64_t>(static_cast<double>(setup.dt) * 1e6 + 0.5);
  }
  [[nodiscard]] double t() const { return static_cast<double>(t_us) * 1e-6; }

  /// Arms and runs until ARMED (or `max_steps`).
  /// The arm interlock wants the operator heard on a step before the arm: one step with the
  /// heartbeat comes first.
  bool arm(int max_steps = 5000) {
    step();
    in.command.request = Request::arm;
    for (int k = 0; k < max_steps; ++k) {
      step();
      if (loop.state() == LoopState::armed) return true;
    }
    return false;
  }

  ControlLoop<S> loop;
  LoopSetup<S> setup;
  LoopInputs<S> in{};
  LoopOutputs<S> out{};
  std::array<double, kAxisCount> inertia;
  std::array<double, kAxisCount> angle{}, rate{}, disturbance{};
  std::uint64_t t_us = 1'000'000;
  std::function<void(LinearRig&)> before_step;  ///< lets a test corrupt the inputs
};

/// Settling time (2 % band) and overshoot (%) of `angle(t)` for a step of size `target`.
struct StepMetrics {
  double settling_time_s = 0;
  double overshoot_pct = 0;
};

inline StepMetrics step_metrics(const std::vector<double>& angle, double dt, double target) {
  StepMetrics m;
  std::size_t last_outside = 0;
  bool any_outside = false;
  double peak = 0;
  for (std::size_t k = 0; k < angle.size(); ++k) {
    if (std::abs(angle[k] - target) > 0.02 * std::abs(target)) {
      last_outside = k;
      any_outside = true;
    }
    peak = std::max(peak, angle[k] / target);
  }
  m.settling_time_s = any_outside ? static_cast<double>(last_outside + 1) * dt : 0.0;
  m.overshoot_pct = std::max(0.0, (peak - 1.0) * 100.0);
  return m;
}

}  // namespace lqdg::test
