// The per-axis design models and their design at the loop period
// (include/lqdg/design/axis_design.hpp): the fixed-size and the bounded-dynamic model of an
// axis give the same gains, and single precision still designs the rig's roll game. The
// refusal of the paper's 4-state augmentation: test_riccati.cpp.
#include <gtest/gtest.h>

#include "lqdg/config/defaults.hpp"
#include "lqdg/design/axis_design.hpp"
#include "lqdg/design/instances.hpp"
#include "support/riccati_reference.hpp"

namespace lqdg {
namespace {

using test::rel_error;

// The same problem through fixed-size and bounded-dynamic storage gives the same numbers.
TEST(Storage, FixedAndBoundedDynamicAgree) {
  const auto cfg = default_rig_config();
  const auto fixed = axis_game_model3<double>(cfg.rig.ixx, cfg.design.game[0]);
  const auto dyn = axis_game_model<double>(cfg.rig.ixx, Augmentation::angle_integral,
                                           cfg.design.game[0]);
  const auto sf = design_discrete(fixed, 0.002);
  const auto sd = design_discrete(dyn, 0.002);
  ASSERT_TRUE(sf.ok());
  ASSERT_TRUE(sd.ok());
  EXPECT_LT(rel_error(sd.K, sf.K), 1e-13);
  EXPECT_LT(rel_error(sd.P, sf.P), 1e-13);
}

// Single precision (the Cortex-M4F build) still designs the rig's roll game at 2 ms.
TEST(Storage, FloatDesignIsCloseToDouble) {
  const auto cfg = default_rig_config();
  const auto sd = design_discrete(axis_game_model3<double>(cfg.rig.ixx, cfg.design.game[0]), 0.002);
  const auto sf =
      design_discrete(axis_game_model3<float>(static_cast<float>(cfg.rig.ixx), cfg.design.game[0]),
                      0.002f);
  ASSERT_TRUE(sd.ok());
  ASSERT_TRUE(sf.ok()) << to_string(sf.status) << ": " << sf.message.c_str();
  EXPECT_LT(rel_error(sf.K.cast<double>(), sd.K), 1e-3);
}

}  // namespace
}  // namespace lqdg
