// lqdg-bench: gain synthesis. One rig axis designed from its continuous model at the loop
// period: exact ZOH, the discrete Riccati solve (SDA) and every existence check, as the
// firmware does at start-up. Compare with tools/python/time_scipy_reference.py (scipy's
// solve_discrete_are on the same problem) run on the same machine: tools/scripts/bench-design.sh.
#include <benchmark/benchmark.h>

#include "lqdg/config/defaults.hpp"
#include "lqdg/design/instances.hpp"

namespace {

const lqdg::RigConfig& cfg() {
  static const lqdg::RigConfig c = lqdg::default_rig_config();
  return c;
}

/// Designs `model` at 2 ms in every iteration (ZOH + discrete Riccati + all checks).
template <typename Model>
void design_each_iteration(benchmark::State& state, const Model& model) {
  using S = typename decltype(model.A)::Scalar;
  for (auto _ : state) {
    auto s = lqdg::design_discrete(model, S(0.002));
    benchmark::DoNotOptimize(s);
    if (!s.ok()) state.SkipWithError(s.message.c_str());
  }
}

void BM_DesignRollGame(benchmark::State& state) {  // LQIR-DG
  design_each_iteration(state,
                        lqdg::axis_game_model3<double>(cfg().rig.ixx, cfg().design.game[0]));
}
BENCHMARK(BM_DesignRollGame);

void BM_DesignRollLqir(benchmark::State& state) {  // the same 3-state model, plain LQR
  design_each_iteration(state, lqdg::without_disturbance(lqdg::axis_game_model3<double>(
                                   cfg().rig.ixx, cfg().design.game[0])));
}
BENCHMARK(BM_DesignRollLqir);

void BM_DesignRollLqr(benchmark::State& state) {  // the LQR paper's 2-state baseline
  design_each_iteration(state, lqdg::axis_lqr_model<double>(cfg().rig.ixx, cfg().design.lqr[0]));
}
BENCHMARK(BM_DesignRollLqr);

void BM_ZohRollGame(benchmark::State& state) {  // the discretization alone
  const auto model = lqdg::axis_game_model3<double>(cfg().rig.ixx, cfg().design.game[0]);
  for (auto _ : state) {
    lqdg::RiccatiProblem<double, 3, 1, 1> d;
    benchmark::DoNotOptimize(lqdg::discretize_problem(model, 0.002, d));
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_ZohRollGame);

void BM_SolveRollGameDiscrete(benchmark::State& state) {  // SDA + checks, no ZOH
  const auto model = lqdg::axis_game_model3<double>(cfg().rig.ixx, cfg().design.game[0]);
  lqdg::RiccatiProblem<double, 3, 1, 1> d;
  lqdg::discretize_problem(model, 0.002, d);
  for (auto _ : state) {
    auto s = lqdg::solve_discrete(d);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_SolveRollGameDiscrete);

void BM_DesignRollGameFloat(benchmark::State& state) {  // single precision (Cortex-M4F scalar)
  design_each_iteration(state, lqdg::axis_game_model3<float>(static_cast<float>(cfg().rig.ixx),
                                                             cfg().design.game[0]));
}
BENCHMARK(BM_DesignRollGameFloat);

void BM_DesignRig(benchmark::State& state) {  // 3 axes x {LQIR-DG, LQIR, LQR}
  for (auto _ : state) {
    auto d = lqdg::design_rig<double>(cfg());
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_DesignRig);

void BM_MinScaleRollGame(benchmark::State& state) {  // bisection for the smallest R_d scale
  const auto model = lqdg::axis_game_model3<double>(cfg().rig.ixx, cfg().design.game[0]);
  lqdg::RiccatiProblem<double, 3, 1, 1> d;
  lqdg::discretize_problem(model, 0.002, d);
  for (auto _ : state) {
    auto r = lqdg::min_disturbance_scale(d, lqdg::TimeDomain::discrete);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_MinScaleRollGame);

}  // namespace

BENCHMARK_MAIN();
