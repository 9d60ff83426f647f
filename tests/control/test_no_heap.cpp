// The solvers allocate nothing: Eigen's runtime malloc assertion is armed around every design
// call (EIGEN_RUNTIME_NO_MALLOC, assertions on for this file), and independently every call
// to the global operator new / malloc-family through it is counted.
#define EIGEN_RUNTIME_NO_MALLOC 1
#undef NDEBUG
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

// Deliberately not design_instances.hpp: the solvers must be instantiated here, with the
// malloc assertion compiled in.
#include "lqdg/config/defaults.hpp"
#include "lqdg/design/axis_design.hpp"
#include "lqdg/control/loop.hpp"
#include "lqdg/control/loop_setup.hpp"
#include "lqdg/design/riccati.hpp"

// The single-precision setup comes from lqdg::design_instances (compiled without the Eigen
// assertion, but the counting operator new below sees its allocations all the same):
// instantiating the float solvers here as well would double this file's compile time.
extern template lqdg::LoopSetup<float> lqdg::make_loop_setup<float>(const lqdg::RigConfig&);

// Every operator new call on a thread is counted (alloc_counter.hpp).
#include "support/alloc_counter.hpp"

namespace lqdg {
namespace {

/// Runs f with Eigen's heap guard armed and returns how many operator-new calls it made.
template <typename F>
long allocations_during(F&& f) {
  const long before = lqdg_test::thread_allocations();
  Eigen::internal::set_is_malloc_allowed(false);
  f();
  Eigen::internal::set_is_malloc_allowed(true);
  return lqdg_test::thread_allocations() - before;
}

TEST(NoHeap, CounterSeesAnAllocation) {
  // The counting hook works: a std::vector does allocate (so the zeros below mean something).
  const long n = allocations_during([] {
    std::vector<int> v(16);
    v[3] = 1;
    EXPECT_EQ(v[3], 1);
  });
  EXPECT_GE(n, 1);
}

TEST(NoHeap, FixedSizeRigAxisDesign) {
  const RigConfig cfg = default_rig_config();
  RiccatiSolution<double, 3, 1, 1> game;
  RiccatiSolution<double, 3, 1, 0> lqir;
  RiccatiSolution<double, 2, 1, 0> lqr;
  ScaleResult<double> scale;
  const long n = allocations_during([&] {
    const auto model = axis_game_model3<double>(cfg.rig.ixx, cfg.design.game[0]);
    game = design_discrete(model, 0.002);
    lqir = design_discrete(without_disturbance(model), 0.002);
    lqr = design_discrete(axis_lqr_model<double>(cfg.rig.ixx, cfg.design.lqr[0]), 0.002);
    RiccatiProblem<double, 3, 1, 1> disc;
    ASSERT_TRUE(discretize_problem(model, 0.002, disc));
    scale = min_disturbance_scale(disc, TimeDomain::discrete);
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(game.ok()) << game.message.c_str();
  EXPECT_TRUE(lqir.ok());
  EXPECT_TRUE(lqr.ok());
  EXPECT_EQ(scale.status, Status::ok);
}

TEST(NoHeap, WholeRigDesignAndContinuousAndRefusals) {
  RigConfig cfg = default_rig_config();
  RigDesign<double> rig;
  const long n = allocations_during([&] { rig = design_rig<double>(cfg, true); });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(rig.ok());

  // The failure paths (structural diagnosis) are heap-free too.
  cfg.design.augmentation = Augmentation::paper_4state;
  for (auto& g : cfg.design.game) g.q[3] = 1.0;
  const long m = allocations_during([&] { rig = design_rig<double>(cfg); });
  EXPECT_EQ(m, 0);
  EXPECT_EQ(rig.lqdg[0].status, Status::not_stabilizable);

  const auto model = axis_game_model3<double>(0.02839, default_rig_config().design.game[0]);
  RiccatiSolution<double, 3, 1, 1> cont;
  const long c = allocations_during([&] { cont = solve_continuous(model); });
  EXPECT_EQ(c, 0);
  EXPECT_TRUE(cont.ok());
}

TEST(NoHeap, BoundedDynamicTwelveStates) {
  // The tools' instantiation at the largest size: 12 states, 4 inputs, 4 disturbances.
  RiccatiProblem<double, Dyn, Dyn, Dyn> p;
  const int n = 12, m = 4, d = 4;
  p.A.setZero(n, n);
  for (int i = 0; i + 1 < n; ++i) p.A(i + 1, i) = 0.1;
  for (int i = 0; i < n; ++i) p.A(i, i) = 1.0 + 0.01 * i;
  p.B.setZero(n, m);
  p.E.setZero(n, d);
  for (int j = 0; j < m; ++j) p.B(3 * j, j) = 1.0;
  for (int j = 0; j < d; ++j) p.E(3 * j + 1, j) = 0.2;
  p.Q.setIdentity(n, n);
  p.R.setIdentity(m, m);
  p.Rd.setIdentity(d, d);
  p.Rd *= 1e4;  // well above the saddle-point bound of this problem
  RiccatiSolution<double, Dyn, Dyn, Dyn> s, sc;
  const long k = allocations_during([&] {
    s = solve_discrete(p);
    sc = solve_continuous(p);
  });
  EXPECT_EQ(k, 0);
  EXPECT_TRUE(s.ok()) << s.message.c_str();
  EXPECT_TRUE(sc.ok()) << sc.message.c_str();
}

/// Flies a loop through every path of step(): arming, the ramp, all controllers and switches
/// between them, yaw across ±180 deg, saturation, failsafes (an ESC error, the operator lost),
/// a refused arm, disarm, reset, re-arm.
template <typename S>
void fly_every_path(ControlLoop<S>& loop, int steps) {
  LoopInputs<S> in;
  LoopOutputs<S> out;
  for (auto& e : in.esc) e.seen = true;
  for (int k = 0; k < steps; ++k) {
    in.now_us = 2000ULL * static_cast<std::uint64_t>(k + 1);
    in.ahrs.valid = true;
    in.ahrs.t_us = in.now_us;
    const S phase = static_cast<S>(k) * S(0.003);
    in.ahrs.angle = {S(0.2) * std::sin(phase), S(-0.1) * std::cos(phase), S(3.1) + S(0.1) * std::sin(phase)};
    in.ahrs.angle[2] = wrap_pi(in.ahrs.angle[2]);
    // Rates under failsafe.rest_rate_dps (5 deg/s), so the arms are accepted.
    in.ahrs.rate = {S(0.05) * std::cos(phase), S(0.04), S(-0.06)};
    in.command.setpoint = {S(k % 4000 < 2000 ? 0.5 : -0.5), S(0.1), S(-3.1)};
    in.command.controller = static_cast<ControllerKind>((k / 700) % 4);
    for (auto& e : in.esc) e.last_us = in.now_us;
    in.esc[1].error = (k % 5000) == 4000;
    // FAILSAFE at 4000; a disarm (it stays latched) and an arm (refused) after it; the reset
    // at 4200 leaves it; the next arm flies again. Heartbeats every 0.1 s, with a gap at
    // 2500..3100 in the first cycle: operator_lost.
    in.command.request = (k % 5000) == 1      ? Request::arm
                         : (k % 5000) == 4100 ? Request::disarm
                         : (k % 5000) == 4150 ? Request::arm
                         : (k % 5000) == 4200 ? Request::reset
                                              : Request::none;
    in.command.heartbeat = k % 50 == 0 && !(k >= 2500 && k < 3100);
    loop.step(in, out);
  }
}

TEST(NoHeap, LoopSetupAndManyThousandLoopSteps) {
  // The counting operator new sees every allocation, Eigen or not; the loop must make none,
  // neither at start-up (design of all gains) nor in step().
  LoopSetup<double> setup;
  const long s = allocations_during([&] { setup = make_loop_setup<double>(default_rig_config()); });
  EXPECT_EQ(s, 0);
  ASSERT_TRUE(setup.gains_ok) << setup.reason.c_str();
  ControlLoop<double> loop(setup);
  const long n = allocations_during([&] { fly_every_path(loop, 23000); });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(loop.state(), LoopState::armed);  // the run did fly (armed again at step 21001)
}

TEST(NoHeap, FloatLoop) {
  LoopSetup<float> setup;
  const long s = allocations_during([&] { setup = make_loop_setup<float>(default_rig_config()); });
  EXPECT_EQ(s, 0);
  ASSERT_TRUE(setup.gains_ok) << setup.reason.c_str();
  ControlLoop<float> loop(setup);
  const long n = allocations_during([&] { fly_every_path(loop, 20000); });
  EXPECT_EQ(n, 0);
}

}  // namespace
}  // namespace lqdg
