// TOML rig configuration loader: config/rig.toml -> lqdg::RigConfig (validated), and back.
//
// Strict by design (a configuration is the record of an experiment): every key of
// config/rig.toml is required, unknown keys are refused, types and array lengths are checked,
// and the result must pass lqdg::validate(), whose refusal is reported at the offending
// value's line. The reading itself is the shared strict reader (toml_reader.hpp), so the
// rig config and the SIL scenarios have one error format: file:line:col: key: reason.
#include "lqdg/host/config_toml.hpp"

#include <array>
#include <charconv>
#include <cstddef>
#include <string>

#include "lqdg/config/validate.hpp"
#include "lqdg/host/install_paths.hpp"
#include "lqdg/host/text_file.hpp"
#include "lqdg/host/toml_reader.hpp"

namespace lqdg::host {
namespace {

constexpr std::array<const char*, 2> kAugmentationNames{"angle_integral", "paper_4state"};
constexpr std::array<Augmentation, 2> kAugmentations{Augmentation::angle_integral,
                                                     Augmentation::paper_4state};
constexpr Need kReq = Need::required;

bool load_rig(TomlTable root, RigParams& p) {
  TomlTable t = root.table("rig", kReq);
  return t.only({"ixx", "iyy", "izz", "i_rotor", "thrust_coeff", "drag_coeff", "omega_mean_rpm",
                 "arm_length"}) &&
         t.number("ixx", p.ixx, kReq, "kg m^2") && t.number("iyy", p.iyy, kReq, "kg m^2") &&
         t.number("izz", p.izz, kReq, "kg m^2") && t.number("i_rotor", p.i_rotor, kReq, "kg m^2") &&
         t.number("thrust_coeff", p.thrust_coeff, kReq, "N s^2/rad^2") &&
         t.number("drag_coeff", p.drag_coeff, kReq, "N m s^2/rad^2") &&
         t.number("omega_mean_rpm", p.omega_mean_rpm, kReq, "rpm") &&
         t.number("arm_length", p.arm_length, kReq, "m");
}

bool load_design(TomlTable root, DesignConfig& d) {
  TomlTable design = root.table("design", kReq);
  std::size_t aug = 0, model = 0;
  if (!design.only({"augmentation", "model", "rotor_tau_s", "sensor_latency_s", "game", "lqr"}) ||
      !design.choice("augmentation", kAugmentationNames, aug, kReq, "augmentation") ||
      !design.choice("model", kDesignModelNames, model, kReq, "design model") ||
      !design.number("rotor_tau_s", d.rotor_tau_s, kReq, "s") ||
      !design.number("sensor_latency_s", d.sensor_latency_s, kReq, "s")) {
    return false;
  }
  d.augmentation = kAugmentations[aug];
  d.model = static_cast<DesignModel>(model);
  const bool paper = d.augmentation == Augmentation::paper_4state;
  const std::size_t n_game = paper ? 4U : 3U;
  const std::string_view game_layout =
      paper ? "[rate, angle, integral of rate, integral of angle] for augmentation "
              "\"paper_4state\""
            : "[rate, angle, integral of (angle_ref - angle)] for augmentation "
              "\"angle_integral\"";
  TomlTable game = design.table("game", kReq);
  if (!game.only({"roll", "pitch", "yaw"})) return false;
  for (std::size_t a = 0; a < kAxisNames.size(); ++a) {
    TomlTable t = game.table(kAxisNames[a], kReq);
    GameAxisWeights& g = d.game[a];
    g.q = {};
    if (!t.only({"q", "r", "rd"}) ||
        !t.numbers("q", std::span<double>(g.q.data(), n_game), kReq, game_layout, "a weight") ||
        !t.number("r", g.r, kReq, "control weight R") ||
        !t.number("rd", g.rd, kReq, "disturbance weight R_d")) {
      return false;
    }
  }
  TomlTable lqr = design.table("lqr", kReq);
  if (!lqr.only({"roll", "pitch", "yaw"})) return false;
  for (std::size_t a = 0; a < kAxisNames.size(); ++a) {
    TomlTable t = lqr.table(kAxisNames[a], kReq);
    LqrAxisWeights& l = d.lqr[a];
    if (!t.only({"q", "r"}) ||
        !t.numbers("q", l.q, kReq, "[rate, angle] (the LQR baseline has no integrator)",
                   "a weight") ||
        !t.number("r", l.r, kReq, "control weight R")) {
      return false;
    }
  }
  return true;
}

bool load_control(TomlTable root, ControlConfig& out) {
  TomlTable t = root.table("control", kReq);
  constexpr std::string_view axes = "[roll, pitch, yaw]";
  std::size_t controller = 0;
  if (!t.only({"controller", "angle_limit_deg", "rate_limit_dps", "integral_limit_nm",
               "bumpless_tau_s"}) ||
      !t.choice("controller", kControllerNames, controller, kReq, "controller") ||
      !t.numbers("angle_limit_deg", out.angle_limit_deg, kReq, axes, "an angle limit in deg") ||
      !t.numbers("rate_limit_dps", out.rate_limit_dps, kReq, axes, "a rate limit in deg/s") ||
      !t.numbers("integral_limit_nm", out.integral_limit_nm, kReq, axes,
                 "a torque limit in N m") ||
      !t.number("bumpless_tau_s", out.bumpless_tau_s, kReq, "s")) {
    return false;
  }
  out.controller = static_cast<ControllerKind>(controller);
  return true;
}

bool load_mixer_esc_failsafe(TomlTable root, RigConfig& c) {
  TomlTable m = root.table("mixer", kReq);
  if (!m.only({"omega_min_rpm", "omega_max_rpm", "collective_shift_max"}) ||
      !m.number("omega_min_rpm", c.mixer.omega_min_rpm, kReq, "rpm") ||
      !m.number("omega_max_rpm", c.mixer.omega_max_rpm, kReq, "rpm") ||
      !m.number("collective_shift_max", c.mixer.collective_shift_max, kReq,
                "fraction of Omega_mean^2")) {
    return false;
  }
  TomlTable e = root.table("esc", kReq);
  if (!e.only({"full_scale_rpm"}) ||
      !e.number("full_scale_rpm", c.esc.full_scale_rpm, kReq, "rpm")) {
    return false;
  }
  TomlTable f = root.table("failsafe", kReq);
  FailsafeConfig& fs = c.failsafe;
  return f.only({"ahrs_timeout_s", "esc_timeout_s", "loop_late_s", "arming_ramp_s",
                 "operator_timeout_s", "rest_rate_dps"}) &&
         f.number("ahrs_timeout_s", fs.ahrs_timeout_s, kReq, "s") &&
         f.number("esc_timeout_s", fs.esc_timeout_s, kReq, "s") &&
         f.number("loop_late_s", fs.loop_late_s, kReq, "s") &&
         f.number("arming_ramp_s", fs.arming_ramp_s, kReq, "s") &&
         f.number("operator_timeout_s", fs.operator_timeout_s, kReq, "s") &&
         f.number("rest_rate_dps", fs.rest_rate_dps, kReq, "deg/s");
}

bool load_commands(TomlTable root, CommandConfig& out) {
  TomlTable t = root.table("commands", kReq);
  return t.only({"time_window_s", "max_rate_hz"}) &&
         t.number("time_window_s", out.time_window_s, kReq, "s") &&
         t.number("max_rate_hz", out.max_rate_hz, kReq, "commands per second");
}

bool load_can(TomlTable root, CanConfig& out) {
  TomlTable t = root.table("can", kReq);
  std::size_t base = 0;
  if (!t.only({"node_id", "ahrs_node_id", "esc_node_ids", "ahrs_max_rate_dps",
               "ahrs_max_norm_error", "ahrs_max_age_s", "ahrs_time_base"}) ||
      !t.integer("node_id", out.node_id, kReq, "a node ID, 1..127") ||
      !t.integer("ahrs_node_id", out.ahrs_node_id, kReq, "a node ID, 1..127") ||
      !t.integers("esc_node_ids", out.esc_node_ids, kReq, "[esc 0, 1, 2, 3]",
                  "a node ID, 0..127") ||
      !t.number("ahrs_max_rate_dps", out.ahrs_max_rate_dps, kReq, "deg/s") ||
      !t.number("ahrs_max_norm_error", out.ahrs_max_norm_error, kReq, "| |q| - 1 |") ||
      !t.number("ahrs_max_age_s", out.ahrs_max_age_s, kReq, "s") ||
      !t.choice("ahrs_time_base", kAhrsTimeBaseNames, base, kReq, "time base")) {
    return false;
  }
  out.ahrs_time_base = static_cast<AhrsTimeBase>(base);
  return true;
}

/// Shortest text that reads back as exactly `v`, always a TOML float.
std::string number_text(double v) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), res.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // "3000" -> "3000.0"
  return s;
}

template <std::size_t N>
std::string array_text(const std::array<double, N>& q, std::size_t count) {
  std::string s = "[";
  for (std::size_t i = 0; i < count && i < N; ++i) {
    if (i > 0) s += ", ";
    s += number_text(q[i]);
  }
  s += "]";
  return s;
}

}  // namespace

Result<RigConfig> load_config_string(std::string_view toml_text, std::string_view source_name) {
  Result<TomlDocument> doc = TomlDocument::parse(toml_text, source_name);
  if (!doc) return doc.error();
  TomlTable root = doc->root();
  RigConfig cfg{};
  const bool read = root.only({"rig", "loop", "design", "control", "mixer", "esc", "failsafe",
                               "can", "commands"}) &&
                    load_rig(root, cfg.rig) &&
                    root.table("loop", kReq).only({"period_s"}) &&
                    root.table("loop", kReq).number("period_s", cfg.loop.period_s, kReq, "s") &&
                    load_design(root, cfg.design) && load_control(root, cfg.control) &&
                    load_mixer_esc_failsafe(root, cfg) && load_can(root, cfg.can) &&
                    load_commands(root, cfg.commands);
  if (!read) return doc->error();
  const ConfigCheck check = validate(cfg);
  if (!check.ok) {
    doc->fail_at(check.key, check.reason.c_str());
    return doc->error();
  }
  return cfg;
}

Result<RigConfig> load_config_file(const std::string& path) {
  Result<std::string> text = read_text_file(path, "config file", kMaxConfigBytes);
  if (!text) {
    std::string msg = text.message();
    if (msg.find("no such file") != std::string::npos) {
      msg += " (give an existing file, e.g. " + default_config_path() + ")";
    }
    return error(std::move(msg));
  }
  return load_config_string(*text, path);
}

Result<ConfigFile> load_config(const std::string& path) {
  ConfigFile f;
  f.path = path.empty() ? default_config_path() : path;
  Result<RigConfig> cfg = load_config_file(f.path);
  if (!cfg) return cfg.error();
  f.config = *cfg;
  return f;
}

std::string to_toml(const RigConfig& cfg) {
  const RigParams& p = cfg.rig;
  const DesignConfig& d = cfg.design;
  std::string s;
  s += "# lqdg rig configuration (written by lqdg::host::to_toml; see config/rig.toml for units)\n";
  s += "\n[rig]\n";
  s += "ixx = " + number_text(p.ixx) + "\n";
  s += "iyy = " + number_text(p.iyy) + "\n";
  s += "izz = " + number_text(p.izz) + "\n";
  s += "i_rotor = " + number_text(p.i_rotor) + "\n";
  s += "thrust_coeff = " + number_text(p.thrust_coeff) + "\n";
  s += "drag_coeff = " + number_text(p.drag_coeff) + "\n";
  s += "omega_mean_rpm = " + number_text(p.omega_mean_rpm) + "\n";
  s += "arm_length = " + number_text(p.arm_length) + "\n";
  s += "\n[loop]\n";
  s += "period_s = " + number_text(cfg.loop.period_s) + "\n";
  s += "\n[design]\n";
  const bool paper = d.augmentation == Augmentation::paper_4state;
  s += "augmentation = \"";
  s += paper ? kAugmentationNames[1] : kAugmentationNames[0];
  s += "\"\n";
  s += "model = \"";
  s += kDesignModelNames[static_cast<std::size_t>(d.model)];
  s += "\"\n";
  s += "rotor_tau_s = " + number_text(d.rotor_tau_s) + "\n";
  s += "sensor_latency_s = " + number_text(d.sensor_latency_s) + "\n";
  const auto n_game = static_cast<std::size_t>(d.game_state_count());
  for (std::size_t a = 0; a < kAxisNames.size(); ++a) {
    const GameAxisWeights& g = d.game[a];
    s += "\n[design.game.";
    s += kAxisNames[a];
    s += "]\n";
    s += "q = " + array_text(g.q, n_game) + "\n";
    s += "r = " + number_text(g.r) + "\n";
    s += "rd = " + number_text(g.rd) + "\n";
  }
  for (std::size_t a = 0; a < kAxisNames.size(); ++a) {
    const LqrAxisWeights& l = d.lqr[a];
    s += "\n[design.lqr.";
    s += kAxisNames[a];
    s += "]\n";
    s += "q = " + array_text(l.q, 2) + "\n";
    s += "r = " + number_text(l.r) + "\n";
  }
  const ControlConfig& k = cfg.control;
  s += "\n[control]\n";
  s += "controller = \"";
  s += to_string(k.controller);
  s += "\"\n";
  s += "angle_limit_deg = " + array_text(k.angle_limit_deg, k.angle_limit_deg.size()) + "\n";
  s += "rate_limit_dps = " + array_text(k.rate_limit_dps, k.rate_limit_dps.size()) + "\n";
  s += "integral_limit_nm = " + array_text(k.integral_limit_nm, k.integral_limit_nm.size()) + "\n";
  s += "bumpless_tau_s = " + number_text(k.bumpless_tau_s) + "\n";
  const MixerConfig& m = cfg.mixer;
  s += "\n[mixer]\n";
  s += "omega_min_rpm = " + number_text(m.omega_min_rpm) + "\n";
  s += "omega_max_rpm = " + number_text(m.omega_max_rpm) + "\n";
  s += "collective_shift_max = " + number_text(m.collective_shift_max) + "\n";
  s += "\n[esc]\n";
  s += "full_scale_rpm = " + number_text(cfg.esc.full_scale_rpm) + "\n";
  const FailsafeConfig& f = cfg.failsafe;
  s += "\n[failsafe]\n";
  s += "ahrs_timeout_s = " + number_text(f.ahrs_timeout_s) + "\n";
  s += "esc_timeout_s = " + number_text(f.esc_timeout_s) + "\n";
  s += "loop_late_s = " + number_text(f.loop_late_s) + "\n";
  s += "arming_ramp_s = " + number_text(f.arming_ramp_s) + "\n";
  s += "operator_timeout_s = " + number_text(f.operator_timeout_s) + "\n";
  s += "rest_rate_dps = " + number_text(f.rest_rate_dps) + "\n";
  const CanConfig& b = cfg.can;
  s += "\n[can]\n";
  s += "node_id = " + std::to_string(b.node_id) + "\n";
  s += "ahrs_node_id = " + std::to_string(b.ahrs_node_id) + "\n";
  s += "esc_node_ids = [";
  for (std::size_t i = 0; i < b.esc_node_ids.size(); ++i) {
    s += (i > 0 ? ", " : "") + std::to_string(b.esc_node_ids[i]);
  }
  s += "]\n";
  s += "ahrs_max_rate_dps = " + number_text(b.ahrs_max_rate_dps) + "\n";
  s += "ahrs_max_norm_error = " + number_text(b.ahrs_max_norm_error) + "\n";
  s += "ahrs_max_age_s = " + number_text(b.ahrs_max_age_s) + "\n";
  s += "ahrs_time_base = \"";
  s += kAhrsTimeBaseNames[static_cast<std::size_t>(b.ahrs_time_base) & 1U];
  s += "\"\n";
  s += "\n[commands]\n";
  s += "time_window_s = " + number_text(cfg.commands.time_window_s) + "\n";
  s += "max_rate_hz = " + number_text(cfg.commands.max_rate_hz) + "\n";
  return s;
}

}  // namespace lqdg::host
