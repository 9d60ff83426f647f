// The Riccati solvers (include/lqdg/design/riccati.hpp) against independent references: the
// LQR paper's published gains, scipy / SLICOT solutions (tests/data/riccati_reference.json,
// tools/python/make_riccati_reference.py), the smallest admissible disturbance scale, the
// game's identity with LQR when E = B, and the refusals: the paper's 4-state augmentation (an
// uncontrollable mode at z = 1, on both axes, through the solvers, as LQIR and through the rig
// design), a game without a saddle point, invalid input. The structure checks on small
// problems: test_structure.cpp.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "lqdg/config/defaults.hpp"
#include "lqdg/design/instances.hpp"
#include "support/paper_roll_axis.hpp"
#include "support/riccati_reference.hpp"

namespace lqdg {
namespace {

using test::DynProblem;
using test::ReferenceCase;
using test::rel_error;
using test::roll_model;

// ---------------------------------------------------------------------------------------------
// The LQR paper, "LQR controller design for quad-rotor helicopters": continuous LQR of the
// double integrator A = [[0,1],[0,0]], B = [0,1]', five (Q, R) pairs, K to 4 decimals.
struct PaperGain {
  double q, r, k1, k2;
};
class LqrPaper : public ::testing::TestWithParam<PaperGain> {};

TEST_P(LqrPaper, ContinuousGainMatchesPublishedValue) {
  const PaperGain g = GetParam();
  LqrProblem<double, 2, 1> p;
  p.A << 0, 1, 0, 0;
  p.B << 0, 1;
  p.Q = g.q * Eigen::Matrix2d::Identity();
  p.R << g.r;
  const auto s = solve_continuous(p);
  ASSERT_TRUE(s.ok()) << s.message.c_str();
  EXPECT_NEAR(s.K(0, 0), g.k1, 5e-5);
  EXPECT_NEAR(s.K(0, 1), g.k2, 5e-5);
  EXPECT_LT(s.residual, 1e-12);
  for (Eigen::Index i = 0; i < 2; ++i) EXPECT_LT(s.closed_loop_eigenvalues()(i).real(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(FivePublishedDesigns, LqrPaper,
                         ::testing::Values(PaperGain{1.0, 1.0, 1.0, 1.7321},
                                           PaperGain{0.5, 1.0, 0.7071, 1.3836},
                                           PaperGain{1.5, 1.0, 1.2247, 1.9873},
                                           PaperGain{1.0, 0.1, 3.1623, 4.0404},
                                           PaperGain{1.0, 0.006, 12.9099, 13.8740}));

// ---------------------------------------------------------------------------------------------
// scipy / SLICOT references: random problems of many sizes and the rig axes.
std::string case_name(const ::testing::TestParamInfo<ReferenceCase>& param_info) {
  std::string n = param_info.param.name;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

class Reference : public ::testing::TestWithParam<ReferenceCase> {};

TEST_P(Reference, MatchesScipyAndSlicot) {
  const ReferenceCase& rc = GetParam();
  TimeDomain time{};
  const DynProblem p = test::solved_problem(rc, time);
  const auto s = solve(p, time);
  ASSERT_TRUE(s.ok()) << to_string(s.status) << ": " << s.message.c_str();
  // The references agree with each other to 1e-9 and have residuals below 1e-9 (the
  // generator checks); near-boundary rig cases lose a few digits in every solver.
  EXPECT_LT(rel_error(s.P, rc.P), 1e-7) << "P =\n" << s.P << "\nreference\n" << rc.P;
  EXPECT_LT(rel_error(s.K, rc.K), 1e-7) << "K = " << s.K << "\nreference " << rc.K;
  if (rc.game) {
    EXPECT_LT(rel_error(s.Kd, rc.Kd), 1e-7) << "Kd = " << s.Kd << " vs " << rc.Kd;
  }
  EXPECT_LT(s.residual, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Cases, Reference, ::testing::ValuesIn(test::reference_cases("cases")),
                         case_name);

class ReferenceGamma : public ::testing::TestWithParam<ReferenceCase> {};

TEST_P(ReferenceGamma, SmallestDisturbanceScaleMatchesBisectionOnScipy) {
  const ReferenceCase& rc = GetParam();
  TimeDomain time{};
  const DynProblem p = test::solved_problem(rc, time);
  const auto r = min_disturbance_scale(p, time, 1e-5);
  ASSERT_EQ(r.status, Status::ok) << r.message.c_str();
  EXPECT_NEAR(r.s_min, rc.s_min, 2e-4 * rc.s_min) << rc.name;
  // And the boundary is real: just above it solves, just below it has no saddle point.
  DynProblem q = p;
  q.Rd = p.Rd * (r.s_min * 1.001);
  EXPECT_TRUE(solve(q, time).ok());
  q.Rd = p.Rd * (r.s_min * 0.999);
  EXPECT_EQ(solve(q, time).status, Status::no_saddle_point);
}

INSTANTIATE_TEST_SUITE_P(Cases, ReferenceGamma,
                         ::testing::ValuesIn(test::reference_cases("gamma")),
                         case_name);

// ---------------------------------------------------------------------------------------------
// Identities.

// With E = B the game is LQR with R_eff = (1/R − 1/R_d)^-1 and K = (R_eff/R) K_lqr(R_eff).
TEST(GameIdentity, EqualsLqrWithEffectiveWeightWhenEEqualsB) {
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 2 + trial % 5;
    DynProblem g;
    g.A.resize(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) g.A(i, j) = 0.5 * nd(rng);
    g.B.resize(n, 1);
    for (int i = 0; i < n; ++i) g.B(i, 0) = nd(rng);
    g.E = g.B;
    g.Q.setIdentity(n, n);
    g.R.setConstant(1, 1, 1.0 + std::abs(nd(rng)));
    g.Rd = g.R;
    // Find the admissible bound first, then play the game at twice it.
    const auto sc = min_disturbance_scale(g, TimeDomain::discrete);
    ASSERT_EQ(sc.status, Status::ok) << sc.message.c_str();
    g.Rd = g.R * (2.0 * sc.s_min);
    const double reff = 1.0 / (1.0 / g.R(0, 0) - 1.0 / g.Rd(0, 0));
    DynProblem l = g;
    l.E.resize(n, 0);
    l.Rd.resize(0, 0);
    l.R.setConstant(1, 1, reff);
    const auto sg = solve_discrete(g);
    const auto sl = solve_discrete(l);
    ASSERT_TRUE(sg.ok()) << sg.message.c_str();
    ASSERT_TRUE(sl.ok()) << sl.message.c_str();
    EXPECT_LT(rel_error(sg.P, sl.P), 1e-10);
    EXPECT_LT(rel_error(sg.K, (reff / g.R(0, 0)) * sl.K), 1e-10);
    EXPECT_LT(rel_error(sg.Kd, (g.R(0, 0) / g.Rd(0, 0)) * sg.K), 1e-10);  // K_d = (R/R_d) K
  }
}

// ---------------------------------------------------------------------------------------------
// Refusals: each ill-posed problem gets its own status and never a gain.

TEST(Refusal, PaperFourStateAugmentationIsNotStabilizable) {
  const auto p = roll_model(Augmentation::paper_4state);
  const auto sd = design_discrete(p, 0.002);
  EXPECT_EQ(sd.status, Status::not_stabilizable) << sd.message.c_str();
  EXPECT_NE(std::string(sd.message.c_str()).find("z = 1"), std::string::npos)
      << sd.message.c_str();
  const auto sc = solve_continuous(p);
  EXPECT_EQ(sc.status, Status::not_stabilizable) << sc.message.c_str();
  // The same holds as plain LQR (LQIR), and through the rig design entry point.
  EXPECT_EQ(design_discrete(without_disturbance(p), 0.002).status, Status::not_stabilizable);
  auto cfg = default_rig_config();
  cfg.design.augmentation = Augmentation::paper_4state;
  for (auto& g : cfg.design.game) g.q[3] = 1.0;
  const auto rig = design_rig<double>(cfg);
  EXPECT_FALSE(rig.ok());
  for (int a = 0; a < kAxisCount; ++a) EXPECT_EQ(rig.lqdg[a].status, Status::not_stabilizable);
}

// The pitch axis of the 4-state model: its uncontrollable mode comes out of the doubling
// iteration at |z| = 1 - 4e-16, which must not pass for a stable closed loop.
TEST(Refusal, PaperFourStatePitchIsNotStabilizable) {
  GameAxisWeights w;
  w.q = {9853.09, 0.12, 0.01, 873.93};
  w.r = 1.0;
  w.rd = 55.0;
  const auto p = axis_game_model<double>(0.03066, Augmentation::paper_4state, w);
  const auto s = design_discrete(p, 0.002);
  EXPECT_EQ(s.status, Status::not_stabilizable) << s.message.c_str();
}

// A relative tolerance below double resolution still ends (iteration cap), near the answer.
TEST(MinScale, ToleranceBelowDoubleResolutionTerminates) {
  auto p = roll_model(Augmentation::angle_integral);
  DynProblem d;
  ASSERT_TRUE(discretize_problem(p, 0.002, d));
  const auto coarse = min_disturbance_scale(d, TimeDomain::discrete, 1e-4);
  const auto fine = min_disturbance_scale(d, TimeDomain::discrete, 1e-20);
  ASSERT_EQ(fine.status, Status::ok);
  EXPECT_NEAR(fine.s_min, coarse.s_min, 1e-4 * coarse.s_min);
  EXPECT_LT(fine.solves, 300);
}

TEST(Refusal, DisturbanceWeightBelowSaddleBoundHasNoSaddlePoint) {
  auto p = roll_model(Augmentation::angle_integral);
  p.Rd(0, 0) = 1.05;  // docs/references.md §7: no saddle point at 2 ms
  const auto s = design_discrete(p, 0.002);
  EXPECT_EQ(s.status, Status::no_saddle_point) << s.message.c_str();
  EXPECT_NE(std::string(s.message.c_str()).find("Increase R_d"), std::string::npos);
  p.Rd(0, 0) = 1.2577;  // the paper's value works at 2 ms ...
  EXPECT_TRUE(design_discrete(p, 0.002).ok());
  EXPECT_TRUE(design_discrete(p, 0.004).ok());
  // ... and is lost above about 4 ms.
  EXPECT_EQ(design_discrete(p, 0.0045).status, Status::no_saddle_point);
  // Continuous time with E = B needs R_d > R.
  p.Rd(0, 0) = 0.99;
  EXPECT_EQ(solve_continuous(p).status, Status::no_saddle_point);
}

TEST(Refusal, InvalidInputsAreNamed) {
  const auto base = roll_model(Augmentation::angle_integral);
  const auto expect_invalid = [](const DynProblem& p, const char* needle) {
    for (TimeDomain t : {TimeDomain::discrete, TimeDomain::continuous}) {
      const auto s = solve(p, t);
      EXPECT_EQ(s.status, Status::invalid_input) << s.message.c_str();
      EXPECT_NE(std::string(s.message.c_str()).find(needle), std::string::npos)
          << s.message.c_str();
    }
  };
  DynProblem p = base;
  p.Q(0, 1) = 1.0;  // not symmetric
  expect_invalid(p, "Q must be symmetric");
  p = base;
  p.R(0, 0) = 0.0;
  expect_invalid(p, "R must be positive definite");
  p = base;
  p.R(0, 0) = -1.0;
  expect_invalid(p, "R must be positive definite");
  p = base;
  p.Rd(0, 0) = 0.0;
  expect_invalid(p, "Rd must be positive definite");
  p = base;
  p.Q(2, 2) = -1.0;
  expect_invalid(p, "Q must be positive semidefinite");
  p = base;
  p.A(1, 1) = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(p, "NaN");
  p = base;
  p.B.resize(2, 1);
  p.B << 1, 0;
  expect_invalid(p, "B must be 3x");
  p = base;
  p.A.resize(3, 2);
  expect_invalid(p, "A must be square");
  p = base;
  p.Q.resize(2, 2);
  p.Q.setIdentity();
  expect_invalid(p, "Q must be 3x3");
  p = base;
  p.Rd.resize(2, 2);
  p.Rd.setIdentity();
  expect_invalid(p, "Rd must be 1x1");
  // A bad loop period.
  EXPECT_EQ(design_discrete(base, 0.0).status, Status::invalid_input);
  EXPECT_EQ(design_discrete(base, -0.002).status, Status::invalid_input);
  EXPECT_EQ(design_discrete(base, std::numeric_limits<double>::infinity()).status,
            Status::invalid_input);
}

}  // namespace
}  // namespace lqdg
