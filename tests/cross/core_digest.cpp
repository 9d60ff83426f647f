// core_digest: runs the header-only core in float — the Cortex-M4F / embedded configuration —
// and prints what it computed, one "name value" per line, so that the same program built for
// another architecture can be compared with the host's (tests/cross/compare_digest.sh, the aarch64-core preset): the gains
// designed at start-up (make_loop_setup: ZOH, the discrete game and LQR Riccati solutions),
// 3 s of the control loop holding a 5.7° roll tilt, and a DroneCAN round trip (an
// ahrs.Solution through the controller node, a fixed RawCommand out of it).
// Only the core: Eigen and the C++ standard library.
#include <cstdio>

#include "lqdg/config/defaults.hpp"
#include "lqdg/dronecan/node.hpp"
#include "lqdg/control/loop_setup.hpp"

namespace {

void line(const char* name, double v) { std::printf("%s %.9e\n", name, v); }

}  // namespace

int main() {
  using S = float;
  const lqdg::RigConfig cfg = lqdg::default_rig_config();
  const lqdg::LoopSetup<S> setup = lqdg::make_loop_setup<S>(cfg);
  if (!setup.gains_ok) {
    std::printf("gains_ok 0 %s\n", setup.reason.c_str());
    return 1;
  }
  line("gains_ok", 1.0);

  // The loop: AHRS fresh every step at a constant tilt, four ESCs alive, armed at step 10.
  lqdg::ControlLoop<S> loop(setup);
  lqdg::LoopInputs<S> in{};
  lqdg::LoopOutputs<S> out{};
  const auto dt_us = static_cast<std::uint64_t>(cfg.loop.period_s * 1e6 + 0.5);
  for (std::uint64_t k = 0; k < 1500; ++k) {
    in.now_us = 1'000'000 + k * dt_us;
    in.ahrs.valid = true;
    in.ahrs.t_us = in.now_us;
    in.ahrs.angle = {S(0.1), S(-0.05), S(0.02)};
    in.ahrs.rate = {S(0), S(0), S(0)};
    for (auto& e : in.esc) {
      e.seen = true;
      e.last_us = in.now_us;
    }
    in.command.request = k == 10 ? lqdg::Request::arm : lqdg::Request::none;
    in.command.heartbeat = k % 50 == 0;  // the operator watchdog fed every 0.1 s
    loop.step(in, out);
  }
  line("loop_state", static_cast<double>(out.telemetry.state));
  const char* axes[3] = {"roll", "pitch", "yaw"};
  char name[64];
  for (std::size_t a = 0; a < 3; ++a) {
    std::snprintf(name, sizeof name, "integrator_%s", axes[a]);
    line(name, out.telemetry.integrator[a]);
    std::snprintf(name, sizeof name, "torque_%s", axes[a]);
    line(name, out.telemetry.torque[a]);
  }
  for (std::size_t i = 0; i < 4; ++i) {
    std::snprintf(name, sizeof name, "esc_command_%zu", i);
    line(name, out.esc_command[i]);
  }

  // DroneCAN: a Solution from the AHRS node through the controller node.
  lqdg::dronecan::ControllerNode<S>::Settings ns{};
  ns.ahrs.node_id = 20;
  lqdg::dronecan::ControllerNode<S> node(ns, 0);
  lqdg::dronecan::AhrsSolution m{};
  m.timestamp_usec = 1'000'000;
  m.orientation_xyzw = {0.0499792F, 0.0249896F, 0.0012497F, 0.9984373F};
  m.angular_velocity = {0.1F, -0.05F, 0.02F};
  m.linear_acceleration = {0.0F, 0.0F, -9.81F};
  lqdg::dronecan::TransferMeta meta{};
  meta.priority = 8;
  meta.source = 20;
  std::array<lqdg::dronecan::CanFrame, 13> frames{};
  const std::size_t n = lqdg::dronecan::encode_frames(m, meta, frames);
  line("solution_frames", static_cast<double>(n));
  for (std::size_t i = 0; i < n; ++i) (void)node.on_frame(2'000'000, frames[i]);
  const auto& att = node.attitude();
  line("ahrs_valid", att.valid ? 1.0 : 0.0);
  for (std::size_t a = 0; a < 3; ++a) {
    std::snprintf(name, sizeof name, "ahrs_angle_%s", axes[a]);
    line(name, att.angle[a]);
    std::snprintf(name, sizeof name, "ahrs_rate_%s", axes[a]);
    line(name, att.rate[a]);
  }
  (void)node.send_esc_command({1000, 2000, 3000, 4000});
  const lqdg::dronecan::CanFrame* f = node.tx().front();
  if (f == nullptr) return 1;
  line("raw_command_id", static_cast<double>(f->id));
  for (std::size_t i = 0; i < f->len; ++i) {
    std::snprintf(name, sizeof name, "raw_command_byte_%zu", i);
    line(name, f->data[i]);
  }
  return 0;
}
