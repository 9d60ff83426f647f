// validate(): every rule of the rig configuration's value checks reports its dotted key and a
// reason, constexpr configurations pass, ranges are closed or open exactly as documented.
// Core only (no file): the TOML loader is tests/host/test_config_toml.cpp.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "lqdg/config/defaults.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg/config/validate.hpp"

namespace lqdg {
namespace {

constexpr RigConfig kConstexprConfig = [] {
  RigConfig c{};
  c.rig.ixx = 0.05;
  c.loop.period_s = 0.001;
  c.design.augmentation = Augmentation::angle_integral;
  for (auto& g : c.design.game) g = GameAxisWeights{{1.0, 10.0, 1.0, -5.0}, 1.0, 2.0};
  for (auto& l : c.design.lqr) l = LqrAxisWeights{{1.0, 10.0}, 1.0};
  return c;
}();
static_assert(kConstexprConfig.design.game_state_count() == 3);
static_assert(default_rig_config().design.game[0].q[1] == 400.0);
// R_d = 4R: about twice the smallest admissible R_d of the delay-aware model (config/rig.toml).
static_assert(default_rig_config().design.game[1].rd ==
              4.0 * default_rig_config().design.game[1].r);
static_assert(default_rig_config().design.model == DesignModel::delay_aware);
static_assert(default_rig_config().control.controller == ControllerKind::lqdg);

TEST(ConfigValidate, ConstexprConfigsPass) {
  const ConfigCheck ok = validate(kConstexprConfig);
  EXPECT_TRUE(ok.ok) << ok.key << ": " << ok.reason.c_str();
  EXPECT_STREQ(ok.key, "");
  constexpr RigConfig shipped = default_rig_config();
  const ConfigCheck ok2 = validate(shipped);
  EXPECT_TRUE(ok2.ok) << ok2.key << ": " << ok2.reason.c_str();
}

TEST(ConfigValidate, ValueInitializedConfigIsRefused) {
  // Its game weights are all zero: nothing would be penalised.
  const ConfigCheck c = validate(RigConfig{});
  EXPECT_FALSE(c.ok);
  EXPECT_STREQ(c.key, "design.game.roll.q");
}

ConfigCheck check_with(void (*edit)(RigConfig&)) {
  RigConfig c = kConstexprConfig;
  edit(c);
  return validate(c);
}

TEST(ConfigValidate, EachRuleReportsItsKey) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* key;
    RigConfig cfg;
  };
  auto edited = [](auto f) {
    RigConfig c = kConstexprConfig;
    f(c);
    return c;
  };
  const Case cases[] = {
      {"rig.ixx", edited([](RigConfig& c) { c.rig.ixx = 0.0; })},
      {"rig.iyy", edited([](RigConfig& c) { c.rig.iyy = -0.1; })},
      {"rig.izz", edited([&](RigConfig& c) { c.rig.izz = nan; })},
      {"rig.i_rotor", edited([](RigConfig& c) { c.rig.i_rotor = -4e-5; })},
      {"rig.thrust_coeff", edited([&](RigConfig& c) { c.rig.thrust_coeff = inf; })},
      {"rig.drag_coeff", edited([](RigConfig& c) { c.rig.drag_coeff = 0.0; })},
      {"rig.omega_mean_rpm", edited([](RigConfig& c) { c.rig.omega_mean_rpm = -3000.0; })},
      {"rig.arm_length", edited([&](RigConfig& c) { c.rig.arm_length = -inf; })},
      {"loop.period_s", edited([](RigConfig& c) { c.loop.period_s = 0.0; })},
      {"loop.period_s", edited([](RigConfig& c) { c.loop.period_s = 0.1000001; })},
      {"loop.period_s", edited([&](RigConfig& c) { c.loop.period_s = nan; })},
      {"design.augmentation",
       edited([](RigConfig& c) { c.design.augmentation = static_cast<Augmentation>(7); })},
      {"design.game.roll.q[0]", edited([](RigConfig& c) { c.design.game[0].q[0] = -1.0; })},
      {"design.game.pitch.q[2]", edited([&](RigConfig& c) { c.design.game[1].q[2] = nan; })},
      {"design.game.yaw.q", edited([](RigConfig& c) {
         c.design.game[2].q = {0, 0, 0, 1};
       })},
      {"design.game.pitch.r", edited([](RigConfig& c) { c.design.game[1].r = 0.0; })},
      {"design.game.yaw.rd", edited([](RigConfig& c) { c.design.game[2].rd = -1.0; })},
      {"design.game.roll.rd", edited([&](RigConfig& c) { c.design.game[0].rd = inf; })},
      {"design.game.roll.q[3]", edited([](RigConfig& c) {
         c.design.augmentation = Augmentation::paper_4state;  // q[3] = -5 is now in use
       })},
      {"design.lqr.roll.q[1]", edited([](RigConfig& c) { c.design.lqr[0].q[1] = -10.0; })},
      {"design.lqr.pitch.q", edited([](RigConfig& c) {
         c.design.lqr[1].q = {0.0, 0.0};
       })},
      {"design.lqr.yaw.r", edited([&](RigConfig& c) { c.design.lqr[2].r = nan; })},
      // [control]
      {"control.controller",
       edited([](RigConfig& c) { c.control.controller = static_cast<ControllerKind>(4); })},
      {"control.angle_limit_deg[0]",
       edited([](RigConfig& c) { c.control.angle_limit_deg[0] = 0.0; })},
      {"control.angle_limit_deg[1]",
       edited([](RigConfig& c) { c.control.angle_limit_deg[1] = 180.0001; })},
      {"control.angle_limit_deg[2]",
       edited([](RigConfig& c) { c.control.angle_limit_deg[2] = -30.0; })},
      {"control.angle_limit_deg[0]",
       edited([&](RigConfig& c) { c.control.angle_limit_deg[0] = nan; })},
      {"control.rate_limit_dps[1]",
       edited([](RigConfig& c) { c.control.rate_limit_dps[1] = 0.0; })},
      {"control.rate_limit_dps[2]",
       edited([&](RigConfig& c) { c.control.rate_limit_dps[2] = inf; })},
      {"control.integral_limit_nm[0]",
       edited([](RigConfig& c) { c.control.integral_limit_nm[0] = -0.1; })},
      {"control.integral_limit_nm[2]",
       edited([&](RigConfig& c) { c.control.integral_limit_nm[2] = nan; })},
      {"control.integral_limit_nm[1]",
       edited([&](RigConfig& c) { c.control.integral_limit_nm[1] = inf; })},
      {"control.bumpless_tau_s", edited([](RigConfig& c) { c.control.bumpless_tau_s = 0.0; })},
      {"control.bumpless_tau_s", edited([&](RigConfig& c) { c.control.bumpless_tau_s = nan; })},
      // [mixer] and [esc]: ordered around rig.omega_mean_rpm (3000).
      {"mixer.omega_min_rpm", edited([](RigConfig& c) {  // omega_min >= omega_mean
         c.mixer.omega_min_rpm = c.rig.omega_mean_rpm;
       })},
      {"mixer.omega_min_rpm", edited([](RigConfig& c) { c.mixer.omega_min_rpm = -1.0; })},
      {"mixer.omega_min_rpm", edited([&](RigConfig& c) { c.mixer.omega_min_rpm = nan; })},
      {"mixer.omega_max_rpm", edited([](RigConfig& c) {  // omega_max <= omega_mean
         c.mixer.omega_max_rpm = c.rig.omega_mean_rpm;
       })},
      {"mixer.omega_max_rpm", edited([](RigConfig& c) { c.mixer.omega_max_rpm = 2000.0; })},
      {"mixer.omega_max_rpm", edited([&](RigConfig& c) {
         c.mixer.omega_max_rpm = inf;
         c.esc.full_scale_rpm = inf;
       })},
      {"mixer.collective_shift_max",
       edited([](RigConfig& c) { c.mixer.collective_shift_max = -0.01; })},
      {"mixer.collective_shift_max",
       edited([](RigConfig& c) { c.mixer.collective_shift_max = 0.91; })},
      {"mixer.collective_shift_max",
       edited([&](RigConfig& c) { c.mixer.collective_shift_max = nan; })},
      {"esc.full_scale_rpm", edited([](RigConfig& c) {  // full_scale_rpm < omega_max
         c.esc.full_scale_rpm = std::nextafter(c.mixer.omega_max_rpm, 0.0);
       })},
      {"esc.full_scale_rpm", edited([&](RigConfig& c) { c.esc.full_scale_rpm = nan; })},
      // [failsafe]: bounded below by loop.period_s (0.001 here).
      {"failsafe.ahrs_timeout_s", edited([](RigConfig& c) {  // below loop.period_s
         c.failsafe.ahrs_timeout_s = std::nextafter(c.loop.period_s, 0.0);
       })},
      {"failsafe.ahrs_timeout_s", edited([](RigConfig& c) { c.failsafe.ahrs_timeout_s = 1.01; })},
      {"failsafe.ahrs_timeout_s", edited([&](RigConfig& c) { c.failsafe.ahrs_timeout_s = nan; })},
      {"failsafe.esc_timeout_s", edited([](RigConfig& c) { c.failsafe.esc_timeout_s = 0.0005; })},
      {"failsafe.esc_timeout_s", edited([](RigConfig& c) { c.failsafe.esc_timeout_s = 10.5; })},
      {"failsafe.esc_timeout_s", edited([&](RigConfig& c) { c.failsafe.esc_timeout_s = inf; })},
      {"failsafe.loop_late_s", edited([](RigConfig& c) {  // == loop.period_s
         c.failsafe.loop_late_s = c.loop.period_s;
       })},
      {"failsafe.loop_late_s", edited([](RigConfig& c) { c.failsafe.loop_late_s = 1.5; })},
      {"failsafe.loop_late_s", edited([&](RigConfig& c) { c.failsafe.loop_late_s = nan; })},
      {"failsafe.arming_ramp_s", edited([](RigConfig& c) { c.failsafe.arming_ramp_s = -0.1; })},
      {"failsafe.arming_ramp_s", edited([](RigConfig& c) { c.failsafe.arming_ramp_s = 60.1; })},
      {"failsafe.arming_ramp_s", edited([&](RigConfig& c) { c.failsafe.arming_ramp_s = inf; })},
      {"failsafe.operator_timeout_s", edited([](RigConfig& c) {  // one period: too short
         c.failsafe.operator_timeout_s = c.loop.period_s;
       })},
      {"failsafe.operator_timeout_s",
       edited([](RigConfig& c) { c.failsafe.operator_timeout_s = 10.5; })},
      {"failsafe.operator_timeout_s",
       edited([&](RigConfig& c) { c.failsafe.operator_timeout_s = nan; })},
      {"failsafe.rest_rate_dps", edited([](RigConfig& c) { c.failsafe.rest_rate_dps = 0.0; })},
      {"failsafe.rest_rate_dps", edited([](RigConfig& c) { c.failsafe.rest_rate_dps = 400.0; })},
      {"failsafe.rest_rate_dps", edited([&](RigConfig& c) { c.failsafe.rest_rate_dps = inf; })},
      // [commands]
      {"commands.time_window_s", edited([](RigConfig& c) { c.commands.time_window_s = 0.0; })},
      {"commands.time_window_s", edited([](RigConfig& c) { c.commands.time_window_s = 4000.0; })},
      {"commands.time_window_s", edited([&](RigConfig& c) { c.commands.time_window_s = nan; })},
      {"commands.max_rate_hz", edited([](RigConfig& c) { c.commands.max_rate_hz = 0.5; })},
      {"commands.max_rate_hz", edited([](RigConfig& c) { c.commands.max_rate_hz = 1e6; })},
      {"commands.max_rate_hz", edited([&](RigConfig& c) { c.commands.max_rate_hz = -inf; })},
      // [can]
      {"can.node_id", edited([](RigConfig& c) { c.can.node_id = 0; })},
      {"can.node_id", edited([](RigConfig& c) { c.can.node_id = 128; })},
      {"can.ahrs_node_id", edited([](RigConfig& c) { c.can.ahrs_node_id = 0; })},
      {"can.ahrs_node_id", edited([](RigConfig& c) { c.can.ahrs_node_id = c.can.node_id; })},
      {"can.esc_node_ids[3]", edited([](RigConfig& c) { c.can.esc_node_ids[3] = 128; })},
      {"can.esc_node_ids[0]", edited([](RigConfig& c) { c.can.esc_node_ids[0] = -1; })},
      {"can.esc_node_ids[1]", edited([](RigConfig& c) { c.can.esc_node_ids[1] = c.can.node_id; })},
      {"can.esc_node_ids[2]",
       edited([](RigConfig& c) { c.can.esc_node_ids[2] = c.can.ahrs_node_id; })},
      {"can.ahrs_max_rate_dps", edited([](RigConfig& c) { c.can.ahrs_max_rate_dps = 0.0; })},
      {"can.ahrs_max_rate_dps", edited([&](RigConfig& c) { c.can.ahrs_max_rate_dps = inf; })},
      {"can.ahrs_max_norm_error", edited([](RigConfig& c) { c.can.ahrs_max_norm_error = 0.0; })},
      {"can.ahrs_max_norm_error", edited([](RigConfig& c) { c.can.ahrs_max_norm_error = 0.51; })},
      {"can.ahrs_max_age_s", edited([](RigConfig& c) { c.can.ahrs_max_age_s = 0.0; })},
      {"can.ahrs_max_age_s", edited([](RigConfig& c) {
         c.can.ahrs_max_age_s = std::nextafter(1.0, 2.0);
       })},
      {"can.ahrs_max_age_s", edited([&](RigConfig& c) { c.can.ahrs_max_age_s = nan; })},
      {"can.ahrs_time_base",
       edited([](RigConfig& c) { c.can.ahrs_time_base = static_cast<AhrsTimeBase>(7); })},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.key);
    const ConfigCheck c = validate(k.cfg);
    EXPECT_FALSE(c.ok);
    EXPECT_STREQ(c.key, k.key);
    const std::string reason = c.reason.c_str();
    EXPECT_GT(reason.size(), 20U) << reason;
    EXPECT_EQ(reason.back(), '.') << "a reason is a full sentence: " << reason;
  }
}

TEST(ConfigValidate, ReasonSaysWhatToChangeAndWhatWasFound) {
  const ConfigCheck c = check_with([](RigConfig& r) { r.rig.ixx = -0.1; });
  ASSERT_FALSE(c.ok);
  const std::string reason = c.reason.c_str();
  EXPECT_NE(reason.find("must be > 0 (kg m^2); got -0.1."), std::string::npos) << reason;
  EXPECT_NE(reason.find("0.02839"), std::string::npos) << reason;  // the paper's value as hint

  const ConfigCheck n =
      check_with([](RigConfig& r) { r.rig.drag_coeff = std::numeric_limits<double>::quiet_NaN(); });
  ASSERT_FALSE(n.ok);
  EXPECT_NE(std::string(n.reason.c_str()).find("finite"), std::string::npos) << n.reason.c_str();
  EXPECT_NE(std::string(n.reason.c_str()).find("nan"), std::string::npos) << n.reason.c_str();
}

TEST(ConfigValidate, BoundariesAndUnusedEntries) {
  // period_s = 0.1 is allowed (with failsafe times no shorter than it; the defaults are
  // shorter), zero weights are allowed as long as one is positive.
  EXPECT_TRUE(check_with([](RigConfig& r) {
                r.loop.period_s = 0.1;
                r.failsafe.ahrs_timeout_s = 0.1;
                r.failsafe.esc_timeout_s = 0.1;
                r.failsafe.loop_late_s = 0.5;
              }).ok);
  EXPECT_STREQ(check_with([](RigConfig& r) { r.loop.period_s = 0.1; }).key,
               "failsafe.ahrs_timeout_s");
  EXPECT_TRUE(check_with([](RigConfig& r) { r.design.game[0].q = {0.0, 0.0, 1.0, 0.0}; }).ok);
  EXPECT_TRUE(check_with([](RigConfig& r) { r.design.lqr[2].q = {0.0, 1e-9}; }).ok);
  // With angle_integral, q[3] is not a state: its value does not matter.
  EXPECT_TRUE(check_with([](RigConfig& r) {
                r.design.game[1].q[3] = std::numeric_limits<double>::quiet_NaN();
              }).ok);
  // The first failure is reported (rig before loop before design).
  const ConfigCheck c = check_with([](RigConfig& r) {
    r.design.lqr[0].r = 0.0;
    r.loop.period_s = -1.0;
    r.rig.izz = 0.0;
  });
  EXPECT_STREQ(c.key, "rig.izz");
}

ConfigCheck check_default_with(void (*edit)(RigConfig&)) {
  RigConfig c = default_rig_config();
  edit(c);
  return validate(c);
}

// Each bound of the new tables: the value on the bound (or just inside it) passes, the value
// just outside fails with its key.
struct Edge {
  const char* key;
  void (*inside)(RigConfig&);
  void (*outside)(RigConfig&);
};

TEST(ConfigValidate, BoundariesOfTheNewTables) {
  const Edge edges[] = {
      {"control.angle_limit_deg[2]", [](RigConfig& r) { r.control.angle_limit_deg[2] = 180.0; },
       [](RigConfig& r) { r.control.angle_limit_deg[2] = std::nextafter(180.0, 1e3); }},
      {"control.angle_limit_deg[0]", [](RigConfig& r) { r.control.angle_limit_deg[0] = 5e-324; },
       [](RigConfig& r) { r.control.angle_limit_deg[0] = 0.0; }},
      {"control.rate_limit_dps[0]", [](RigConfig& r) { r.control.rate_limit_dps[0] = 5e-324; },
       [](RigConfig& r) { r.control.rate_limit_dps[0] = -0.0; }},
      {"control.integral_limit_nm[1]",
       [](RigConfig& r) { r.control.integral_limit_nm[1] = 0.0; },  // 0: integral action off
       [](RigConfig& r) { r.control.integral_limit_nm[1] = -5e-324; }},
      {"control.bumpless_tau_s", [](RigConfig& r) { r.control.bumpless_tau_s = 1e-9; },
       [](RigConfig& r) { r.control.bumpless_tau_s = -1e-9; }},
      {"mixer.omega_min_rpm", [](RigConfig& r) { r.mixer.omega_min_rpm = 0.0; },
       [](RigConfig& r) { r.mixer.omega_min_rpm = -5e-324; }},
      // (a speed limit at the mean leaves the rotors less torque than the shipped 0.5 N m
      // integrator share: validate_authority; 0.3 N m is within it)
      {"mixer.omega_min_rpm",
       [](RigConfig& r) {
         r.mixer.omega_min_rpm = std::nextafter(r.rig.omega_mean_rpm, 0.0);
         r.control.integral_limit_nm = {0.3, 0.3, 0.3};
       },
       [](RigConfig& r) { r.mixer.omega_min_rpm = r.rig.omega_mean_rpm; }},
      {"mixer.omega_max_rpm",
       [](RigConfig& r) {
         r.mixer.omega_max_rpm = std::nextafter(r.rig.omega_mean_rpm, 1e9);
         r.control.integral_limit_nm = {0.3, 0.3, 0.3};
       },
       [](RigConfig& r) { r.mixer.omega_max_rpm = r.rig.omega_mean_rpm; }},
      {"mixer.collective_shift_max", [](RigConfig& r) { r.mixer.collective_shift_max = 0.0; },
       [](RigConfig& r) { r.mixer.collective_shift_max = -5e-324; }},
      {"mixer.collective_shift_max", [](RigConfig& r) { r.mixer.collective_shift_max = 0.9; },
       [](RigConfig& r) { r.mixer.collective_shift_max = std::nextafter(0.9, 1.0); }},
      {"esc.full_scale_rpm", [](RigConfig& r) { r.esc.full_scale_rpm = r.mixer.omega_max_rpm; },
       [](RigConfig& r) { r.esc.full_scale_rpm = std::nextafter(r.mixer.omega_max_rpm, 0.0); }},
      {"failsafe.ahrs_timeout_s", [](RigConfig& r) { r.failsafe.ahrs_timeout_s = r.loop.period_s; },
       [](RigConfig& r) { r.failsafe.ahrs_timeout_s = std::nextafter(r.loop.period_s, 0.0); }},
      {"failsafe.ahrs_timeout_s", [](RigConfig& r) { r.failsafe.ahrs_timeout_s = 1.0; },
       [](RigConfig& r) { r.failsafe.ahrs_timeout_s = std::nextafter(1.0, 2.0); }},
      {"failsafe.esc_timeout_s", [](RigConfig& r) { r.failsafe.esc_timeout_s = r.loop.period_s; },
       [](RigConfig& r) { r.failsafe.esc_timeout_s = std::nextafter(r.loop.period_s, 0.0); }},
      {"failsafe.esc_timeout_s", [](RigConfig& r) { r.failsafe.esc_timeout_s = 10.0; },
       [](RigConfig& r) { r.failsafe.esc_timeout_s = std::nextafter(10.0, 11.0); }},
      {"failsafe.loop_late_s",
       [](RigConfig& r) { r.failsafe.loop_late_s = std::nextafter(r.loop.period_s, 1.0); },
       [](RigConfig& r) { r.failsafe.loop_late_s = r.loop.period_s; }},
      {"failsafe.loop_late_s", [](RigConfig& r) { r.failsafe.loop_late_s = 1.0; },
       [](RigConfig& r) { r.failsafe.loop_late_s = std::nextafter(1.0, 2.0); }},
      {"failsafe.arming_ramp_s",
       [](RigConfig& r) { r.failsafe.arming_ramp_s = 0.0; },  // 0: no ramp
       [](RigConfig& r) { r.failsafe.arming_ramp_s = -5e-324; }},
      {"failsafe.arming_ramp_s", [](RigConfig& r) { r.failsafe.arming_ramp_s = 60.0; },
       [](RigConfig& r) { r.failsafe.arming_ramp_s = std::nextafter(60.0, 61.0); }},
      {"failsafe.operator_timeout_s",
       [](RigConfig& r) { r.failsafe.operator_timeout_s = 2.0 * r.loop.period_s; },
       [](RigConfig& r) {
         r.failsafe.operator_timeout_s = std::nextafter(2.0 * r.loop.period_s, 0.0);
       }},
      {"failsafe.operator_timeout_s", [](RigConfig& r) { r.failsafe.operator_timeout_s = 10.0; },
       [](RigConfig& r) { r.failsafe.operator_timeout_s = std::nextafter(10.0, 11.0); }},
      {"failsafe.rest_rate_dps", [](RigConfig& r) { r.failsafe.rest_rate_dps = 5e-324; },
       [](RigConfig& r) { r.failsafe.rest_rate_dps = 0.0; }},
      {"failsafe.rest_rate_dps", [](RigConfig& r) { r.failsafe.rest_rate_dps = 360.0; },
       [](RigConfig& r) { r.failsafe.rest_rate_dps = std::nextafter(360.0, 400.0); }},
      {"commands.time_window_s", [](RigConfig& r) { r.commands.time_window_s = 5e-324; },
       [](RigConfig& r) { r.commands.time_window_s = 0.0; }},
      {"commands.time_window_s", [](RigConfig& r) { r.commands.time_window_s = 3600.0; },
       [](RigConfig& r) { r.commands.time_window_s = std::nextafter(3600.0, 4000.0); }},
      {"commands.max_rate_hz", [](RigConfig& r) { r.commands.max_rate_hz = 1.0; },
       [](RigConfig& r) { r.commands.max_rate_hz = std::nextafter(1.0, 0.0); }},
      {"commands.max_rate_hz", [](RigConfig& r) { r.commands.max_rate_hz = 100000.0; },
       [](RigConfig& r) { r.commands.max_rate_hz = std::nextafter(100000.0, 1e9); }},
  };
  for (const Edge& e : edges) {
    SCOPED_TRACE(e.key);
    const ConfigCheck in = check_default_with(e.inside);
    EXPECT_TRUE(in.ok) << in.key << ": " << in.reason.c_str();
    const ConfigCheck out = check_default_with(e.outside);
    EXPECT_FALSE(out.ok);
    EXPECT_STREQ(out.key, e.key) << out.reason.c_str();
  }
}

TEST(ConfigValidate, RulesThatTieTablesFollowTheOtherValue) {
  // A faster mean rotor speed leaves the shipped omega_max (5000) below it.
  EXPECT_STREQ(check_default_with([](RigConfig& r) { r.rig.omega_mean_rpm = 5000.0; }).key,
               "mixer.omega_max_rpm");
  // A slower one puts the shipped idle (1000) above it.
  EXPECT_STREQ(check_default_with([](RigConfig& r) { r.rig.omega_mean_rpm = 900.0; }).key,
               "mixer.omega_min_rpm");
  // A faster omega_max than the ESC's full scale.
  EXPECT_STREQ(check_default_with([](RigConfig& r) { r.mixer.omega_max_rpm = 6500.0; }).key,
               "esc.full_scale_rpm");
  // A loop period of 0.01 s makes the shipped loop_late_s (0.01) equal to it; 0.03 s makes the
  // AHRS timeout (0.02) too short first.
  EXPECT_STREQ(check_default_with([](RigConfig& r) { r.loop.period_s = 0.01; }).key,
               "failsafe.loop_late_s");
  EXPECT_STREQ(check_default_with([](RigConfig& r) { r.loop.period_s = 0.03; }).key,
               "failsafe.ahrs_timeout_s");
  // The order of the report: design, then control, mixer, esc, failsafe.
  const ConfigCheck c = check_default_with([](RigConfig& r) {
    r.failsafe.arming_ramp_s = -1.0;
    r.esc.full_scale_rpm = 1.0;
    r.mixer.collective_shift_max = 2.0;
    r.control.bumpless_tau_s = 0.0;
    r.design.game[2].rd = 0.0;
  });
  EXPECT_STREQ(c.key, "design.game.yaw.rd");
  EXPECT_STREQ(check_default_with([](RigConfig& r) {
                 r.failsafe.arming_ramp_s = -1.0;
                 r.esc.full_scale_rpm = 1.0;
                 r.mixer.collective_shift_max = 2.0;
                 r.control.bumpless_tau_s = 0.0;
               }).key,
               "control.bumpless_tau_s");
  EXPECT_STREQ(check_default_with([](RigConfig& r) {
                 r.failsafe.arming_ramp_s = -1.0;
                 r.esc.full_scale_rpm = 1.0;
                 r.mixer.collective_shift_max = 2.0;
               }).key,
               "mixer.collective_shift_max");
  EXPECT_STREQ(check_default_with([](RigConfig& r) {
                 r.failsafe.arming_ramp_s = -1.0;
                 r.esc.full_scale_rpm = 1.0;
               }).key,
               "esc.full_scale_rpm");
}

// ---- physically meaningless configurations (issue 15) ---------------------------------------

// Values many orders of magnitude off are refused with their key; the ends are accepted.
TEST(ConfigValidatePlausible, RigParametersOrdersOfMagnitudeOffAreRefused) {
  const Edge edges[] = {
      {"rig.ixx", [](RigConfig& r) { r.rig.ixx = 100.0; },
       [](RigConfig& r) { r.rig.ixx = std::nextafter(100.0, 1e3); }},
      {"rig.iyy", [](RigConfig& r) { r.rig.iyy = 28390.0e-6 * 3.0; },
       [](RigConfig& r) { r.rig.iyy = 30660.0; }},  // grams for kilograms: 1e6 too large
      {"rig.izz", [](RigConfig& r) { r.rig.izz = 1e-4; },
       [](RigConfig& r) { r.rig.izz = std::nextafter(1e-6, 0.0); }},
      {"rig.i_rotor", [](RigConfig& r) { r.rig.i_rotor = std::nextafter(r.rig.ixx, 0.0); },
       [](RigConfig& r) { r.rig.i_rotor = r.rig.ixx; }},
      {"rig.thrust_coeff",
       [](RigConfig& r) {
         r.rig.thrust_coeff = 1e-10;
         r.control.integral_limit_nm = {0.0, 0.0, 0.0};  // (the rotors give next to nothing)
       },
       [](RigConfig& r) { r.rig.thrust_coeff = std::nextafter(1e-10, 0.0); }},
      {"rig.thrust_coeff", [](RigConfig& r) { r.rig.thrust_coeff = 1e-4; },
       [](RigConfig& r) { r.rig.thrust_coeff = 0.0313; }},  // 1000x: a unit slip
      {"rig.drag_coeff", [](RigConfig& r) { r.rig.drag_coeff = 1e-3; },
       [](RigConfig& r) { r.rig.drag_coeff = std::nextafter(1e-3, 1.0); }},
      {"rig.drag_coeff",
       [](RigConfig& r) {
         r.rig.drag_coeff = 1e-12;
         r.control.integral_limit_nm = {0.0, 0.0, 0.0};
       },
       [](RigConfig& r) { r.rig.drag_coeff = 3.2e-13; }},
      {"rig.arm_length",
       [](RigConfig& r) {
         r.rig.arm_length = 0.01;
         r.control.integral_limit_nm = {0.0, 0.0, 0.0};
       },
       [](RigConfig& r) { r.rig.arm_length = 0.002; }},  // millimetres read as metres / 100
      {"rig.arm_length", [](RigConfig& r) { r.rig.arm_length = 1.0; },
       [](RigConfig& r) { r.rig.arm_length = 200.0; }},  // millimetres for metres
      {"rig.omega_mean_rpm",
       [](RigConfig& r) {
         r.rig.omega_mean_rpm = 100.0;
         r.mixer.omega_min_rpm = 50.0;
         r.control.integral_limit_nm = {0.0, 0.0, 0.0};
       },
       [](RigConfig& r) { r.rig.omega_mean_rpm = 31.4; }},  // rad/s / 10 for rpm
      {"rig.omega_mean_rpm",
       [](RigConfig& r) {
         r.rig.omega_mean_rpm = 100000.0;
         r.mixer.omega_max_rpm = r.esc.full_scale_rpm = 100001.0;
       },
       [](RigConfig& r) { r.rig.omega_mean_rpm = std::nextafter(100000.0, 1e9); }},
  };
  for (const Edge& e : edges) {
    SCOPED_TRACE(e.key);
    const ConfigCheck in = check_default_with(e.inside);
    EXPECT_TRUE(in.ok) << in.key << ": " << in.reason.c_str();
    const ConfigCheck out = check_default_with(e.outside);
    EXPECT_FALSE(out.ok);
    EXPECT_STREQ(out.key, e.key) << out.reason.c_str();
    EXPECT_NE(std::string(out.reason.c_str()).find("must be"), std::string::npos);
  }
}

TEST(ConfigValidatePlausible, LoopPeriodFromTenKilohertzToTenHertzInWholeMicroseconds) {
  // At 10 kHz the delay-aware model's 8 periods of delay hold 0.8 ms: the AHRS latency must fit.
  const auto fast = [](RigConfig& r) {
    r.loop.period_s = 1e-4;
    r.design.sensor_latency_s = 7e-4;
  };
  EXPECT_TRUE(check_default_with(fast).ok) << check_default_with(fast).reason.c_str();
  EXPECT_STREQ(check_default_with([](RigConfig& r) { r.loop.period_s = 1e-4; }).key,
               "design.sensor_latency_s");  // the shipped 1 ms is more than 7 periods there
  const ConfigCheck too_fast =
      check_default_with([](RigConfig& r) { r.loop.period_s = std::nextafter(1e-4, 0.0); });
  EXPECT_STREQ(too_fast.key, "loop.period_s");
  EXPECT_NE(std::string(too_fast.reason.c_str()).find("[0.0001, 0.1] s"), std::string::npos)
      << too_fast.reason.c_str();
  EXPECT_TRUE(check_default_with([](RigConfig& r) { r.loop.period_s = 0.0025; }).ok);
  EXPECT_TRUE(check_default_with([](RigConfig& r) { r.loop.period_s = 0.001 + 0.001; }).ok);
  // 1/300 s is 3333.33 us: the loop's microsecond clock would run another period than designed
  const ConfigCheck third =
      check_default_with([](RigConfig& r) { r.loop.period_s = 1.0 / 300.0; });
  EXPECT_STREQ(third.key, "loop.period_s");
  EXPECT_NE(std::string(third.reason.c_str()).find("whole number of microseconds"),
            std::string::npos)
      << third.reason.c_str();
  EXPECT_STREQ(check_default_with([](RigConfig& r) { r.loop.period_s = 0.0020005; }).key,
               "loop.period_s");
}

// The torque the rotors can give on one axis, found independently by searching every
// collective of the band on a fine grid (the function under test takes the best one in closed
// form).
double searched_authority(const RigConfig& cfg, int axis) {
  const double k = 2.0 * 3.14159265358979323846 / 60.0;
  const double mean2 = std::pow(cfg.rig.omega_mean_rpm * k, 2.0);
  const double lo2 = std::pow(cfg.mixer.omega_min_rpm * k, 2.0);
  const double hi2 = std::pow(cfg.mixer.omega_max_rpm * k, 2.0);
  const double s = cfg.mixer.collective_shift_max;
  const double c_lo = std::max(lo2, mean2 * (1.0 - s)), c_hi = std::min(hi2, mean2 * (1.0 + s));
  double best = 0.0;
  for (int i = 0; i <= 200000; ++i) {
    const double c = c_lo + (c_hi - c_lo) * i / 200000.0;
    // the largest symmetric difference a pair can take about c: c + a <= hi2, c - a >= lo2
    const double a = std::min(hi2 - c, c - lo2);
    best = std::max(best, a);
  }
  // roll/pitch: one pair, torque b d_cg (w2^2 - w4^2) = b d_cg 2a; yaw: all four, d 4a
  return axis == 2 ? cfg.rig.drag_coeff * 4.0 * best
                   : cfg.rig.thrust_coeff * cfg.rig.arm_length * 2.0 * best;
}

TEST(ConfigValidateAuthority, TorqueAuthorityMatchesASearchOverTheCollectiveBand) {
  RigConfig cfg = default_rig_config();
  for (double shift : {0.25, 0.05, 0.9}) {
    for (double hi : {5000.0, 3100.0, 6000.0}) {
      cfg.mixer.collective_shift_max = shift;
      cfg.mixer.omega_max_rpm = hi;
      for (int a = 0; a < kAxisCount; ++a) {
        SCOPED_TRACE(std::to_string(shift) + " " + std::to_string(hi) + " " + std::to_string(a));
        const double want = searched_authority(cfg, a);
        EXPECT_NEAR(axis_torque_authority(cfg, a), want, 2e-5 * want);  // the grid's step
      }
    }
  }
  // the shipped rig: about 1.4 N m on each axis, so its 0.5 N m integrator share fits
  const RigConfig d = default_rig_config();
  EXPECT_GT(axis_torque_authority(d, 0), 1.0);
  EXPECT_GT(axis_torque_authority(d, 2), 1.0);
}

TEST(ConfigValidateAuthority, LimitsTheRigCannotReachAreRefused) {
  // the integrator's share: at most the axis's authority
  RigConfig cfg = default_rig_config();
  const double roll = axis_torque_authority(cfg, 0);
  cfg.control.integral_limit_nm[0] = roll;
  EXPECT_TRUE(validate(cfg).ok) << validate(cfg).reason.c_str();
  cfg.control.integral_limit_nm[0] = std::nextafter(roll, 10.0);
  ConfigCheck c = validate(cfg);
  EXPECT_STREQ(c.key, "control.integral_limit_nm[0]");
  EXPECT_NE(std::string(c.reason.c_str()).find("the rotors can give on roll"), std::string::npos)
      << c.reason.c_str();
  // a narrow speed range takes the room away: the shipped 0.5 N m no longer fits on yaw
  cfg = default_rig_config();
  cfg.mixer.omega_min_rpm = 2900.0;
  cfg.mixer.omega_max_rpm = 3100.0;
  EXPECT_LT(axis_torque_authority(cfg, 2), 0.5);
  c = validate(cfg);
  EXPECT_STREQ(c.key, "control.integral_limit_nm[0]") << c.reason.c_str();
  cfg.control.integral_limit_nm = {0.0, 0.0, 0.0};  // integral action off: nothing to bound
  EXPECT_TRUE(validate(cfg).ok) << validate(cfg).reason.c_str();

  // the setpoint slew: at most the AHRS's rate range
  cfg = default_rig_config();
  cfg.control.rate_limit_dps[2] = cfg.can.ahrs_max_rate_dps;
  EXPECT_TRUE(validate(cfg).ok);
  cfg.control.rate_limit_dps[2] = std::nextafter(cfg.can.ahrs_max_rate_dps, 1e9);
  EXPECT_STREQ(validate(cfg).key, "control.rate_limit_dps[2]");

  // the ESC's raw step: at most 1 % of the mixer's speed range (4000 rpm shipped: 40 rpm)
  cfg = default_rig_config();
  cfg.esc.full_scale_rpm = 40.0 * kEscRawFullScale;  // 327,640 rpm: exactly 40 rpm per step
  EXPECT_TRUE(validate(cfg).ok) << validate(cfg).reason.c_str();
  cfg.esc.full_scale_rpm = std::nextafter(40.0 * kEscRawFullScale, 1e9);
  c = validate(cfg);
  EXPECT_STREQ(c.key, "esc.full_scale_rpm");
  EXPECT_NE(std::string(c.reason.c_str()).find("per raw command step"), std::string::npos)
      << c.reason.c_str();
}

TEST(ControllerNames, EveryNameAndNothingElse) {
  for (std::size_t i = 0; i < kControllerNames.size(); ++i) {
    ControllerKind k = ControllerKind::none;
    const std::string name = kControllerNames[i];
    ASSERT_TRUE(controller_from_name(name.data(), name.size(), k)) << name;
    EXPECT_EQ(static_cast<std::size_t>(k), i);
    EXPECT_STREQ(to_string(k), kControllerNames[i]);
  }
  ControllerKind k = ControllerKind::lqdg;
  for (const char* bad : {"", "lq", "lqrx", "LQR", "pid", "lqr "}) {
    EXPECT_FALSE(controller_from_name(bad, std::char_traits<char>::length(bad), k)) << bad;
  }
  EXPECT_EQ(k, ControllerKind::lqdg) << "untouched on failure";
  // Not NUL-terminated: only `len` characters count.
  EXPECT_TRUE(controller_from_name("lqrXYZ", 3, k));
  EXPECT_EQ(k, ControllerKind::lqr);
}

}  // namespace
}  // namespace lqdg
