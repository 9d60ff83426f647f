// The shipped rig configuration as a constexpr value (config/rig.toml's numbers), for targets
// without a file system and as the reference the file is tested against.
#pragma once

#include <cstddef>

#include "lqdg/config/rig_config.hpp"

namespace lqdg {

/// The configuration shipped in config/rig.toml, as a constexpr value for targets without a
/// file system. tests/host/test_config_toml.cpp checks that the file and this function agree.
///
/// Weights: Bryson's rule (the LQR paper's starting point, design/bryson.hpp), Q_ii = 1/x_i,max²,
/// R = 1/u_max², with the same limits on every axis: rate 0.5 rad/s, angle 0.05 rad,
/// ∫(angle_ref − angle) 0.02 rad s, torque 0.5 N m, so q = [4, 400, 2500], R = 4. R_d = 4R = 16,
/// about twice the smallest admissible R_d of the delay-aware model at 2 ms with 20 ms rotors
/// and 1 ms AHRS latency (6.9–8.4; 4.09–4.12 on the double integrator; lqdg-design rig). The LQR baseline takes the first
/// two weights and the same R. With the 20 deg/s setpoint slew a 10 deg step settles in
/// 0.57–0.70 s with 2.5–5.1 % overshoot depending on axis and controller
/// (tests/control/test_loop_linear.cpp against tools/python/make_loop_reference.py;
/// docs/loop.md), and in under 8 % on the nonlinear SIL plant with rotor lag and sensor
/// latency (docs/sil.md).
/// The paper's own Table 1 weights are shipped as config/paper-table1.toml; their yaw weights
/// (1e-4) give a yaw loop far slower than 3 s.
[[nodiscard]] constexpr RigConfig default_rig_config() {
  RigConfig c{};
  c.rig = RigParams{};  // Table 2 values are the member defaults
  c.loop.period_s = 0.002;
  c.design.augmentation = Augmentation::angle_integral;
  c.design.model = DesignModel::delay_aware;
  c.design.rotor_tau_s = 0.02;
  c.design.sensor_latency_s = 0.001;
  for (std::size_t a = 0; a < static_cast<std::size_t>(kAxisCount); ++a) {
    c.design.game[a] = GameAxisWeights{{4.0, 400.0, 2500.0, 0.0}, 4.0, 16.0};
    c.design.lqr[a] = LqrAxisWeights{{4.0, 400.0}, 4.0};
  }
  c.control = ControlConfig{};
  c.mixer = MixerConfig{};
  c.esc = EscConfig{};
  c.failsafe = FailsafeConfig{};
  c.can = CanConfig{};
  c.commands = CommandConfig{};
  return c;
}

}  // namespace lqdg
