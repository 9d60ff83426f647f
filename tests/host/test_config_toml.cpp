// The rig configuration file: the shipped config/rig.toml, the strict TOML loader (every
// refusal with file:line:col: key: reason) and the writer. validate() itself is
// tests/config/test_validate.cpp.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>

#include "lqdg/config/defaults.hpp"
#include "lqdg/config/validate.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg/host/config_toml.hpp"

namespace lqdg {
using namespace host;  // the TOML loader under test
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string shipped_text() {
  static const std::string text = read_text((std::string(LQDG_SOURCE_DIR) + "/config/rig.toml"));
  return text;
}

/// Where `key = ...` of [table] starts in `text`, or npos. `table` is the exact header text.
std::size_t find_key_line(const std::string& text, std::string_view table, std::string_view key) {
  const std::string header = "[" + std::string(table) + "]\n";
  std::size_t pos = text.find(header);
  if (pos == std::string::npos) return pos;
  pos += header.size();
  while (pos < text.size() && text[pos] != '[') {
    const std::size_t end = text.find('\n', pos);
    const std::string_view line(text.data() + pos,
                                (end == std::string::npos ? text.size() : end) - pos);
    if (line.substr(0, key.size()) == key && line.size() > key.size() &&
        (line[key.size()] == ' ' || line[key.size()] == '=')) {
      return pos;
    }
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  return std::string::npos;
}

/// `text` with the line `key = ...` of [table] replaced by `key = value` (removed if
/// `value` is empty). Fails the test if the key is not there, so edits cannot silently miss.
std::string with_value(std::string text, std::string_view table, std::string_view key,
                       std::string_view value) {
  const std::size_t pos = find_key_line(text, table, key);
  EXPECT_NE(pos, std::string::npos) << "[" << table << "] " << key << " not in the text";
  if (pos == std::string::npos) return text;
  std::size_t end = text.find('\n', pos);
  end = end == std::string::npos ? text.size() : end + 1;
  // Continuation comment lines (starting with spaces then '#') belong to the removed line.
  while (end < text.size() && text[end] == ' ') {
    const std::size_t e = text.find('\n', end);
    end = e == std::string::npos ? text.size() : e + 1;
  }
  const std::string replacement =
      value.empty() ? std::string() : std::string(key) + " = " + std::string(value) + "\n";
  text.replace(pos, end - pos, replacement);
  return text;
}

/// `text` with `line` inserted right after the [table] header.
std::string with_line_in(std::string text, std::string_view table, std::string_view line) {
  const std::string header = "[" + std::string(table) + "]\n";
  const std::size_t pos = text.find(header);
  EXPECT_NE(pos, std::string::npos) << header;
  if (pos == std::string::npos) return text;
  text.insert(pos + header.size(), std::string(line) + "\n");
  return text;
}

/// 1-based line number of `pos` in `text`.
int line_of(const std::string& text, std::size_t pos) {
  int line = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) line += text[i] == '\n' ? 1 : 0;
  return line;
}

Result<RigConfig> load(const std::string& text) {
  return load_config_string(text, "test.toml");
}

// ---------------------------------------------------------------- the shipped configuration

std::string paper_table1_path() {
  return std::string(LQDG_SOURCE_DIR) + "/config/paper-table1.toml";
}

/// `c` with the design weights of `d` (everything else of `c` kept).
RigConfig with_design_of(RigConfig c, const RigConfig& d) {
  c.design = d.design;
  return c;
}

TEST(ConfigFile, ShippedFileLoadsWithTheDefaults) {
  const Result<RigConfig> r = load_config_file((std::string(LQDG_SOURCE_DIR) + "/config/rig.toml"));
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(r.message().empty());
  const RigConfig& c = r.value();
  // LQIR-DG paper, Table 2 (realigned).
  EXPECT_EQ(c.rig.ixx, 0.02839);
  EXPECT_EQ(c.rig.iyy, 0.03066);
  EXPECT_EQ(c.rig.izz, 0.0439);
  EXPECT_EQ(c.rig.i_rotor, 4.4398e-5);
  EXPECT_EQ(c.rig.thrust_coeff, 3.13e-5);
  EXPECT_EQ(c.rig.drag_coeff, 3.2e-6);
  EXPECT_EQ(c.rig.omega_mean_rpm, 3000.0);
  EXPECT_EQ(c.rig.arm_length, 0.2);
  EXPECT_EQ(c.loop.period_s, 0.002);
  EXPECT_EQ(c.design.augmentation, Augmentation::angle_integral);
  EXPECT_EQ(c.design.game_state_count(), 3);
  EXPECT_EQ(c.design.model, DesignModel::delay_aware);
  EXPECT_EQ(c.design.rotor_tau_s, 0.02);
  EXPECT_EQ(c.design.sensor_latency_s, 0.001);
  // Bryson's rule, the same on every axis: rate 0.5 rad/s, angle 0.05 rad, integral 0.02 rad s,
  // torque 0.5 N m; R_d = 4R (twice the smallest admissible R_d of the delay-aware model).
  const double q[3] = {1.0 / (0.5 * 0.5), 1.0 / (0.05 * 0.05), 1.0 / (0.02 * 0.02)};
  const double r_bryson = 1.0 / (0.5 * 0.5);
  for (std::size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(kAxisNames[a]);
    for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(c.design.game[a].q[i], q[i], 1e-12 * q[i]);
    EXPECT_EQ(c.design.game[a].q[0], 4.0);
    EXPECT_EQ(c.design.game[a].q[1], 400.0);
    EXPECT_EQ(c.design.game[a].q[2], 2500.0);
    EXPECT_EQ(c.design.game[a].q[3], 0.0);
    EXPECT_EQ(c.design.game[a].r, 4.0);
    EXPECT_NEAR(c.design.game[a].r, r_bryson, 1e-12);
    EXPECT_EQ(c.design.game[a].rd, 4.0 * c.design.game[a].r);
    EXPECT_EQ(c.design.game[a].rd, 16.0);
    // The LQR baseline: the first two game weights, the same R.
    EXPECT_EQ(c.design.lqr[a].q[0], c.design.game[a].q[0]);
    EXPECT_EQ(c.design.lqr[a].q[1], c.design.game[a].q[1]);
    EXPECT_EQ(c.design.lqr[a].r, c.design.game[a].r);
  }
  EXPECT_EQ(c.control.controller, ControllerKind::lqdg);
  EXPECT_EQ(c.control.angle_limit_deg, (std::array<double, 3>{30.0, 30.0, 180.0}));
  EXPECT_EQ(c.control.rate_limit_dps, (std::array<double, 3>{20.0, 20.0, 20.0}));
  EXPECT_EQ(c.control.integral_limit_nm, (std::array<double, 3>{0.5, 0.5, 0.5}));
  EXPECT_EQ(c.control.bumpless_tau_s, 0.5);
  EXPECT_EQ(c.mixer.omega_min_rpm, 1000.0);
  EXPECT_EQ(c.mixer.omega_max_rpm, 5000.0);
  EXPECT_EQ(c.mixer.collective_shift_max, 0.25);
  EXPECT_EQ(c.esc.full_scale_rpm, 6000.0);
  EXPECT_EQ(c.failsafe.ahrs_timeout_s, 0.02);
  EXPECT_EQ(c.failsafe.esc_timeout_s, 0.1);
  EXPECT_EQ(c.failsafe.loop_late_s, 0.01);
  EXPECT_EQ(c.failsafe.arming_ramp_s, 2.0);
  EXPECT_EQ(c.failsafe.operator_timeout_s, 0.5);
  EXPECT_EQ(c.failsafe.rest_rate_dps, 5.0);
  EXPECT_EQ(c.commands.time_window_s, 2.0);
  EXPECT_EQ(c.commands.max_rate_hz, 200.0);
  EXPECT_EQ(c.can.node_id, 10);
  EXPECT_EQ(c.can.ahrs_node_id, 20);
  EXPECT_EQ(c.can.esc_node_ids, (std::array<int, 4>{0, 0, 0, 0}));
  EXPECT_EQ(c.can.ahrs_max_rate_dps, 2000.0);
  EXPECT_EQ(c.can.ahrs_max_norm_error, 0.01);
  EXPECT_EQ(c.can.ahrs_max_age_s, 0.01);
  EXPECT_EQ(c.can.ahrs_time_base, AhrsTimeBase::reception);
  // The firmware's constexpr copy is the same configuration.
  EXPECT_EQ(c, default_rig_config());
}

TEST(ConfigFile, PaperTable1FileLoadsWithThePapersNumbers) {
  const Result<RigConfig> r = load_config_file(paper_table1_path());
  ASSERT_TRUE(r.ok()) << r.message();
  const RigConfig& c = r.value();
  EXPECT_EQ(c.design.augmentation, Augmentation::angle_integral);
  // Table 1 folded onto [rate, angle, ∫(ref - angle)]: angle weight += ∫rate weight.
  const double roll[3] = {7.91, 0.01 + 631.85, 214.28};
  const double pitch[3] = {9853.09, 0.12 + 0.01, 873.93};
  const double yaw[3] = {1.81e-4, 4.5e-4 + 3e-6, 1.7e-5};
  const double* game[3] = {roll, pitch, yaw};
  for (std::size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(kAxisNames[a]);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(c.design.game[a].q[i], game[a][i], 1e-12 * (1.0 + game[a][i]));
    }
    EXPECT_EQ(c.design.game[a].q[3], 0.0);
    EXPECT_EQ(c.design.game[a].r, 1.0);
    // The paper's R_d, except pitch: 1.2577 has no saddle point for the pitch weights at 2 ms
    // (see config/paper-table1.toml and the rig cases of tests/data/riccati_reference.json).
    EXPECT_EQ(c.design.game[a].rd, a == 1 ? 55.0 : 1.2577);
    EXPECT_NEAR(c.design.lqr[a].q[0], game[a][0], 1e-12 * (1.0 + game[a][0]));
    EXPECT_NEAR(c.design.lqr[a].q[1], game[a][1], 1e-12 * (1.0 + game[a][1]));
    EXPECT_EQ(c.design.lqr[a].r, 1.0);
  }
  EXPECT_EQ(c.design.game[0].q[1], 631.86);
  EXPECT_EQ(c.design.game[1].q[1], 0.13);
  EXPECT_EQ(c.design.game[2].q[1], 4.53e-4);
  // Everything outside [design] is the shipped configuration.
  EXPECT_NE(c.design, default_rig_config().design);
  EXPECT_EQ(with_design_of(default_rig_config(), c), c);
}

TEST(ConfigFile, DefaultPathIsTheSourceTreeConfig) {
  EXPECT_EQ(std::string((std::string(LQDG_SOURCE_DIR) + "/config/rig.toml")), std::string(LQDG_SOURCE_DIR) + "/config/rig.toml");
}

TEST(ConfigFile, IntegersAreAcceptedForFloats) {
  std::string text = with_value(shipped_text(), "rig", "omega_mean_rpm", "3000");
  text = with_value(text, "design.game.roll", "r", "2");
  text = with_value(text, "design.lqr.yaw", "q", "[0, 1]");
  text = with_value(text, "control", "angle_limit_deg", "[20, 25.5, 180]");
  text = with_value(text, "control", "bumpless_tau_s", "1");
  text = with_value(text, "mixer", "omega_min_rpm", "0");
  text = with_value(text, "esc", "full_scale_rpm", "7000");
  text = with_value(text, "failsafe", "arming_ramp_s", "3");
  text = with_value(text, "failsafe", "operator_timeout_s", "1");
  text = with_value(text, "commands", "max_rate_hz", "50");
  const Result<RigConfig> r = load(text);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().rig.omega_mean_rpm, 3000.0);
  EXPECT_EQ(r.value().design.game[0].r, 2.0);
  EXPECT_EQ(r.value().design.lqr[2].q[0], 0.0);
  EXPECT_EQ(r.value().design.lqr[2].q[1], 1.0);
  EXPECT_EQ(r.value().control.angle_limit_deg, (std::array<double, 3>{20.0, 25.5, 180.0}));
  EXPECT_EQ(r.value().control.bumpless_tau_s, 1.0);
  EXPECT_EQ(r.value().mixer.omega_min_rpm, 0.0);
  EXPECT_EQ(r.value().esc.full_scale_rpm, 7000.0);
  EXPECT_EQ(r.value().failsafe.arming_ramp_s, 3.0);
  EXPECT_EQ(r.value().failsafe.operator_timeout_s, 1.0);
  EXPECT_EQ(r.value().commands.max_rate_hz, 50.0);
}

TEST(ConfigFile, EveryControllerNameLoads) {
  const ControllerKind kinds[] = {ControllerKind::lqdg, ControllerKind::lqir, ControllerKind::lqr,
                                  ControllerKind::none};
  static_assert(static_cast<int>(std::size(kinds)) == kControllerKindCount);
  for (const ControllerKind k : kinds) {
    SCOPED_TRACE(to_string(k));
    const Result<RigConfig> r = load(with_value(shipped_text(), "control", "controller",
                                           "\"" + std::string(to_string(k)) + "\""));
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_EQ(r.value().control.controller, k);
  }
  EXPECT_STREQ(to_string(ControllerKind::lqir), "lqir");
  EXPECT_STREQ(to_string(static_cast<ControllerKind>(9)), "unknown");
}

TEST(ConfigFile, Paper4StateTakesFourRawWeights) {
  std::string text = with_value(shipped_text(), "design", "augmentation", "\"paper_4state\"");
  text = with_value(text, "design.game.roll", "q", "[7.91, 0.01, 631.85, 214.28]");
  text = with_value(text, "design.game.pitch", "q", "[9853.09, 0.12, 0.01, 873.93]");
  text = with_value(text, "design.game.yaw", "q", "[1.81e-4, 4.5e-4, 3e-6, 1.7e-5]");
  const Result<RigConfig> r = load(text);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().design.augmentation, Augmentation::paper_4state);
  EXPECT_EQ(r.value().design.game_state_count(), 4);
  EXPECT_EQ(r.value().design.game[0].q[1], 0.01);
  EXPECT_EQ(r.value().design.game[0].q[3], 214.28);
  EXPECT_EQ(r.value().design.game[2].q[2], 3e-6);
}

TEST(ConfigFile, Paper4StateRefusesThreeWeights) {
  const std::string text = with_value(shipped_text(), "design", "augmentation", "\"paper_4state\"");
  const Result<RigConfig> r = load(text);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("design.game.roll.q"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("4"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("paper_4state"), std::string::npos) << r.message();
}

// ------------------------------------------------------------------------------ round trip

TEST(ConfigToml, RoundTripOfTheDefault) {
  const std::string text = to_toml(default_rig_config());
  const Result<RigConfig> r = load_config_string(text);
  ASSERT_TRUE(r.ok()) << r.message() << "\n" << text;
  EXPECT_EQ(r.value(), default_rig_config());
}

TEST(ConfigToml, RoundTripIsExactForAwkwardNumbers) {
  RigConfig c = default_rig_config();
  c.rig.ixx = 0.1 + 0.2;  // 0.30000000000000004
  c.rig.iyy = 1e-3 / 3.0;                  // 17 digits, above i_rotor
  c.rig.izz = std::nextafter(100.0, 0.0);  // just inside the plausible range
  c.rig.i_rotor = std::nextafter(4.4398e-5, 1.0);
  c.rig.omega_mean_rpm = 3000.0;  // must come back from "3000.0", not be mistaken
  c.loop.period_s = 0.1;          // boundary value accepted
  c.design.augmentation = Augmentation::paper_4state;
  c.design.game[0].q = {7.91, 0.01, 631.85, 214.28};
  c.design.game[1].q = {0.0, 1.0 / 3.0, 0.0, 2e22};
  c.design.game[2].q = {1.81e-4, 4.5e-4, 3e-6, 1.7e-5};
  c.design.game[1].rd = 5e-324;  // smallest subnormal is still > 0
  c.design.lqr[1].q = {0.0, 7.0};
  c.control.controller = ControllerKind::lqr;
  c.control.angle_limit_deg = {0.1 + 0.2, std::nextafter(30.0, 0.0), 180.0};
  c.control.rate_limit_dps = {1e-300, 1.0 / 3.0, 30.0};
  c.control.integral_limit_nm = {0.0, 5e-324, 0.5};
  c.control.bumpless_tau_s = 1.0 / 7.0;
  c.mixer.omega_min_rpm = 0.0;                          // boundary value accepted
  c.mixer.omega_max_rpm = std::nextafter(3000.0, 1e9);  // just above the mean
  c.mixer.collective_shift_max = 0.9;                   // boundary value accepted
  c.esc.full_scale_rpm = c.mixer.omega_max_rpm;         // boundary value accepted
  c.failsafe.ahrs_timeout_s = 0.1;                      // == loop.period_s, accepted
  c.failsafe.esc_timeout_s = 10.0;                      // boundary value accepted
  c.failsafe.loop_late_s = std::nextafter(0.1, 1.0);    // just above the period
  c.failsafe.arming_ramp_s = 60.0;                      // boundary value accepted
  c.failsafe.operator_timeout_s = 0.2;                  // == 2 loop.period_s, accepted
  c.failsafe.rest_rate_dps = 1.0 / 3.0;
  c.commands.time_window_s = 0.1 + 0.2;
  c.commands.max_rate_hz = 100000.0;                    // boundary value accepted
  ASSERT_TRUE(validate(c).ok) << validate(c).key << ": " << validate(c).reason.c_str();
  const std::string text = to_toml(c);
  const Result<RigConfig> r = load_config_string(text);
  ASSERT_TRUE(r.ok()) << r.message() << "\n" << text;
  EXPECT_EQ(r.value(), c) << text;
  EXPECT_EQ(r.value().rig.ixx, 0.1 + 0.2);
  EXPECT_EQ(r.value().design.game[1].rd, 5e-324);
  EXPECT_EQ(r.value().control.angle_limit_deg[0], 0.1 + 0.2);
  EXPECT_EQ(r.value().control.integral_limit_nm[1], 5e-324);
  EXPECT_EQ(r.value().mixer.omega_max_rpm, std::nextafter(3000.0, 1e9));
  EXPECT_EQ(r.value().failsafe.loop_late_s, std::nextafter(0.1, 1.0));
}

TEST(ConfigToml, RoundTripOfEveryController) {
  for (const ControllerKind k :
       {ControllerKind::lqdg, ControllerKind::lqir, ControllerKind::lqr, ControllerKind::none}) {
    SCOPED_TRACE(to_string(k));
    RigConfig c = default_rig_config();
    c.control.controller = k;
    const std::string text = to_toml(c);
    EXPECT_NE(text.find("controller = \"" + std::string(to_string(k)) + "\""), std::string::npos)
        << text;
    const Result<RigConfig> r = load_config_string(text);
    ASSERT_TRUE(r.ok()) << r.message() << "\n" << text;
    EXPECT_EQ(r.value(), c);
  }
}

TEST(ConfigToml, WritesEveryTable) {
  const std::string text = to_toml(default_rig_config());
  for (const char* header :
       {"[rig]\n", "[loop]\n", "[design]\n", "[design.game.roll]\n", "[design.lqr.yaw]\n",
        "[control]\n", "[mixer]\n", "[esc]\n", "[failsafe]\n", "[can]\n", "[commands]\n"}) {
    EXPECT_NE(text.find(header), std::string::npos) << header << "\n" << text;
  }
  EXPECT_NE(text.find("angle_limit_deg = [30.0, 30.0, 180.0]\n"), std::string::npos) << text;
  EXPECT_NE(text.find("full_scale_rpm = 6000.0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("esc_node_ids = [0, 0, 0, 0]\n"), std::string::npos) << text;
  EXPECT_NE(text.find("ahrs_time_base = \"reception\"\n"), std::string::npos) << text;
}

TEST(ConfigToml, RoundTripOfTheCanTable) {
  RigConfig c = default_rig_config();
  c.can.node_id = 127;
  c.can.ahrs_node_id = 1;
  c.can.esc_node_ids = {0, 126, 5, 6};
  c.can.ahrs_max_rate_dps = 1234.5;
  c.can.ahrs_max_norm_error = 0.5;
  c.can.ahrs_max_age_s = 1.0;  // the upper bound is accepted
  c.can.ahrs_time_base = AhrsTimeBase::message;
  ASSERT_TRUE(validate(c).ok) << validate(c).reason.c_str();
  const Result<RigConfig> r = load_config_string(to_toml(c), "roundtrip.toml");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().can, c.can);
}

TEST(ConfigToml, RoundTripOfTheShippedFiles) {
  for (const std::string& path : {std::string((std::string(LQDG_SOURCE_DIR) + "/config/rig.toml")), paper_table1_path()}) {
    SCOPED_TRACE(path);
    const Result<RigConfig> a = load_config_file(path);
    ASSERT_TRUE(a.ok()) << a.message();
    const Result<RigConfig> b = load_config_string(to_toml(a.value()));
    ASSERT_TRUE(b.ok()) << b.message();
    EXPECT_EQ(a.value(), b.value());
  }
}

// ---------------------------------------------------------------------------- refusals

void expect_refused(const Result<RigConfig>& r, std::string_view must_contain,
                    std::string_view also = {}) {
  EXPECT_FALSE(r.ok()) << "accepted although it should be refused for " << must_contain;
  EXPECT_NE(r.message().find(must_contain), std::string::npos)
      << "error does not name '" << must_contain << "': " << r.message();
  if (!also.empty()) {
    EXPECT_NE(r.message().find(also), std::string::npos)
        << "error does not mention '" << also << "': " << r.message();
  }
  EXPECT_EQ(r.message().rfind("test.toml", 0), 0U) << "error does not start with the file: " << r.message();
}

TEST(ConfigRefuse, UnknownKeyInRig) {
  const std::string text = with_line_in(shipped_text(), "rig", "ixxx = 0.02839");
  const Result<RigConfig> r = load(text);
  expect_refused(r, "rig.ixxx: unknown ");
  // Located at the key's line (the line right after the [rig] header).
  const int line = line_of(text, text.find("\nixxx = ") + 1);
  EXPECT_EQ(r.message().rfind("test.toml:" + std::to_string(line) + ":1:", 0), 0U) << r.message();
}

TEST(ConfigRefuse, UnknownKeyDeepInDesign) {
  expect_refused(load(with_line_in(shipped_text(), "design.game.pitch", "rdd = 1.0")),
                 "design.game.pitch.rdd: unknown ");
  expect_refused(load(with_line_in(shipped_text(), "design.lqr.yaw", "rd = 1.0")),
                 "design.lqr.yaw.rd: unknown ");
  expect_refused(load(with_line_in(shipped_text(), "loop", "period = 0.002")),
                 "loop.period: unknown ");
  expect_refused(load(with_line_in(shipped_text(), "design", "augmentaton = \"paper_4state\"")),
                 "design.augmentaton: unknown ");
}

TEST(ConfigRefuse, UnknownKeyInTheNewTables) {
  const Result<RigConfig> c =
      load(with_line_in(shipped_text(), "control", "angle_limit = [30.0, 30.0, 180.0]"));
  expect_refused(c, "control.angle_limit: unknown ", "valid in [control]: controller");
  EXPECT_NE(c.message().find("bumpless_tau_s"), std::string::npos) << c.message();
  expect_refused(load(with_line_in(shipped_text(), "control", "controllers = \"lqr\"")),
                 "control.controllers: unknown ");
  expect_refused(load(with_line_in(shipped_text(), "mixer", "omega_min = 1000.0")),
                 "mixer.omega_min: unknown ", "collective_shift_max");
  expect_refused(load(with_line_in(shipped_text(), "esc", "full_scale = 6000.0")),
                 "esc.full_scale: unknown ", "full_scale_rpm");
  expect_refused(load(with_line_in(shipped_text(), "failsafe", "ahrs_timeout = 0.02")),
                 "failsafe.ahrs_timeout: unknown ", "arming_ramp_s");
  expect_refused(load(with_line_in(shipped_text(), "failsafe", "rc_timeout_s = 0.1")),
                 "failsafe.rc_timeout_s: unknown ");
  expect_refused(load(with_line_in(shipped_text(), "commands", "window_s = 2.0")),
                 "commands.window_s: unknown ", "time_window_s");
  // Located at the key's line.
  const std::string text = with_line_in(shipped_text(), "esc", "full_scale = 6000.0");
  const int line = line_of(text, text.find("\nfull_scale = ") + 1);
  EXPECT_EQ(load(text).message().rfind("test.toml:" + std::to_string(line) + ":1:", 0), 0U)
      << load(text).message();
}

TEST(ConfigRefuse, UnknownTables) {
  expect_refused(load(shipped_text() + "\n[rigg]\nixx = 1.0\n"), "rigg: unknown ");
  expect_refused(load(shipped_text() + "\n[design.game.rol]\nq = [1.0, 1.0, 1.0]\n"),
                 "design.game.rol: unknown ");
  expect_refused(load(shipped_text() + "\n[design.lqr.roll.extra]\nx = 1\n"),
                 "design.lqr.roll.extra: unknown ");
  expect_refused(load("version = 2\n" + shipped_text()), "version: unknown ");
  expect_refused(load(shipped_text() + "\n[control.roll]\nangle_limit_deg = 30.0\n"),
                 "control.roll: unknown ");
  expect_refused(load(shipped_text() + "\n[mixers]\nomega_min_rpm = 1000.0\n"),
                 "mixers: unknown ", "failsafe");
  expect_refused(load(shipped_text() + "\n[esc.front]\nfull_scale_rpm = 6000.0\n"),
                 "esc.front: unknown ");
}

struct KeyCase {
  const char* table;
  const char* key;
};

void PrintTo(const KeyCase& k, std::ostream* os) {
  *os << k.table << "." << k.key;
}

class ConfigMissingKey : public ::testing::TestWithParam<KeyCase> {};

TEST_P(ConfigMissingKey, IsRefusedWithItsName) {
  const KeyCase k = GetParam();
  const std::string dotted = std::string(k.table) + "." + k.key;
  expect_refused(load(with_value(shipped_text(), k.table, k.key, "")), dotted, "missing");
}

constexpr KeyCase kEveryKey[] = {
    {"rig", "ixx"},
    {"rig", "iyy"},
    {"rig", "izz"},
    {"rig", "i_rotor"},
    {"rig", "thrust_coeff"},
    {"rig", "drag_coeff"},
    {"rig", "omega_mean_rpm"},
    {"rig", "arm_length"},
    {"loop", "period_s"},
    {"design", "augmentation"},
    {"design", "model"},
    {"design", "rotor_tau_s"},
    {"design", "sensor_latency_s"},
    {"design.game.roll", "q"},
    {"design.game.roll", "r"},
    {"design.game.roll", "rd"},
    {"design.game.pitch", "q"},
    {"design.game.pitch", "r"},
    {"design.game.pitch", "rd"},
    {"design.game.yaw", "q"},
    {"design.game.yaw", "r"},
    {"design.game.yaw", "rd"},
    {"design.lqr.roll", "q"},
    {"design.lqr.roll", "r"},
    {"design.lqr.pitch", "q"},
    {"design.lqr.pitch", "r"},
    {"design.lqr.yaw", "q"},
    {"design.lqr.yaw", "r"},
    {"control", "controller"},
    {"control", "angle_limit_deg"},
    {"control", "rate_limit_dps"},
    {"control", "integral_limit_nm"},
    {"control", "bumpless_tau_s"},
    {"mixer", "omega_min_rpm"},
    {"mixer", "omega_max_rpm"},
    {"mixer", "collective_shift_max"},
    {"esc", "full_scale_rpm"},
    {"failsafe", "ahrs_timeout_s"},
    {"failsafe", "esc_timeout_s"},
    {"failsafe", "loop_late_s"},
    {"failsafe", "arming_ramp_s"},
    {"failsafe", "operator_timeout_s"},
    {"failsafe", "rest_rate_dps"},
    {"can", "node_id"},
    {"can", "ahrs_node_id"},
    {"can", "esc_node_ids"},
    {"can", "ahrs_max_rate_dps"},
    {"can", "ahrs_max_norm_error"},
    {"can", "ahrs_max_age_s"},
    {"can", "ahrs_time_base"},
    {"commands", "time_window_s"},
    {"commands", "max_rate_hz"},
};

// Every key of the shipped file is in kEveryKey (so a key added to the file without a test of
// its absence fails here), and the list has no key the file lacks.
TEST(ConfigMissingKeyList, CoversEveryKeyOfTheShippedFile) {
  const std::string text = shipped_text();
  std::size_t keys_in_file = 0;
  std::string table;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#' || line[0] == ' ') continue;
    if (line[0] == '[') {
      table = line.substr(1, line.find(']') - 1);
      continue;
    }
    const std::string key = line.substr(0, line.find_first_of(" ="));
    ++keys_in_file;
    bool listed = false;
    for (const KeyCase& k : kEveryKey) listed = listed || (table == k.table && key == k.key);
    EXPECT_TRUE(listed) << "[" << table << "] " << key << " is not in kEveryKey";
  }
  EXPECT_EQ(keys_in_file, std::size(kEveryKey));
  for (const KeyCase& k : kEveryKey) {
    EXPECT_NE(find_key_line(text, k.table, k.key), std::string::npos) << k.table << "." << k.key;
  }
}

std::string key_case_name(const ::testing::TestParamInfo<KeyCase>& info) {
  std::string s = std::string(info.param.table) + "_" + info.param.key;
  for (char& ch : s) ch = ch == '.' ? '_' : ch;
  return s;
}

INSTANTIATE_TEST_SUITE_P(EveryKey, ConfigMissingKey, ::testing::ValuesIn(kEveryKey), key_case_name);

/// `text` without the table `[name]` (its header up to the next table header or the end).
std::string without_table(std::string text, std::string_view name) {
  const std::string header = "[" + std::string(name) + "]\n";
  const std::size_t from = text.find(header);
  EXPECT_NE(from, std::string::npos) << header;
  if (from == std::string::npos) return text;
  const std::size_t to = text.find("\n[", from + 1);
  text.erase(from, to == std::string::npos ? std::string::npos : to + 1 - from);
  return text;
}

TEST(ConfigRefuse, MissingTables) {
  // Drop everything from "[loop]" up to the next table header.
  std::string text = shipped_text();
  const std::size_t from = text.find("[loop]\n");
  ASSERT_NE(from, std::string::npos);
  const std::size_t to = text.find("\n[", from + 1);
  ASSERT_NE(to, std::string::npos);
  text.erase(from, to + 1 - from);
  expect_refused(load(text), "loop", "missing");

  std::string no_yaw = shipped_text();
  const std::size_t y = no_yaw.find("[design.lqr.yaw]\n");
  ASSERT_NE(y, std::string::npos);
  no_yaw.erase(y);
  expect_refused(load(no_yaw), "design.lqr.yaw", "missing");

  expect_refused(load_config_string("", "test.toml"), "rig", "missing");

  for (const char* t : {"control", "mixer", "esc", "failsafe", "can", "commands"}) {
    SCOPED_TRACE(t);
    expect_refused(load(without_table(shipped_text(), t)), t, "missing required table");
  }
}

TEST(ConfigRefuse, WrongTypes) {
  expect_refused(load(with_value(shipped_text(), "rig", "ixx", "\"0.02839\"")), "rig.ixx",
                 "string");
  expect_refused(load(with_value(shipped_text(), "loop", "period_s", "true")), "loop.period_s",
                 "boolean");
  expect_refused(
      load(with_value(shipped_text(), "design.game.roll", "q", "[7.91, \"631.86\", 214.28]")),
      "design.game.roll.q[1]", "string");
  expect_refused(load(with_value(shipped_text(), "design.lqr.pitch", "q", "9853.09")),
                 "design.lqr.pitch.q", "array");
  expect_refused(load(with_value(shipped_text(), "design", "augmentation", "1")),
                 "design.augmentation", "string");
  expect_refused(load(with_value(shipped_text(), "design.game.yaw", "rd", "{ value = 1.0 }")),
                 "design.game.yaw.rd", "table");
  expect_refused(load(with_value(shipped_text(), "design", "model", "\"pade\"")),
                 "design.model", "delay_aware");
  expect_refused(load(with_value(shipped_text(), "design", "rotor_tau_s", "\"20 ms\"")),
                 "design.rotor_tau_s", "string");
  expect_refused(load(with_value(shipped_text(), "design", "rotor_tau_s", "0.0")),
                 "design.rotor_tau_s", "(0, 0.5]");
  expect_refused(load(with_value(shipped_text(), "design", "rotor_tau_s", "0.6")),
                 "design.rotor_tau_s", "(0, 0.5]");
  expect_refused(load(with_value(shipped_text(), "design", "sensor_latency_s", "-0.001")),
                 "design.sensor_latency_s", "[0, 7 x loop.period_s]");
  expect_refused(load(with_value(shipped_text(), "design", "sensor_latency_s", "0.0141")),
                 "design.sensor_latency_s", "[0, 7 x loop.period_s]");
  expect_refused(load("rig = 1\n"), "rig", "table");

  // The new tables.
  expect_refused(load(with_value(shipped_text(), "control", "controller", "0")),
                 "control.controller", "expected a string");
  expect_refused(load(with_value(shipped_text(), "control", "controller", "[\"lqdg\"]")),
                 "control.controller", "array");
  expect_refused(load(with_value(shipped_text(), "control", "angle_limit_deg", "30.0")),
                 "control.angle_limit_deg", "floating-point");
  expect_refused(
      load(with_value(shipped_text(), "control", "rate_limit_dps", "[30.0, \"30\", 30.0]")),
      "control.rate_limit_dps[1]", "string");
  expect_refused(
      load(with_value(shipped_text(), "control", "integral_limit_nm", "[0.5, 0.5, true]")),
      "control.integral_limit_nm[2]", "boolean");
  expect_refused(load(with_value(shipped_text(), "control", "bumpless_tau_s", "\"0.5\"")),
                 "control.bumpless_tau_s", "without quotes");
  expect_refused(load(with_value(shipped_text(), "mixer", "omega_min_rpm", "true")),
                 "mixer.omega_min_rpm", "boolean");
  expect_refused(load(with_value(shipped_text(), "mixer", "omega_max_rpm", "[5000.0]")),
                 "mixer.omega_max_rpm", "array");
  expect_refused(load(with_value(shipped_text(), "mixer", "collective_shift_max", "\"25%\"")),
                 "mixer.collective_shift_max", "string");
  expect_refused(load(with_value(shipped_text(), "esc", "full_scale_rpm", "{ rpm = 6000.0 }")),
                 "esc.full_scale_rpm", "table");
  expect_refused(load(with_value(shipped_text(), "failsafe", "ahrs_timeout_s", "\"20ms\"")),
                 "failsafe.ahrs_timeout_s", "string");
  expect_refused(load(with_value(shipped_text(), "failsafe", "esc_timeout_s", "false")),
                 "failsafe.esc_timeout_s", "boolean");
  expect_refused(load(with_value(shipped_text(), "failsafe", "loop_late_s", "1979-05-27")),
                 "failsafe.loop_late_s", "date");
  expect_refused(load(with_value(shipped_text(), "failsafe", "arming_ramp_s", "[2.0]")),
                 "failsafe.arming_ramp_s", "array");
  // [can]: node IDs are integers, not floats or strings
  expect_refused(load(with_value(shipped_text(), "can", "node_id", "10.0")), "can.node_id",
                 "without a decimal point");
  expect_refused(load(with_value(shipped_text(), "can", "ahrs_node_id", "\"20\"")),
                 "can.ahrs_node_id", "without quotes");
  expect_refused(load(with_value(shipped_text(), "can", "node_id", "99999999999")),
                 "can.node_id", "out of range");
  expect_refused(load(with_value(shipped_text(), "can", "esc_node_ids", "[1, 2, 3.5, 4]")),
                 "can.esc_node_ids[2]", "expected an integer");
  expect_refused(load(with_value(shipped_text(), "can", "esc_node_ids", "[1, 2, 3]")),
                 "can.esc_node_ids", "got 3 entries");
  expect_refused(load(with_value(shipped_text(), "can", "esc_node_ids", "0")),
                 "can.esc_node_ids", "array");
  expect_refused(load(with_value(shipped_text(), "can", "ahrs_time_base", "\"gps\"")),
                 "can.ahrs_time_base", "\"reception\"");
  expect_refused(load(with_value(shipped_text(), "can", "ahrs_max_age_s", "\"10ms\"")),
                 "can.ahrs_max_age_s", "string");
  expect_refused(load(with_line_in(shipped_text(), "can", "bitrate = 1000000")),
                 "can.bitrate: unknown ");
  for (const char* t : {"control", "mixer", "esc", "failsafe", "can", "commands"}) {
    SCOPED_TRACE(t);
    expect_refused(load(std::string(t) + " = 1\n" + without_table(shipped_text(), t)), t,
                   "expected a table [" + std::string(t) + "], got an integer");
  }
}

TEST(ConfigRefuse, WrongArrayLengths) {
  expect_refused(
      load(with_value(shipped_text(), "design.game.roll", "q", "[7.91, 0.01, 631.85, 214.28]")),
      "design.game.roll.q", "got 4 entries");
  expect_refused(load(with_value(shipped_text(), "design.game.yaw", "q", "[1.0, 1.0]")),
                 "design.game.yaw.q", "got 2 entries");
  expect_refused(load(with_value(shipped_text(), "design.lqr.pitch", "q", "[1.0, 1.0, 1.0]")),
                 "design.lqr.pitch.q", "got 3 entries");
  expect_refused(load(with_value(shipped_text(), "design.lqr.roll", "q", "[]")),
                 "design.lqr.roll.q", "got 0 entries");
  expect_refused(load(with_value(shipped_text(), "control", "angle_limit_deg", "[30.0, 30.0]")),
                 "control.angle_limit_deg", "got 2 entries");
  expect_refused(
      load(with_value(shipped_text(), "control", "rate_limit_dps", "[30.0, 30.0, 30.0, 30.0]")),
      "control.rate_limit_dps", "got 4 entries");
  expect_refused(load(with_value(shipped_text(), "control", "integral_limit_nm", "[0.5]")),
                 "control.integral_limit_nm", "got 1 entry");
  const Result<RigConfig> r = load(with_value(shipped_text(), "control", "integral_limit_nm", "[]"));
  expect_refused(r, "control.integral_limit_nm", "got 0 entries");
  EXPECT_NE(r.message().find("[roll, pitch, yaw]"), std::string::npos) << r.message();
}

TEST(ConfigRefuse, UnknownAugmentationListsTheValidOnes) {
  const Result<RigConfig> r =
      load(with_value(shipped_text(), "design", "augmentation", "\"angle-integral\""));
  expect_refused(r, "design.augmentation", "'angle-integral'");
  EXPECT_NE(r.message().find("\"angle_integral\""), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("\"paper_4state\""), std::string::npos) << r.message();
}

TEST(ConfigRefuse, UnknownControllerListsTheValidOnes) {
  for (const char* bad : {"\"lqdg-game\"", "\"LQR\"", "\"\""}) {
    SCOPED_TRACE(bad);
    const std::string text = with_value(shipped_text(), "control", "controller", bad);
    const Result<RigConfig> r = load(text);
    expect_refused(r, "control.controller",
                   "unknown controller '" + std::string(bad).substr(1, std::strlen(bad) - 2) + "'");
    EXPECT_NE(r.message().find("\"lqdg\", \"lqir\", \"lqr\", \"none\""), std::string::npos) << r.message();
    // Located at the value.
    const int line = line_of(text, find_key_line(text, "control", "controller"));
    EXPECT_EQ(r.message().rfind("test.toml:" + std::to_string(line) + ":14: control.controller", 0), 0U)
        << r.message();
  }
  const Result<RigConfig> missing = load(with_value(shipped_text(), "control", "controller", ""));
  expect_refused(missing, "control.controller", "add 'controller = \"lqdg\"' to [control]");
  EXPECT_NE(missing.message().find("\"none\""), std::string::npos) << missing.message();
}

TEST(ConfigRefuse, SyntaxErrorHasLineAndColumn) {
  const std::string text = with_value(shipped_text(), "rig", "izz", "0.0439 0.1");
  const int line = line_of(text, find_key_line(text, "rig", "izz"));
  const Result<RigConfig> r = load(text);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind("test.toml:" + std::to_string(line) + ":", 0), 0U) << r.message();
  EXPECT_NE(r.message().find("syntax"), std::string::npos) << r.message();

  const Result<RigConfig> dup = load(with_line_in(shipped_text(), "rig", "ixx = 1.0"));
  EXPECT_FALSE(dup.ok());
  EXPECT_NE(dup.message().find("test.toml:"), std::string::npos) << dup.message();
  EXPECT_NE(dup.message().find("ixx"), std::string::npos) << dup.message();  // redefinition of ixx
}

class ConfigNonPositive : public ::testing::TestWithParam<const char*> {};

TEST_P(ConfigNonPositive, RigValueIsRefused) {
  const std::string key = GetParam();
  for (const char* bad : {"0.0", "-0.1", "0", "-0.0"}) {
    SCOPED_TRACE(bad);
    const std::string text = with_value(shipped_text(), "rig", key, bad);
    const Result<RigConfig> r = load(text);
    expect_refused(r, "rig." + key, "must be > 0");
    // Located at the value: the key's line, the column after "key = ".
    const int line = line_of(text, find_key_line(text, "rig", key));
    const std::string loc =
        "test.toml:" + std::to_string(line) + ":" + std::to_string(key.size() + 4) + ": rig.";
    EXPECT_EQ(r.message().rfind(loc, 0), 0U) << r.message();
  }
}

INSTANTIATE_TEST_SUITE_P(Rig, ConfigNonPositive,
                         ::testing::Values("ixx", "iyy", "izz", "i_rotor", "thrust_coeff",
                                           "drag_coeff", "omega_mean_rpm", "arm_length"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           return std::string(p.param);
                         });

TEST(ConfigRefuse, NanAndInfLiterals) {
  expect_refused(load(with_value(shipped_text(), "rig", "ixx", "nan")), "rig.ixx", "finite");
  expect_refused(load(with_value(shipped_text(), "rig", "arm_length", "-nan")), "rig.arm_length",
                 "finite");
  expect_refused(load(with_value(shipped_text(), "rig", "iyy", "inf")), "rig.iyy", "finite");
  expect_refused(load(with_value(shipped_text(), "loop", "period_s", "+inf")), "loop.period_s");
  expect_refused(load(with_value(shipped_text(), "design.game.pitch", "rd", "inf")),
                 "design.game.pitch.rd", "finite");
  expect_refused(load(with_value(shipped_text(), "design.game.yaw", "q", "[nan, 1.0, 1.0]")),
                 "design.game.yaw.q[0]", "finite");
  expect_refused(load(with_value(shipped_text(), "design.lqr.roll", "q", "[1.0, -inf]")),
                 "design.lqr.roll.q[1]", "finite");
  expect_refused(load(with_value(shipped_text(), "control", "angle_limit_deg", "[30, nan, 180]")),
                 "control.angle_limit_deg[1]", "finite");
  expect_refused(load(with_value(shipped_text(), "control", "rate_limit_dps", "[inf, 30, 30]")),
                 "control.rate_limit_dps[0]", "finite");
  expect_refused(
      load(with_value(shipped_text(), "control", "integral_limit_nm", "[0.5, 0.5, inf]")),
      "control.integral_limit_nm[2]", "finite");
  expect_refused(load(with_value(shipped_text(), "control", "bumpless_tau_s", "nan")),
                 "control.bumpless_tau_s", "finite");
  expect_refused(load(with_value(shipped_text(), "mixer", "omega_max_rpm", "inf")),
                 "mixer.omega_max_rpm", "finite");
  expect_refused(load(with_value(shipped_text(), "esc", "full_scale_rpm", "+inf")),
                 "esc.full_scale_rpm", "finite");
  expect_refused(load(with_value(shipped_text(), "failsafe", "loop_late_s", "nan")),
                 "failsafe.loop_late_s");
}

TEST(ConfigRefuse, OtherValidationFailuresThroughTheLoader) {
  expect_refused(load(with_value(shipped_text(), "loop", "period_s", "0.2")), "loop.period_s",
                 "[0.0001, 0.1]");
  expect_refused(load(with_value(shipped_text(), "loop", "period_s", "0")), "loop.period_s");
  expect_refused(load(with_value(shipped_text(), "design.game.pitch", "q", "[1.0, -0.5, 1.0]")),
                 "design.game.pitch.q[1]", ">= 0");
  expect_refused(load(with_value(shipped_text(), "design.game.roll", "q", "[0, 0.0, 0]")),
                 "design.game.roll.q", "at least one");
  expect_refused(load(with_value(shipped_text(), "design.game.roll", "r", "0")),
                 "design.game.roll.r", "> 0");
  expect_refused(load(with_value(shipped_text(), "design.game.yaw", "rd", "-1.2577")),
                 "design.game.yaw.rd", "> 0");
  expect_refused(load(with_value(shipped_text(), "design.lqr.pitch", "r", "-1")),
                 "design.lqr.pitch.r", "> 0");
  expect_refused(load(with_value(shipped_text(), "control", "angle_limit_deg", "[30, 0, 180]")),
                 "control.angle_limit_deg[1]", "(0, 180] deg");
  expect_refused(load(with_value(shipped_text(), "control", "angle_limit_deg", "[30, 30, 181]")),
                 "control.angle_limit_deg[2]", "got 181");
  expect_refused(load(with_value(shipped_text(), "control", "rate_limit_dps", "[30, 30, 0]")),
                 "control.rate_limit_dps[2]", "> 0");
  expect_refused(
      load(with_value(shipped_text(), "control", "integral_limit_nm", "[-0.5, 0.5, 0.5]")),
      "control.integral_limit_nm[0]", ">= 0");
  expect_refused(load(with_value(shipped_text(), "control", "bumpless_tau_s", "0")),
                 "control.bumpless_tau_s", "> 0");
  expect_refused(load(with_value(shipped_text(), "mixer", "omega_min_rpm", "3000")),
                 "mixer.omega_min_rpm", "rig.omega_mean_rpm");
  expect_refused(load(with_value(shipped_text(), "mixer", "omega_max_rpm", "3000")),
                 "mixer.omega_max_rpm", "rig.omega_mean_rpm");
  expect_refused(load(with_value(shipped_text(), "mixer", "collective_shift_max", "1")),
                 "mixer.collective_shift_max", "[0, 0.9]");
  expect_refused(load(with_value(shipped_text(), "esc", "full_scale_rpm", "4000")),
                 "esc.full_scale_rpm", "mixer.omega_max_rpm");
  expect_refused(load(with_value(shipped_text(), "failsafe", "ahrs_timeout_s", "0.001")),
                 "failsafe.ahrs_timeout_s", "loop.period_s");
  expect_refused(load(with_value(shipped_text(), "failsafe", "esc_timeout_s", "11")),
                 "failsafe.esc_timeout_s", "[loop.period_s, 10] s");
  expect_refused(load(with_value(shipped_text(), "failsafe", "loop_late_s", "0.002")),
                 "failsafe.loop_late_s", "(loop.period_s, 1] s");
  expect_refused(load(with_value(shipped_text(), "failsafe", "arming_ramp_s", "-1")),
                 "failsafe.arming_ramp_s", "[0, 60] s");
  // A rule that ties two tables fires on the key of its own table, whichever value moved:
  // a longer loop period makes the shipped AHRS timeout too short.
  expect_refused(load(with_value(shipped_text(), "loop", "period_s", "0.05")),
                 "failsafe.ahrs_timeout_s", "got 0.02");
}

TEST(ConfigRefuse, ValidationFailuresOfTheNewTablesPointAtTheValue) {
  {
    const std::string text = with_value(shipped_text(), "mixer", "omega_min_rpm", "3500.0");
    const int line = line_of(text, find_key_line(text, "mixer", "omega_min_rpm"));
    const Result<RigConfig> r = load(text);
    EXPECT_EQ(r.message().rfind("test.toml:" + std::to_string(line) + ":17: mixer.omega_min_rpm: ", 0),
              0U)
        << r.message();
  }
  {
    // An array element: the column of the element, not of the array.
    const std::string text =
        with_value(shipped_text(), "control", "angle_limit_deg", "[30.0, 30.0, 200.0]");
    const int line = line_of(text, find_key_line(text, "control", "angle_limit_deg"));
    const Result<RigConfig> r = load(text);
    EXPECT_EQ(
        r.message().rfind("test.toml:" + std::to_string(line) + ":32: control.angle_limit_deg[2]: ", 0),
        0U)
        << r.message();
  }
  {
    const std::string text = with_value(shipped_text(), "failsafe", "loop_late_s", "0.002");
    const int line = line_of(text, find_key_line(text, "failsafe", "loop_late_s"));
    const Result<RigConfig> r = load(text);
    EXPECT_EQ(r.message().rfind("test.toml:" + std::to_string(line) + ":15: failsafe.loop_late_s: ", 0),
              0U)
        << r.message();
  }
}

TEST(ConfigRefuse, MissingFileNamesThePath) {
  const std::string path = "/nonexistent-lqdg-dir/rig-missing.toml";
  const Result<RigConfig> r = load_config_file(path);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind(path, 0), 0U) << r.message();
  EXPECT_NE(r.message().find("cannot read"), std::string::npos) << r.message();
}

TEST(ConfigRefuse, DirectoryIsNotAConfigFile) {
  const std::string path = std::string(LQDG_SOURCE_DIR) + "/config";
  const Result<RigConfig> r = load_config_file(path);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message().find(path), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("directory"), std::string::npos) << r.message();
}

TEST(ConfigRefuse, FileErrorsCarryTheFileName) {
  const Result<RigConfig> r = load_config_file(std::string(LQDG_SOURCE_DIR) + "/CMakeLists.txt");
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind(std::string(LQDG_SOURCE_DIR) + "/CMakeLists.txt:", 0), 0U) << r.message();
}

}  // namespace
}  // namespace lqdg
