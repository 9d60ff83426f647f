// lqdg-bench: the flight path. One full loop step (AHRS sample in -> four ESC commands and a
// telemetry record out: health checks, three axis controllers, the mixer, anti-windup), one
// axis controller step, and one mixer allocation. tools/scripts/count-loop-instructions.sh counts the
// instructions of the same code with callgrind, the figure that does not depend on the VM.
#include <benchmark/benchmark.h>

#include "loop_inputs.hpp"
#include "lqdg/config/defaults.hpp"
#include "lqdg/control/mixer.hpp"

namespace {

template <typename S>
void loop_step(benchmark::State& state) {
  static lqdg::bench::ArmedLoop<S> rig;
  if (rig.loop.state() != lqdg::LoopState::armed) state.SkipWithError("loop did not arm");
  for (auto _ : state) {
    rig.loop.step(rig.next(), rig.out);
    benchmark::DoNotOptimize(rig.out.esc_command);
  }
  if (rig.loop.state() != lqdg::LoopState::armed) state.SkipWithError("loop left ARMED");
}

void BM_LoopStep(benchmark::State& state) { loop_step<double>(state); }
BENCHMARK(BM_LoopStep);

void BM_LoopStepFloat(benchmark::State& state) { loop_step<float>(state); }
BENCHMARK(BM_LoopStepFloat);

void BM_ControllerStep(benchmark::State& state) {  // one axis: update + integrate
  static const auto setup = lqdg::make_loop_setup<double>(lqdg::default_rig_config());
  lqdg::AxisController<double> c(setup.gains[0], setup.limits[0], setup.dt, setup.bumpless_tau_s,
                                 lqdg::ControllerKind::lqdg);
  c.reset(0.0, lqdg::ControllerKind::lqdg);
  double angle = 0.01, rate = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(angle);
    benchmark::DoNotOptimize(rate);
    double u = c.update(lqdg::ControllerKind::lqdg, 0.1, angle, rate);
    c.integrate(false, false);
    benchmark::DoNotOptimize(u);
  }
}
BENCHMARK(BM_ControllerStep);

void BM_Mixer(benchmark::State& state) {  // allocation with saturation in the ring
  static const auto p = lqdg::MixerParams<double>::from_config(lqdg::default_rig_config());
  std::array<std::array<double, 3>, 8> demands{{{0.1, -0.2, 0.05}, {0.8, 0.5, 2.0},
                                                {-1.5, 0.2, -0.3}, {0.0, 0.0, 0.0},
                                                {0.3, 0.3, 1.2}, {-0.2, -1.0, 0.4},
                                                {2.0, -2.0, -2.0}, {0.05, 0.01, -0.02}}};
  std::size_t i = 0;
  for (auto _ : state) {
    auto out = lqdg::allocate(p, demands[i++ & 7]);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_Mixer);

}  // namespace
