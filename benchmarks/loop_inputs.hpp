// Shared by lqdg-bench and lqdg-loop-count: an armed loop and a ring of realistic inputs
// (the rig holding level under sensor noise, with a setpoint change on every axis and yaw near
// ±180 deg), precomputed so that the measured code is the loop step and nothing else.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <random>

#include "lqdg/config/defaults.hpp"
#include "lqdg/control/loop_instances.hpp"
#include "lqdg/control/loop.hpp"

namespace lqdg::bench {

inline constexpr int kInputRing = 256;

template <typename S>
struct ArmedLoop {
  ArmedLoop() : setup(make_loop_setup<S>(default_rig_config())), loop(setup) {
    std::mt19937 rng(1);
    std::normal_distribution<double> noise(0.0, 0.002);
    for (int k = 0; k < kInputRing; ++k) {
      LoopInputs<S>& in = inputs[static_cast<std::size_t>(k)];
      for (auto& e : in.esc) e.seen = true;
      in.command.controller = ControllerKind::lqdg;
      in.command.setpoint = {S(k < kInputRing / 2 ? 0.1 : -0.1), S(0.05), S(3.1)};
      in.command.heartbeat = true;  // the operator watchdog fed every step
      in.ahrs.valid = true;
      for (int a = 0; a < kAxisCount; ++a) {
        in.ahrs.angle[static_cast<std::size_t>(a)] = static_cast<S>(0.02 * std::sin(0.05 * k) + noise(rng));
        in.ahrs.rate[static_cast<std::size_t>(a)] = static_cast<S>(0.1 * std::cos(0.05 * k) + noise(rng));
      }
      in.ahrs.angle[2] = static_cast<S>(3.1 + noise(rng));
    }
    // Arm and ramp up on healthy inputs so that every measured step is an ARMED step.
    // The arm's step sees the rig at rest (failsafe.rest_rate_dps), as a real arm does.
    for (int k = 0; loop.state() != LoopState::armed && k < 100000; ++k) {
      LoopInputs<S> in = next();
      if (k == 1) {
        in.command.request = Request::arm;
        in.ahrs.rate = {};
      }
      loop.step(in, out);
    }
  }

  /// The next input of the ring, stamped with the next period's time.
  LoopInputs<S>& next() {
    LoopInputs<S>& in = inputs[static_cast<std::size_t>(cursor++ % kInputRing)];
    now_us += 2000;
    in.now_us = now_us;
    in.ahrs.t_us = now_us;
    for (auto& e : in.esc) e.last_us = now_us;
    return in;
  }

  LoopSetup<S> setup;
  ControlLoop<S> loop;
  std::array<LoopInputs<S>, kInputRing> inputs{};
  LoopOutputs<S> out{};
  std::uint64_t now_us = 1'000'000;
  std::uint32_t cursor = 0;
};

}  // namespace lqdg::bench
