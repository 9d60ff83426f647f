// The node's settings from the rig configuration (include/lqdg/dronecan/settings.hpp).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <numbers>

#include "lqdg/config/defaults.hpp"
#include "lqdg/config/validate.hpp"
#include "lqdg/dronecan/node.hpp"
#include "lqdg/dronecan/settings.hpp"

namespace {

namespace dc = lqdg::dronecan;

TEST(DroneCanSettings, NodeSettingsFromTheRigConfig) {
  lqdg::RigConfig cfg = lqdg::default_rig_config();
  cfg.can.node_id = 12;
  cfg.can.ahrs_node_id = 33;
  cfg.can.esc_node_ids = {40, 41, 0, 43};
  cfg.can.ahrs_max_rate_dps = 1000.0;
  cfg.can.ahrs_max_norm_error = 0.02;
  cfg.can.ahrs_max_age_s = 0.004;
  cfg.can.ahrs_time_base = lqdg::AhrsTimeBase::message;
  ASSERT_TRUE(lqdg::validate(cfg).ok) << lqdg::validate(cfg).reason.c_str();
  const auto s = dc::node_settings<float>(cfg);
  EXPECT_EQ(s.node.node_id, 12);
  EXPECT_EQ(s.ahrs.node_id, 33);
  EXPECT_EQ(s.esc.node_id, (std::array<std::uint8_t, 4>{40, 41, 0, 43}));
  EXPECT_NEAR(s.ahrs.max_rate_rad_s, 1000.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(s.ahrs.max_norm_error, 0.02);
  EXPECT_EQ(s.ahrs.max_age_us, 4000U);
  EXPECT_EQ(s.ahrs.time_base, dc::TimeBase::message);
  // the shipped defaults: the controller at 10, the AHRS at 20, any ESC node
  const auto d = dc::node_settings<double>(lqdg::default_rig_config());
  EXPECT_EQ(d.node.node_id, 10);
  EXPECT_EQ(d.ahrs.node_id, 20);
  EXPECT_EQ(d.ahrs.max_age_us, 10000U);
  EXPECT_EQ(d.ahrs.time_base, dc::TimeBase::reception);
  // a node wired from the config trusts only that AHRS
  dc::ControllerNode<double> node(dc::node_settings<double>(cfg), 0);
  EXPECT_EQ(node.receiver().local_node(), 12);
  // out-of-range values (an unvalidated config) are clamped, never wrapped
  cfg.can.node_id = 300;
  cfg.can.esc_node_ids[0] = -5;
  const auto c = dc::node_settings<double>(cfg);
  EXPECT_EQ(c.node.node_id, 127);
  EXPECT_EQ(c.esc.node_id[0], 0);
}

}  // namespace
