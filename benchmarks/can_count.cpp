// lqdg-can-count: N DroneCAN operations inside one non-inlined function each, for callgrind:
// tools/scripts/count-can-instructions.sh runs it with --toggle-collect on that function and divides
// the instruction count by N.
//   lqdg-can-count solution-rx|solution-node|raw-tx|raw-pop|guard-tx [N]
//     solution-rx    reassemble + decode one 5-frame ahrs.Solution (what libcanard's figure is)
//     solution-node  the same through ControllerNode::on_frame, with the AHRS parser
//     raw-tx         encode + queue one 4-ESC RawCommand, and the bus popping it
//     raw-pop        queue a prepared frame and pop it (the queue alone, to subtract)
//     guard-tx       the SocketCAN driver's transmit guard (dronecan::TxGuard::offer) on the
//                    5 frames of a Solution, with a write that always succeeds (no system call)
#include <cstdio>
#include <string_view>

#include "can_fixture.hpp"
#include "count_args.hpp"
#include "lqdg/dronecan/tx_guard.hpp"

namespace {

using namespace lqdg;
using namespace lqdg::bench;

[[gnu::noinline]] long lqdg_count_solution_rx(SolutionReceiver& rx, const SolutionStream& s,
                                              long n) {
  dronecan::AhrsSolution m{};
  long ok = 0;
  std::uint64_t t = 1'000'000;
  for (long k = 0; k < n; ++k, t += kAhrsPeriodUs) {
    ok += receive_solution(rx, s, static_cast<std::size_t>(k), t, m) ? 1 : 0;
  }
  return ok;
}

[[gnu::noinline]] long lqdg_count_solution_node(dronecan::ControllerNode<double>& node,
                                                const SolutionStream& s, long n) {
  std::uint64_t t = 1'000'000;
  for (long k = 0; k < n; ++k, t += kAhrsPeriodUs) {
    node.ahrs().reset();  // the stream repeats its timestamp
    for (const dronecan::CanFrame& f : s.frames[static_cast<std::size_t>(k) & 31U]) {
      (void)node.on_frame(t, f.id, f.data.data(), f.len);
    }
  }
  return node.ahrs().counters().accepted;
}

[[gnu::noinline]] long lqdg_count_raw_tx(dronecan::ControllerNode<double>& node, long n) {
  std::array<std::uint16_t, dronecan::kEscCount> cmd{1000, 2000, 3000, 4000};
  long ok = 0;
  for (long k = 0; k < n; ++k) {
    ok += node.send_esc_command(cmd) ? 1 : 0;
    node.tx().pop();
    cmd[0] = static_cast<std::uint16_t>((cmd[0] + 1U) & 0x1FFFU);
  }
  return ok;
}

[[gnu::noinline]] long lqdg_count_raw_pop(dronecan::ControllerNode<double>& node, long n) {
  std::array<dronecan::CanFrame, 1> f{};
  f[0].id = 0x0004060AU;
  f[0].len = 8;
  long ok = 0;
  for (long k = 0; k < n; ++k) {
    ok += node.tx().push(f) ? 1 : 0;
    node.tx().pop();
  }
  return ok;
}

volatile std::uint32_t g_written_id = 0;  // what the fake write "sends"

[[gnu::noinline]] long lqdg_count_guard_tx(dronecan::TxGuard& g, const SolutionStream& s,
                                           long n) {
  long ok = 0;
  auto write = [](const dronecan::CanFrame& f) {
    g_written_id = f.id;
    return dronecan::WriteResult::ok;
  };
  for (long k = 0; k < n; ++k) {
    bool all = true;
    for (const dronecan::CanFrame& f : s.frames[static_cast<std::size_t>(k) & 31U]) {
      all = g.offer(f, 1'000, write) && all;
    }
    ok += all ? 1 : 0;
  }
  return g.counters().transfers_sent == static_cast<std::uint64_t>(n) ? ok : 0;
}

}  // namespace

int main(int argc, char** argv) {
  const auto args = lqdg::bench::count_args(
      argc, argv, "lqdg-can-count",
      {"solution-rx", "solution-node", "raw-tx", "raw-pop", "guard-tx"});
  if (!args) return 2;
  const std::string_view what = args->mode;
  const long n = args->n;
  static const SolutionStream s;
  static SolutionReceiver rx = make_solution_receiver();
  static dronecan::ControllerNode<double> node(node_settings(), 0);
  long ok = 0;
  if (what == "solution-rx") {
    ok = lqdg_count_solution_rx(rx, s, n);
  } else if (what == "solution-node") {
    ok = lqdg_count_solution_node(node, s, n);
  } else if (what == "raw-tx") {
    ok = lqdg_count_raw_tx(node, n);
  } else if (what == "raw-pop") {
    ok = lqdg_count_raw_pop(node, n);
  } else {  // "guard-tx"
    static dronecan::TxGuard guard(10'000);
    ok = lqdg_count_guard_tx(guard, s, n);
  }
  if (ok != n) {
    std::fprintf(stderr, "lqdg-can-count: %.*s succeeded %ld times of %ld\n",
                 static_cast<int>(what.size()), what.data(), ok, n);
    return 1;
  }
  std::printf("%ld x %.*s\n", n, static_cast<int>(what.size()), what.data());
  return 0;
}
