// TOML rig configuration loader: config/rig.toml -> lqdg::RigConfig (validated).
//
// Strict by design: a configuration is the record of an experiment, so a typo or a missing
// value must stop the program instead of silently running the rig with a default. toml++
// throws on syntax errors; everything is caught here and turned into a ConfigResult.
#include "lqdg/config/validate.hpp"
#include "lqdg/host/config_toml.hpp"

#include <toml++/toml.h>
#include <array>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <map>
#include <sstream>
#include <system_error>
#include <type_traits>
#include <utility>

#ifndef LQDG_DEFAULT_CONFIG
#error "LQDG_DEFAULT_CONFIG must be defined by the build (path of config/rig.toml)"
#endif

namespace lqdg::host {
namespace {

constexpr std::array<std::string_view, 2> kAugmentationNames{"angle_integral", "paper_4state"};
constexpr std::array<Augmentation, 2> kAugmentations{Augmentation::angle_integral,
                                                     Augmentation::paper_4state};

std::string_view type_name(toml::node_type t) {
  switch (t) {
    case toml::node_type::none:
      return "nothing";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
  }
  return "an unknown TOML type";
}

std::string dotted(std::string_view prefix, std::string_view name) {
  std::string s;
  s.reserve(prefix.size() + 1 + name.size());
  if (!prefix.empty()) {
    s.append(prefix);
    s.push_back('.');
  }
  s.append(name);
  return s;
}

/// "a, b, c" (or "\"a\", \"b\"" when `quoted`) from any range of string-likes.
template <typename Names>
std::string list_of(const Names& names, bool quoted) {
  std::string s;
  for (std::string_view n : names) {
    if (!s.empty()) s += ", ";
    if (quoted) s += '"';
    s.append(n);
    if (quoted) s += '"';
  }
  return s;
}

/// Walks the parsed document against the schema of config/rig.toml.
class Loader {
 public:
  explicit Loader(std::string_view source) : source_(source) {}

  bool load(const toml::table& root, RigConfig& out) {
    if (!only_keys(root, "", {"rig", "loop", "design", "control", "mixer", "esc", "failsafe", "can"})) {
      return false;
    }

    const toml::table* rig = table(root, "", "rig");
    if (rig == nullptr) return false;
    if (!only_keys(*rig, "rig",
                   {"ixx", "iyy", "izz", "i_rotor", "thrust_coeff", "drag_coeff", "omega_mean_rpm",
                    "arm_length"})) {
      return false;
    }
    RigParams& p = out.rig;
    if (!number(*rig, "rig", "ixx", "kg m^2", p.ixx) ||
        !number(*rig, "rig", "iyy", "kg m^2", p.iyy) ||
        !number(*rig, "rig", "izz", "kg m^2", p.izz) ||
        !number(*rig, "rig", "i_rotor", "kg m^2", p.i_rotor) ||
        !number(*rig, "rig", "thrust_coeff", "N s^2/rad^2", p.thrust_coeff) ||
        !number(*rig, "rig", "drag_coeff", "N m s^2/rad^2", p.drag_coeff) ||
        !number(*rig, "rig", "omega_mean_rpm", "rpm", p.omega_mean_rpm) ||
        !number(*rig, "rig", "arm_length", "m", p.arm_length)) {
      return false;
    }

    const toml::table* loop = table(root, "", "loop");
    if (loop == nullptr || !only_keys(*loop, "loop", {"period_s"}) ||
        !number(*loop, "loop", "period_s", "s", out.loop.period_s)) {
      return false;
    }

    const toml::table* design = table(root, "", "design");
    if (design == nullptr || !only_keys(*design, "design", {"augmentation", "game", "lqr"}) ||
        !augmentation(*design, out.design.augmentation)) {
      return false;
    }
    const bool paper = out.design.augmentation == Augmentation::paper_4state;
    const std::size_t n_game = paper ? 4U : 3U;
    const std::string_view game_layout =
        paper ? "[rate, angle, integral of rate, integral of angle] for augmentation "
                "\"paper_4state\""
              : "[rate, angle, integral of (angle_ref - angle)] for augmentation "
                "\"angle_integral\"";

    const toml::table* game = table(*design, "design", "game");
    if (game == nullptr || !only_keys(*game, "design.game", {"roll", "pitch", "yaw"})) {
      return false;
    }
    for (std::size_t a = 0; a < kAxisNames.size(); ++a) {
      const std::string_view axis = kAxisNames[a];
      const std::string prefix = dotted("design.game", axis);
      const toml::table* t = table(*game, "design.game", axis);
      GameAxisWeights& g = out.design.game[a];
      g.q = {};
      if (t == nullptr || !only_keys(*t, prefix, {"q", "r", "rd"}) ||
          !numbers(*t, prefix, "q", n_game, game_layout, g.q.data()) ||
          !number(*t, prefix, "r", "control weight R", g.r) ||
          !number(*t, prefix, "rd", "disturbance weight R_d", g.rd)) {
        return false;
      }
    }

    const toml::table* lqr = table(*design, "design", "lqr");
    if (lqr == nullptr || !only_keys(*lqr, "design.lqr", {"roll", "pitch", "yaw"})) {
      return false;
    }
    for (std::size_t a = 0; a < kAxisNames.size(); ++a) {
      const std::string_view axis = kAxisNames[a];
      const std::string prefix = dotted("design.lqr", axis);
      const toml::table* t = table(*lqr, "design.lqr", axis);
      LqrAxisWeights& l = out.design.lqr[a];
      if (t == nullptr || !only_keys(*t, prefix, {"q", "r"}) ||
          !numbers(*t, prefix, "q", 2, "[rate, angle] (the LQR baseline has no integrator)",
                   l.q.data()) ||
          !number(*t, prefix, "r", "control weight R", l.r)) {
        return false;
      }
    }
    return load_control(root, out.control) && load_mixer(root, out.mixer) &&
           load_esc(root, out.esc) && load_failsafe(root, out.failsafe) &&
           load_can(root, out.can);
  }

  bool load_can(const toml::table& root, CanConfig& out) {
    const toml::table* t = table(root, "", "can");
    std::size_t base = 0;
    if (t == nullptr ||
        !only_keys(*t, "can",
                   {"node_id", "ahrs_node_id", "esc_node_ids", "ahrs_max_rate_dps",
                    "ahrs_max_norm_error", "ahrs_max_age_s", "ahrs_time_base"}) ||
        !integer(*t, "can", "node_id", "a node ID, 1..127", out.node_id) ||
        !integer(*t, "can", "ahrs_node_id", "a node ID, 1..127", out.ahrs_node_id) ||
        !integers(*t, "can", "esc_node_ids", "[esc 0, 1, 2, 3]", out.esc_node_ids.data(),
                  out.esc_node_ids.size(), "a node ID, 0..127") ||
        !number(*t, "can", "ahrs_max_rate_dps", "deg/s", out.ahrs_max_rate_dps) ||
        !number(*t, "can", "ahrs_max_norm_error", "| |q| - 1 |", out.ahrs_max_norm_error) ||
        !number(*t, "can", "ahrs_max_age_s", "s", out.ahrs_max_age_s) ||
        !choice(*t, "can", "ahrs_time_base", "time base", kAhrsTimeBaseNames, base)) {
      return false;
    }
    out.ahrs_time_base = static_cast<AhrsTimeBase>(base);
    return true;
  }

  bool load_control(const toml::table& root, ControlConfig& out) {
    const toml::table* t = table(root, "", "control");
    constexpr std::string_view axes = "[roll, pitch, yaw]";
    std::size_t controller = 0;
    if (t == nullptr ||
        !only_keys(*t, "control",
                   {"controller", "angle_limit_deg", "rate_limit_dps", "integral_limit_nm",
                    "bumpless_tau_s"}) ||
        !choice(*t, "control", "controller", "controller", kControllerNames, controller) ||
        !numbers(*t, "control", "angle_limit_deg", 3, axes, out.angle_limit_deg.data(),
                 "an angle limit in deg") ||
        !numbers(*t, "control", "rate_limit_dps", 3, axes, out.rate_limit_dps.data(),
                 "a rate limit in deg/s") ||
        !numbers(*t, "control", "integral_limit_nm", 3, axes, out.integral_limit_nm.data(),
                 "a torque limit in N m") ||
        !number(*t, "control", "bumpless_tau_s", "s", out.bumpless_tau_s)) {
      return false;
    }
    out.controller = static_cast<ControllerKind>(controller);
    return true;
  }

  bool load_mixer(const toml::table& root, MixerConfig& out) {
    const toml::table* t = table(root, "", "mixer");
    return t != nullptr &&
           only_keys(*t, "mixer", {"omega_min_rpm", "omega_max_rpm", "collective_shift_max"}) &&
           number(*t, "mixer", "omega_min_rpm", "rpm", out.omega_min_rpm) &&
           number(*t, "mixer", "omega_max_rpm", "rpm", out.omega_max_rpm) &&
           number(*t, "mixer", "collective_shift_max", "fraction of Omega_mean^2",
                  out.collective_shift_max);
  }

  bool load_esc(const toml::table& root, EscConfig& out) {
    const toml::table* t = table(root, "", "esc");
    return t != nullptr && only_keys(*t, "esc", {"full_scale_rpm"}) &&
           number(*t, "esc", "full_scale_rpm", "rpm", out.full_scale_rpm);
  }

  bool load_failsafe(const toml::table& root, FailsafeConfig& out) {
    const toml::table* t = table(root, "", "failsafe");
    return t != nullptr &&
           only_keys(*t, "failsafe",
                     {"ahrs_timeout_s", "esc_timeout_s", "loop_late_s", "arming_ramp_s"}) &&
           number(*t, "failsafe", "ahrs_timeout_s", "s", out.ahrs_timeout_s) &&
           number(*t, "failsafe", "esc_timeout_s", "s", out.esc_timeout_s) &&
           number(*t, "failsafe", "loop_late_s", "s", out.loop_late_s) &&
           number(*t, "failsafe", "arming_ramp_s", "s", out.arming_ramp_s);
  }

  /// Reports a validate() failure at the location of the value it names.
  void fail_validation(std::string_view key, std::string_view reason) {
    const auto it = locations_.find(key);
    fail(it == locations_.end() ? nullptr : &it->second, key, reason);
  }

  void fail_syntax(const toml::source_region& where, std::string_view description) {
    error_ = location(&where);
    error_ += ": TOML syntax error: ";
    error_.append(description);
  }

  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  /// "<file>:<line>:<col>" or "<file>" when the region carries no position.
  [[nodiscard]] std::string location(const toml::source_region* r) const {
    std::string s = source_;
    if (r != nullptr && r->begin.line > 0) {
      s += ':';
      s += std::to_string(r->begin.line);
      s += ':';
      s += std::to_string(r->begin.column);
    }
    return s;
  }

  bool fail(const toml::source_region* where, std::string_view key, std::string_view reason) {
    error_ = location(where);
    error_ += ": ";
    error_.append(key);
    error_ += ": ";
    error_.append(reason);
    return false;
  }

  /// Refuses any key of `t` not in `allowed`.
  bool only_keys(const toml::table& t, std::string_view key,
                 std::initializer_list<std::string_view> allowed) {
    for (auto&& [k, v] : t) {
      bool known = false;
      for (std::string_view a : allowed) known = known || k.str() == a;
      if (known) continue;
      error_ = location(&k.source());
      error_ += ": unknown key '";
      error_ += dotted(key, k.str());
      error_ += "' (";
      if (key.empty()) {
        error_ += "valid top-level keys: ";
      } else {
        error_ += "valid keys in [";
        error_.append(key);
        error_ += "]: ";
      }
      error_ += list_of(allowed, false);
      error_ += ")";
      return false;
    }
    return true;
  }

  /// The sub-table `name` of `parent`; nullptr (and an error) if missing or not a table.
  const toml::table* table(const toml::table& parent, std::string_view parent_key,
                           std::string_view name) {
    const std::string key = dotted(parent_key, name);
    const toml::node* node = parent.get(name);
    if (node == nullptr) {
      fail(&parent.source(), key,
           "missing required table; add a [" + key + "] section (see config/rig.toml)");
      return nullptr;
    }
    const toml::table* t = node->as_table();
    if (t == nullptr) {
      fail(&node->source(), key,
           "expected a table [" + key + "], got " + std::string(type_name(node->type())));
      return nullptr;
    }
    return t;
  }

  /// A float, or an integer converted to double.
  bool to_double(const toml::node& node, const std::string& key, std::string_view what,
                 double& out) {
    locations_.insert_or_assign(key, node.source());
    if (const auto* f = node.as_floating_point()) {
      out = f->get();
      return true;
    }
    if (const auto* i = node.as_integer()) {
      out = static_cast<double>(i->get());
      return true;
    }
    std::string reason =
        "expected a number (" + std::string(what) + "), got " + std::string(type_name(node.type()));
    if (node.is_string()) reason += "; write it without quotes, e.g. 0.5 or 1e-3";
    return fail(&node.source(), key, reason);
  }

  /// A TOML integer (no float, no string) that fits an int; the range is validate()'s.
  bool to_int(const toml::node& node, const std::string& key, std::string_view what, int& out) {
    locations_.insert_or_assign(key, node.source());
    if (const auto* i = node.as_integer()) {
      const std::int64_t v = i->get();
      if (v < -1000000 || v > 1000000) {
        return fail(&node.source(), key,
                    "integer out of range (" + std::string(what) + "), got " + std::to_string(v));
      }
      out = static_cast<int>(v);
      return true;
    }
    std::string reason = "expected an integer (" + std::string(what) + "), got " +
                         std::string(type_name(node.type()));
    if (node.is_floating_point()) reason += "; write it without a decimal point, e.g. 10";
    if (node.is_string()) reason += "; write it without quotes, e.g. 10";
    return fail(&node.source(), key, reason);
  }

  bool convert(const toml::node& n, const std::string& key, std::string_view what, double& out) {
    return to_double(n, key, what, out);
  }
  bool convert(const toml::node& n, const std::string& key, std::string_view what, int& out) {
    return to_int(n, key, what, out);
  }

  /// The required scalar key `name` of `t` (a double, or an int for node IDs).
  template <typename T>
  bool scalar(const toml::table& t, std::string_view prefix, std::string_view name,
              std::string_view what, T& out) {
    const std::string key = dotted(prefix, name);
    const toml::node* node = t.get(name);
    if (node == nullptr) {
      return fail(&t.source(), key,
                  "missing required key; add '" + std::string(name) + " = <" + std::string(what) +
                      ">' to [" + std::string(prefix) + "]");
    }
    return convert(*node, key, what, out);
  }
  bool number(const toml::table& t, std::string_view prefix, std::string_view name,
              std::string_view what, double& out) {
    return scalar(t, prefix, name, what, out);
  }
  bool integer(const toml::table& t, std::string_view prefix, std::string_view name,
               std::string_view what, int& out) {
    return scalar(t, prefix, name, what, out);
  }

  /// The required key `name` of `t`: an array of exactly n numbers (T double) or integers
  /// (T int), in the `layout` the messages name.
  template <typename T>
  bool array(const toml::table& t, std::string_view prefix, std::string_view name, std::size_t n,
             std::string_view layout, T* out, std::string_view element) {
    const std::string key = dotted(prefix, name);
    const std::string expected = "an array of " + std::to_string(n) +
                                 (std::is_same_v<T, int> ? " integers " : " numbers ") +
                                 std::string(layout);
    const toml::node* node = t.get(name);
    if (node == nullptr) {
      return fail(&t.source(), key,
                  "missing required key; add '" + std::string(name) + " = [...]' (" + expected +
                      ") to [" + std::string(prefix) + "]");
    }
    const toml::array* arr = node->as_array();
    if (arr == nullptr) {
      return fail(&node->source(), key,
                  "expected " + expected + ", got " + std::string(type_name(node->type())));
    }
    if (arr->size() != n) {
      return fail(&node->source(), key,
                  "expected " + expected + ", got " + std::to_string(arr->size()) +
                      (arr->size() == 1 ? " entry" : " entries") + "; give exactly " +
                      std::to_string(n));
    }
    locations_.insert_or_assign(key, node->source());
    for (std::size_t i = 0; i < n; ++i) {
      if (!convert(*arr->get(i), key + "[" + std::to_string(i) + "]", element, out[i])) {
        return false;
      }
    }
    return true;
  }
  bool numbers(const toml::table& t, std::string_view prefix, std::string_view name, std::size_t n,
               std::string_view layout, double* out, std::string_view element = "a weight") {
    return array(t, prefix, name, n, layout, out, element);
  }
  bool integers(const toml::table& t, std::string_view prefix, std::string_view name,
                std::string_view layout, int* out, std::size_t n, std::string_view element) {
    return array(t, prefix, name, n, layout, out, element);
  }

  bool augmentation(const toml::table& design, Augmentation& out) {
    std::size_t i = 0;
    if (!choice(design, "design", "augmentation", "augmentation", kAugmentationNames, i)) {
      return false;
    }
    out = kAugmentations[i];
    return true;
  }

  /// The string key `name` of `t`, one of `names` (its index in `index`); the first name is
  /// the example of the "missing" message. `noun` names the kind of value in the errors.
  template <typename Names>
  bool choice(const toml::table& t, std::string_view prefix, std::string_view name,
              std::string_view noun, const Names& names, std::size_t& index) {
    const std::string key = dotted(prefix, name);
    const std::string valid = list_of(names, true);
    const toml::node* node = t.get(name);
    if (node == nullptr) {
      return fail(&t.source(), key,
                  "missing required key; add '" + std::string(name) + " = \"" +
                      std::string(std::string_view(names[0])) + "\"' to [" + std::string(prefix) +
                      "] (valid values: " + valid + ")");
    }
    locations_.insert_or_assign(key, node->source());
    const auto* s = node->as_string();
    if (s == nullptr) {
      return fail(
          &node->source(), key,
          "expected a string (one of " + valid + "), got " + std::string(type_name(node->type())));
    }
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (s->get() == std::string_view(names[i])) {
        index = i;
        return true;
      }
    }
    return fail(&node->source(), key,
                "unknown " + std::string(noun) + " '" + s->get() + "'; valid values are " + valid);
  }

  std::string source_;
  std::string error_;
  std::map<std::string, toml::source_region, std::less<>> locations_;
};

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

ConfigResult load_config_string(std::string_view toml_text, std::string_view source_name) {
  ConfigResult result;
  try {
    Loader loader(source_name);
    toml::table root;
    try {
      root = toml::parse(toml_text, source_name);
    } catch (const toml::parse_error& e) {
      loader.fail_syntax(e.source(), e.description());
      result.error = loader.error();
      return result;
    }
    RigConfig cfg{};
    if (!loader.load(root, cfg)) {
      result.error = loader.error();
      return result;
    }
    const ConfigCheck check = validate(cfg);
    if (!check.ok) {
      loader.fail_validation(check.key, check.reason.c_str());
      result.error = loader.error();
      return result;
    }
    result.config = cfg;
    result.ok = true;
  } catch (const std::exception& e) {
    result.ok = false;
    result.error = std::string(source_name) + ": internal error while loading: " + e.what();
  } catch (...) {
    result.ok = false;
    result.error = std::string(source_name) + ": internal error while loading";
  }
  return result;
}

ConfigResult load_config_file(const std::string& path) {
  ConfigResult result;
  try {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (!fs::exists(st)) {
      result.error =
          path + ": cannot read config file: " + (ec ? ec.message() : std::string("no such file")) +
          " (give an existing file, e.g. " + default_config_path() + ")";
      return result;
    }
    if (fs::is_directory(st)) {
      result.error = path + ": cannot read config file: it is a directory, not a file";
      return result;
    }
    std::ifstream in(path, std::ios::in | std::ios::binary);
    if (!in) {
      result.error = path + ": cannot open config file (check its permissions)";
      return result;
    }
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad() || text.fail()) {
      result.error = path + ": error while reading config file";
      return result;
    }
    return load_config_string(text.str(), path);
  } catch (const std::exception& e) {
    result.ok = false;
    result.error = path + ": cannot read config file: " + e.what();
  } catch (...) {
    result.ok = false;
    result.error = path + ": cannot read config file";
  }
  return result;
}

const char* default_config_path() {
  return LQDG_DEFAULT_CONFIG;
}

std::string to_toml(const RigConfig& cfg) {
  const RigParams& p = cfg.rig;
  const DesignConfig& d = cfg.design;
  std::string s;
  s += "# lqdg rig configuration (written by lqdg::to_toml; see config/rig.toml for units)\n";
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
  return s;
}

}  // namespace lqdg::host
