// DroneCAN benchmarks (issue 4): frames per second through the receive path and the send path.
//   BM_SolutionRx       reassemble one 5-frame ahrs.Solution and decode it (libcanard's job)
//   BM_SolutionRxNode   the same through ControllerNode::on_frame: + AHRS parser (checks,
//                       quaternion -> ZYX angles)
//   BM_RawCommandTx     encode one 4-ESC RawCommand and queue it (+ the bus taking it)
// Instruction counts of the same code: tools/scripts/count-can-instructions.sh.
#include <benchmark/benchmark.h>

#include "can_fixture.hpp"

namespace {

using namespace lqdg;
using namespace lqdg::bench;

void BM_SolutionRx(benchmark::State& state) {
  const SolutionStream s;
  SolutionReceiver rx = make_solution_receiver();
  dronecan::AhrsSolution m{};
  std::uint64_t t = 1'000'000;
  std::size_t k = 0, bad = 0;
  for (auto _ : state) {
    bad += receive_solution(rx, s, k++, t, m) ? 0U : 1U;
    benchmark::DoNotOptimize(m);
    t += kAhrsPeriodUs;
  }
  if (bad != 0 || !s.ok) state.SkipWithError("a Solution did not decode");
  state.counters["frames/s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * SolutionStream::kFrames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SolutionRx);

void BM_SolutionRxNode(benchmark::State& state) {
  const SolutionStream s;
  dronecan::ControllerNode<double> node(node_settings(), 0);  // fresh for every run
  std::uint64_t t = 1'000'000;
  std::size_t k = 0;
  const std::uint32_t before = node.ahrs().counters().accepted;
  for (auto _ : state) {
    node.ahrs().reset();  // the stream repeats its timestamp; the parser would refuse it
    for (const dronecan::CanFrame& f : s.frames[k++ & 31U]) {
      benchmark::DoNotOptimize(node.on_frame(t, f.id, f.data.data(), f.len));
    }
    t += kAhrsPeriodUs;
  }
  if (static_cast<std::int64_t>(node.ahrs().counters().accepted - before) != state.iterations()) {
    state.SkipWithError("a Solution was refused");
  }
  state.counters["frames/s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * SolutionStream::kFrames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SolutionRxNode);

void BM_RawCommandTx(benchmark::State& state) {
  dronecan::ControllerNode<double> node(node_settings(), 0);  // fresh for every run
  std::array<std::uint16_t, dronecan::kEscCount> cmd{1000, 2000, 3000, 4000};
  std::size_t refused = 0;
  for (auto _ : state) {
    refused += node.send_esc_command(cmd) ? 0U : 1U;
    benchmark::DoNotOptimize(node.tx().front());
    node.tx().pop();
    cmd[0] = static_cast<std::uint16_t>((cmd[0] + 1U) & 0x1FFFU);
  }
  if (refused != 0) state.SkipWithError("the TX queue refused a command");
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RawCommandTx);

}  // namespace
