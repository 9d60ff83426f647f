// core_m4f: the float core as a Cortex-M4F firmware would hold it (tools/scripts/cortex-m4f.sh
// compiles and links it with arm-none-eabi-g++ and prints its size): one ControlLoop<float>,
// one DroneCAN ControllerNode<float> (the frame receiver, the AHRS parser, the ESC tracker, the
// RawCommand encoder and its transmit queue) and the AhrsSolution encoder, in static storage.
// The gains are not designed here: on a microcontroller the LoopSetup would come from the
// desktop's design (lqdg-design) in flash, so the Riccati solvers are not part of this image.
// Each entry point is extern "C" and not inlined, so that the sizes are of code that works on
// data it cannot see at compile time, not of what the optimiser could fold away.
#include <array>
#include <cstdint>
#include <optional>

#include "lqdg/control/loop.hpp"
#include "lqdg/dronecan/node.hpp"

namespace {
using S = float;
std::optional<lqdg::ControlLoop<S>> g_loop;
std::optional<lqdg::dronecan::ControllerNode<S>> g_node;
lqdg::LoopSetup<S> g_setup{};
lqdg::LoopInputs<S> g_in{};
lqdg::LoopOutputs<S> g_out{};
std::array<lqdg::dronecan::CanFrame, 13> g_frames{};
}  // namespace

extern "C" {

[[gnu::noinline]] void lqdg_m4f_init(const lqdg::LoopSetup<S>* setup,
                                     const lqdg::dronecan::ControllerNode<S>::Settings* node,
                                     std::uint64_t now_us) {
  g_loop.emplace(*setup);
  g_node.emplace(*node, now_us);
}

// One period: the frames that came in, the attitude into the loop, the ESC command out.
[[gnu::noinline]] int lqdg_m4f_step(std::uint64_t now_us, const lqdg::dronecan::CanFrame* rx,
                                    std::size_t n_rx) {
  for (std::size_t i = 0; i < n_rx; ++i) (void)g_node->on_frame(now_us, rx[i]);
  const auto& att = g_node->attitude();
  g_in.now_us = now_us;
  g_in.ahrs.valid = att.valid;
  g_in.ahrs.angle = att.angle;
  g_in.ahrs.rate = att.rate;
  g_loop->step(g_in, g_out);
  std::array<std::uint16_t, lqdg::dronecan::kEscCount> cmd{};
  for (std::size_t i = 0; i < cmd.size(); ++i) {
    cmd[i] = static_cast<std::uint16_t>(g_out.esc_command[i]);
  }
  return g_node->send_esc_command(cmd) ? 1 : 0;
}

// The AHRS side of the bus (what the bench's AHRS node sends), for the codec's other half.
[[gnu::noinline]] std::size_t lqdg_m4f_encode_solution(const lqdg::dronecan::AhrsSolution* m,
                                                       const lqdg::dronecan::TransferMeta* meta) {
  return lqdg::dronecan::encode_frames(*m, *meta, g_frames);
}

}  // extern "C"

int main() {
  volatile std::uint64_t now = 0;
  lqdg::dronecan::ControllerNode<S>::Settings ns{};
  lqdg_m4f_init(&g_setup, &ns, now);
  lqdg::dronecan::AhrsSolution m{};
  lqdg::dronecan::TransferMeta meta{};
  for (;;) {
    const std::size_t n = lqdg_m4f_encode_solution(&m, &meta);
    now = now + 2000;
    if (lqdg_m4f_step(now, g_frames.data(), n) < 0) break;
  }
  return 0;
}
