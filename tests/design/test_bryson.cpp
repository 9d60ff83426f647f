// Bryson's rule (include/lqdg/design/bryson.hpp): the LQR paper's weights, the shipped weights
// made with it, and the refusal of a weight made from a bad limit.
#include <gtest/gtest.h>

#include <cmath>

#include "lqdg/config/defaults.hpp"
#include "lqdg/config/validate.hpp"
#include "lqdg/design/bryson.hpp"

namespace lqdg {
namespace {

TEST(Bryson, LqrPapersRule) {
  EXPECT_DOUBLE_EQ(bryson_weight(0.5), 4.0);
  EXPECT_DOUBLE_EQ(bryson_weight(0.05), 400.0);
  EXPECT_TRUE(std::isnan(bryson_weight(0.0)));
  EXPECT_TRUE(std::isnan(bryson_weight(-1.0)));
  EXPECT_TRUE(std::isnan(bryson_weight(std::nan(""))));
  const auto q = bryson_diagonal<3>({0.5, 0.05, 0.02});
  EXPECT_NEAR(q[2], 2500.0, 1e-9);
  // The shipped weights are Bryson's rule with the limits default_rig_config() documents.
  const RigConfig c = default_rig_config();
  for (const auto& g : c.design.game) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(g.q[static_cast<std::size_t>(i)], q[static_cast<std::size_t>(i)], 1e-9);
    EXPECT_DOUBLE_EQ(g.r, bryson_weight(0.5));
    EXPECT_DOUBLE_EQ(g.rd, 4 * g.r);  // twice the delay-aware model's smallest admissible R_d
  }
  // A weight made from a bad limit is refused by validate(), not used.
  RigConfig bad = c;
  bad.design.game[1].q[0] = bryson_weight(0.0);
  const ConfigCheck chk = validate(bad);
  EXPECT_FALSE(chk.ok);
  EXPECT_STREQ(chk.key, "design.game.pitch.q[0]");
}

}  // namespace
}  // namespace lqdg
