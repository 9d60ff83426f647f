// The roll axis of the LQIR-DG paper as a design problem, shared by the design tests
// (tests/design/test_riccati.cpp, test_axis_design.cpp). Test-only code.
#pragma once

#include "lqdg/design/axis_design.hpp"

namespace lqdg::test {

/// The roll axis with the paper's Table 1 weights (config/paper-table1.toml), the setting of
/// the paper's claims about R_d and the loop period.
inline RiccatiProblem<double, Dyn, Dyn, Dyn> roll_model(Augmentation aug) {
  GameAxisWeights w{{7.91, 631.86, 214.28, 0.0}, 1.0, 1.2577};
  if (aug == Augmentation::paper_4state) w.q = {7.91, 0.01, 631.85, 214.28};
  return axis_game_model<double>(0.02839, aug, w);
}

}  // namespace lqdg::test
