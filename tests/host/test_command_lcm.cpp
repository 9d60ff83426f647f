// The firmware's OS-side pieces that need neither CAN nor a network: the operator command's
// validation (what lqdg-fw accepts from LCM). The firmware itself flies in the VM (vm_flight).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "lqdg/host/command_lcm.hpp"

namespace {

using lqdg::host::CommandUpdate;
using lqdg::host::command_from_fields;

TEST(Command, ArmWithSetpointAndController) {
  const double sp[3] = {0.1, -0.05, 0.0};
  CommandUpdate u;
  std::string why;
  ASSERT_TRUE(command_from_fields(1, 2, true, sp, u, why)) << why;
  EXPECT_EQ(u.request, lqdg::Request::arm);
  EXPECT_TRUE(u.set_controller);
  EXPECT_EQ(u.controller, lqdg::ControllerKind::lqr);
  EXPECT_TRUE(u.set_setpoint);
  EXPECT_DOUBLE_EQ(u.setpoint[1], -0.05);
}

TEST(Command, KeepControllerAndIgnoreSetpointWhenNotSet) {
  const double sp[3] = {std::numeric_limits<double>::quiet_NaN(), 0, 0};  // not used
  CommandUpdate u;
  std::string why;
  ASSERT_TRUE(command_from_fields(2, -1, false, sp, u, why)) << why;
  EXPECT_EQ(u.request, lqdg::Request::disarm);
  EXPECT_FALSE(u.set_controller);
  EXPECT_FALSE(u.set_setpoint);
}

TEST(Command, RefusesUnknownValuesWithTheReason) {
  const double ok[3] = {0, 0, 0};
  const double nan[3] = {0, std::numeric_limits<double>::infinity(), 0};
  CommandUpdate u;
  std::string why;
  EXPECT_FALSE(command_from_fields(3, -1, false, ok, u, why));
  EXPECT_NE(why.find("request 3"), std::string::npos) << why;
  EXPECT_FALSE(command_from_fields(0, 4, false, ok, u, why));
  EXPECT_NE(why.find("controller 4"), std::string::npos) << why;
  EXPECT_FALSE(command_from_fields(-1, -1, false, ok, u, why));
  EXPECT_FALSE(command_from_fields(0, -2, false, ok, u, why));
  EXPECT_FALSE(command_from_fields(0, -1, true, nan, u, why));
  EXPECT_NE(why.find("not finite"), std::string::npos) << why;
}

}  // namespace
