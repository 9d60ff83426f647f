// The structural existence checks (include/lqdg/design/structure.hpp) as the solvers report
// them: an unstable mode out of reach of B is not stabilizable, an unweighted one is not
// detectable, and a stable unreachable mode or a tiny weight is fine. The paper's 4-state
// augmentation, refused for the same reason: test_axis_design.cpp.
#include <gtest/gtest.h>

#include "lqdg/design/instances.hpp"

namespace lqdg {
namespace {

// ---------------------------------------------------------------------------------------------
// Refusals: each ill-posed problem gets its own status and never a gain.

TEST(Refusal, UnstableModeOutOfReachOfBIsNotStabilizable) {
  LqrProblem<double, 3, 1> p;
  p.A << 1.2, 0, 0, 0, 0.5, 1, 0, 0, 0.3;  // mode 1.2 decoupled from the input
  p.B << 0, 0, 1;
  p.Q.setIdentity();
  p.R << 1;
  const auto s = solve_discrete(p);
  EXPECT_EQ(s.status, Status::not_stabilizable) << s.message.c_str();
  // A stable unreachable mode is fine.
  p.A(0, 0) = 0.9;
  EXPECT_TRUE(solve_discrete(p).ok());
}

TEST(Refusal, UnweightedUnstableModeIsNotDetectable) {
  LqrProblem<double, 2, 1> p;
  p.A << 1.1, 0, 0, 0.5;
  p.B << 1, 1;
  p.Q << 0, 0, 0, 1;  // the unstable state is not weighted
  p.R << 1;
  const auto s = solve_discrete(p);
  EXPECT_EQ(s.status, Status::not_detectable) << s.message.c_str();
  LqrProblem<double, 2, 1> c = p;
  c.A << 0.3, 0, 0, -1;
  EXPECT_EQ(solve_continuous(c).status, Status::not_detectable);
  p.Q << 1e-6, 0, 0, 1;  // a tiny weight makes it detectable
  EXPECT_TRUE(solve_discrete(p).ok());
}

}  // namespace
}  // namespace lqdg
