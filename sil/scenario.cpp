#include "scenario.hpp"

#include <toml++/toml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>

namespace lqdg::sil {

namespace {

std::string where(const toml::node& n) {
  const auto& s = n.source();
  return s.begin ? std::to_string(s.begin.line) + ": " : std::string();
}

/// Reads one TOML table into fields, refusing unknown keys and wrong types.
class Table {
 public:
  Table(const toml::table& t, std::string prefix, std::string& error)
      : t_(t), prefix_(std::move(prefix)), error_(error) {}

  bool only(std::initializer_list<std::string_view> keys) {
    for (const auto& [k, v] : t_) {
      bool known = false;
      for (const std::string_view s : keys) known = known || k.str() == s;
      if (!known) return fail(v, std::string(k.str()), "unknown key");
    }
    return true;
  }
  bool number(std::string_view key, double& out) {
    const toml::node* n = t_.get(key);
    if (n == nullptr) return true;
    if (const auto* f = n->as_floating_point()) {
      out = f->get();
    } else if (const auto* i = n->as_integer()) {
      out = static_cast<double>(i->get());
    } else {
      return fail(*n, key, "expected a number");
    }
    return true;
  }
  bool integer(std::string_view key, std::int64_t& out) {
    const toml::node* n = t_.get(key);
    if (n == nullptr) return true;
    const auto* i = n->as_integer();
    if (i == nullptr) return fail(*n, key, "expected an integer");
    out = i->get();
    return true;
  }
  bool string(std::string_view key, std::string& out) {
    const toml::node* n = t_.get(key);
    if (n == nullptr) return true;
    const auto* s = n->as_string();
    if (s == nullptr) return fail(*n, key, "expected a string");
    out = s->get();
    return true;
  }
  bool numbers3(std::string_view key, std::array<double, 3>& out) {
    const toml::node* n = t_.get(key);
    if (n == nullptr) return true;
    const auto* a = n->as_array();
    if (a == nullptr || a->size() != 3) {
      return fail(*n, key, "expected an array of 3 numbers [roll, pitch, yaw]");
    }
    for (std::size_t i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      if (const auto* f = e.as_floating_point()) {
        out[i] = f->get();
      } else if (const auto* k = e.as_integer()) {
        out[i] = static_cast<double>(k->get());
      } else {
        return fail(e, key, "expected numbers");
      }
    }
    return true;
  }
  bool axis(std::string_view key, int& out, bool required) {
    const toml::node* n = t_.get(key);
    if (n == nullptr) {
      if (!required) return true;
      error_ = prefix_ + "." + std::string(key) + ": missing (roll, pitch or yaw)";
      return false;
    }
    const auto* s = n->as_string();
    const std::optional<int> a = s != nullptr ? parse_axis(s->get()) : std::nullopt;
    if (!a) return fail(*n, key, "expected \"roll\", \"pitch\" or \"yaw\"");
    out = *a;
    return true;
  }
  bool fail(const toml::node& n, std::string_view key, std::string_view why) {
    error_ = where(n) + prefix_ + "." + std::string(key) + ": " + std::string(why);
    return false;
  }

 private:
  const toml::table& t_;
  std::string prefix_;
  std::string& error_;
};

bool parse_number(std::string_view s, double& out) {
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, out);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(out);
}

/// Every table of the array of tables `[[name]]` of `root`, in order, through `f` (false stops).
template <typename F>
bool each_table(const toml::table& root, std::string_view name, std::string& error, F&& f) {
  const toml::node* n = root.get(name);
  if (n == nullptr) return true;
  const std::string expected = std::string(name) + ": expected [[" + std::string(name) + "]] tables";
  const auto* arr = n->as_array();
  if (arr == nullptr) {
    error = where(*n) + expected;
    return false;
  }
  for (const toml::node& e : *arr) {
    const auto* t = e.as_table();
    if (t == nullptr) {
      error = where(e) + expected;
      return false;
    }
    if (!f(*t)) return false;
  }
  return true;
}

bool load(const toml::table& root, Scenario& sc, std::string& error) {
  for (const auto& [k, v] : root) {
    const std::string_view key = k.str();
    if (key != "scenario" && key != "initial" && key != "setpoint" && key != "disturbance" &&
        key != "sensor" && key != "plant") {
      error = where(v) + std::string(key) +
              ": unknown table (scenario, initial, setpoint, disturbance, sensor, plant)";
      return false;
    }
  }
  if (const toml::table* t = root["scenario"].as_table()) {
    Table s(*t, "scenario", error);
    std::int64_t seed = static_cast<std::int64_t>(sc.seed);
    if (!s.only({"name", "description", "duration_s", "controllers", "seed"}) ||
        !s.string("name", sc.name) || !s.string("description", sc.description) ||
        !s.number("duration_s", sc.duration_s) || !s.integer("seed", seed)) {
      return false;
    }
    if (seed < 0) return s.fail(*t->get("seed"), "seed", "must be >= 0");
    sc.seed = static_cast<std::uint64_t>(seed);
    if (const toml::node* n = t->get("controllers")) {
      const auto* a = n->as_array();
      if (a == nullptr) return s.fail(*n, "controllers", "expected an array of names");
      sc.controllers.clear();
      for (const toml::node& e : *a) {
        const auto* str = e.as_string();
        const auto c = str != nullptr ? controller_of(str->get()) : std::nullopt;
        if (!c) return s.fail(e, "controllers", "expected \"lqdg\", \"lqir\", \"lqr\" or \"none\"");
        sc.controllers.push_back(*c);
      }
    }
  }
  if (const toml::table* t = root["initial"].as_table()) {
    Table s(*t, "initial", error);
    if (!s.only({"attitude_deg", "rate_dps"}) || !s.numbers3("attitude_deg", sc.initial_deg) ||
        !s.numbers3("rate_dps", sc.initial_rate_dps)) {
      return false;
    }
  }
  if (!each_table(root, "setpoint", error, [&](const toml::table& t) {
        Table s(t, "setpoint", error);
        SetpointChange c;
        if (!s.only({"axis", "deg", "t_s"}) || !s.axis("axis", c.axis, true) ||
            !s.number("deg", c.deg) || !s.number("t_s", c.t_s)) {
          return false;
        }
        sc.setpoints.push_back(c);
        return true;
      })) {
    return false;
  }
  if (!each_table(root, "disturbance", error, [&](const toml::table& t) {
        Table s(t, "disturbance", error);
        ScenarioDisturbance d;
        std::string kind = "step";
        if (!s.only({"axis", "kind", "value", "t_s", "duration_s", "width_s", "freq_hz",
                     "phase_deg", "cutoff_hz"}) ||
            !s.axis("axis", d.axis, true) || !s.string("kind", kind) ||
            !s.number("value", d.value) || !s.number("t_s", d.t_s) ||
            !s.number("duration_s", d.duration_s) || !s.number("width_s", d.width_s) ||
            !s.number("freq_hz", d.freq_hz) || !s.number("phase_deg", d.phase_deg) ||
            !s.number("cutoff_hz", d.cutoff_hz)) {
          return false;
        }
        const auto k = disturbance_kind(kind);
        if (!k) return s.fail(*t.get("kind"), "kind", "expected step, impulse, sine or random");
        d.kind = *k;
        sc.disturbances.push_back(d);
        return true;
      })) {
    return false;
  }
  if (const toml::table* t = root["sensor"].as_table()) {
    Table s(*t, "sensor", error);
    std::int64_t node = 0;
    if (!s.only({"angle_noise_deg", "rate_noise_dps", "gyro_bias_dps", "latency_s", "rate_hz",
                 "node_id"}) ||
        !s.integer("node_id", node) ||
        !s.number("angle_noise_deg", sc.sensor.angle_noise_deg) ||
        !s.number("rate_noise_dps", sc.sensor.rate_noise_dps) ||
        !s.numbers3("gyro_bias_dps", sc.sensor.gyro_bias_dps) ||
        !s.number("latency_s", sc.sensor.latency_s) || !s.number("rate_hz", sc.sensor.rate_hz)) {
      return false;
    }
    if (node < 0 || node > 127) return s.fail(*t->get("node_id"), "node_id", "must be in [0, 127]");
    sc.sensor.node_id = static_cast<int>(node);
  }
  if (const toml::table* t = root["plant"].as_table()) {
    Table s(*t, "plant", error);
    std::int64_t sub = sc.plant.substeps;
    if (!s.only({"rotor_tau_s", "substeps", "viscous_nm_s", "coulomb_nm"}) ||
        !s.number("rotor_tau_s", sc.plant.rotor_tau_s) || !s.integer("substeps", sub) ||
        !s.numbers3("viscous_nm_s", sc.plant.viscous_nm_s) ||
        !s.numbers3("coulomb_nm", sc.plant.coulomb_nm)) {
      return false;
    }
    if (sub < 1 || sub > 1000) return s.fail(*t->get("substeps"), "substeps", "must be in [1, 1000]");
    sc.plant.substeps = static_cast<int>(sub);
  }
  return validate_scenario(sc, error);
}

}  // namespace

std::optional<ControllerKind> controller_of(std::string_view s) {
  ControllerKind k{};
  if (!controller_from_name(s.data(), s.size(), k)) return std::nullopt;
  return k;
}

std::optional<DisturbanceKind> disturbance_kind(std::string_view s) {
  for (std::size_t i = 0; i < kDisturbanceKindNames.size(); ++i) {
    if (s == kDisturbanceKindNames[i]) return static_cast<DisturbanceKind>(i);
  }
  return std::nullopt;
}

std::optional<int> parse_axis(std::string_view s) {
  if (s == "roll") return 0;
  if (s == "pitch") return 1;
  if (s == "yaw") return 2;
  return std::nullopt;
}

std::optional<Scenario> load_scenario_string(std::string_view text, std::string_view name,
                                             std::string& error) {
  Scenario sc;
  try {
    const toml::table root = toml::parse(text, name);
    if (!load(root, sc, error)) {
      error = std::string(name) + ":" + error;
      return std::nullopt;
    }
  } catch (const toml::parse_error& e) {
    error = std::string(name) + ":" + std::to_string(e.source().begin.line) + ": " +
            std::string(e.description());
    return std::nullopt;
  }
  return sc;
}

std::optional<Scenario> load_scenario_file(const std::string& path, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = path + ": cannot open the scenario file";
    return std::nullopt;
  }
  std::ostringstream s;
  s << in.rdbuf();
  return load_scenario_string(s.str(), path, error);
}

bool parse_initial(std::string_view s, Scenario& sc, std::string& error) {
  const std::size_t colon = s.find(':');
  const auto axis = parse_axis(s.substr(0, colon));
  double v = 0.0;
  if (colon == std::string_view::npos || !axis || !parse_number(s.substr(colon + 1), v)) {
    error = "--initial " + std::string(s) + ": expected AXIS:DEGREES, e.g. roll:10";
    return false;
  }
  sc.initial_deg[static_cast<std::size_t>(*axis)] = v;
  return true;
}

bool parse_setpoint(std::string_view s, SetpointChange& out, std::string& error) {
  const std::size_t colon = s.find(':');
  const std::size_t at = s.find('@');
  const auto axis = parse_axis(s.substr(0, colon));
  double deg = 0.0, t = 0.0;
  const bool ok = colon != std::string_view::npos && axis &&
                  parse_number(s.substr(colon + 1, at == std::string_view::npos
                                                       ? std::string_view::npos
                                                       : at - colon - 1),
                               deg) &&
                  (at == std::string_view::npos || parse_number(s.substr(at + 1), t));
  if (!ok) {
    error = "--setpoint " + std::string(s) + ": expected AXIS:DEGREES[@SECONDS], e.g. pitch:5@3";
    return false;
  }
  out = SetpointChange{*axis, deg, t};
  return true;
}

bool parse_disturbance(std::string_view s, ScenarioDisturbance& out, std::string& error) {
  // axis:kind:value@t[:duration]
  const auto fail = [&] {
    error = "--disturbance " + std::string(s) +
            ": expected AXIS:KIND:VALUE@SECONDS[:DURATION] with KIND step, impulse, sine or "
            "random, e.g. pitch:step:0.05@2:3";
    return false;
  };
  const std::size_t c1 = s.find(':');
  if (c1 == std::string_view::npos) return fail();
  const std::size_t c2 = s.find(':', c1 + 1);
  const std::size_t at = s.find('@', c2 == std::string_view::npos ? c1 : c2);
  if (c2 == std::string_view::npos || at == std::string_view::npos) return fail();
  const std::size_t c3 = s.find(':', at + 1);
  const auto axis = parse_axis(s.substr(0, c1));
  const std::string_view kind = s.substr(c1 + 1, c2 - c1 - 1);
  ScenarioDisturbance d;
  const auto k = disturbance_kind(kind);
  if (!axis || !k || !parse_number(s.substr(c2 + 1, at - c2 - 1), d.value)) return fail();
  d.kind = *k;
  const std::string_view t = c3 == std::string_view::npos ? s.substr(at + 1)
                                                          : s.substr(at + 1, c3 - at - 1);
  if (!parse_number(t, d.t_s)) return fail();
  if (c3 != std::string_view::npos) {
    double dur = 0.0;
    if (!parse_number(s.substr(c3 + 1), dur)) return fail();
    if (d.kind == DisturbanceKind::impulse) {
      d.width_s = dur;
    } else {
      d.duration_s = dur;
    }
  }
  d.axis = *axis;
  out = d;
  return true;
}

bool validate_scenario(const Scenario& sc, std::string& error) {
  auto bad = [&](const std::string& key, const char* why) {
    error = key + ": " + why;
    return false;
  };
  if (!std::isfinite(sc.duration_s) || !(sc.duration_s > 0.0) || !(sc.duration_s <= 86400.0)) {
    return bad("scenario.duration_s", "must be in (0, 86400] s");
  }
  if (sc.controllers.empty()) return bad("scenario.controllers", "must name at least one");
  for (std::size_t a = 0; a < 3; ++a) {
    if (!std::isfinite(sc.initial_deg[a]) || std::abs(sc.initial_deg[a]) > (a == 2 ? 180.0 : 60.0)) {
      return bad("initial.attitude_deg", "must be finite, |roll|, |pitch| <= 60, |yaw| <= 180");
    }
    if (!std::isfinite(sc.initial_rate_dps[a]) || std::abs(sc.initial_rate_dps[a]) > 1000.0) {
      return bad("initial.rate_dps", "must be finite and |rate| <= 1000 deg/s");
    }
  }
  for (const SetpointChange& c : sc.setpoints) {
    if (!std::isfinite(c.deg) || !std::isfinite(c.t_s) || c.t_s < 0.0) {
      return bad("setpoint", "deg and t_s must be finite, t_s >= 0");
    }
  }
  for (const ScenarioDisturbance& d : sc.disturbances) {
    if (!std::isfinite(d.value) || std::abs(d.value) > 10.0) {
      return bad("disturbance.value", "must be finite and within +-10 (N m or N m s)");
    }
    if (!std::isfinite(d.t_s) || d.t_s < 0.0) return bad("disturbance.t_s", "must be >= 0");
    if (std::isnan(d.duration_s) || !(d.duration_s > 0.0)) {
      return bad("disturbance.duration_s", "must be > 0");
    }
    if (d.kind == DisturbanceKind::impulse && (!std::isfinite(d.width_s) || !(d.width_s > 0.0))) {
      return bad("disturbance.width_s", "must be > 0");
    }
    if (d.kind == DisturbanceKind::sine && (!std::isfinite(d.freq_hz) || !(d.freq_hz > 0.0))) {
      return bad("disturbance.freq_hz", "must be > 0");
    }
    if (d.kind == DisturbanceKind::random && (!std::isfinite(d.cutoff_hz) || !(d.cutoff_hz > 0.0))) {
      return bad("disturbance.cutoff_hz", "must be > 0");
    }
  }
  const SensorSpec& s = sc.sensor;
  if (!std::isfinite(s.angle_noise_deg) || s.angle_noise_deg < 0.0 ||
      !std::isfinite(s.rate_noise_dps) || s.rate_noise_dps < 0.0) {
    return bad("sensor", "noise must be finite and >= 0");
  }
  for (const double b : s.gyro_bias_dps) {
    if (!std::isfinite(b) || std::abs(b) > 100.0) return bad("sensor.gyro_bias_dps", "must be within +-100");
  }
  if (!std::isfinite(s.latency_s) || s.latency_s < 0.0 || s.latency_s > 0.05) {
    return bad("sensor.latency_s", "must be in [0, 0.05] s");
  }
  if (s.node_id < 0 || s.node_id > 127) return bad("sensor.node_id", "must be in [0, 127]");
  if (!std::isfinite(s.rate_hz) || s.rate_hz < 10.0 || s.rate_hz > 2000.0) {
    return bad("sensor.rate_hz", "must be in [10, 2000] Hz");
  }
  if (!std::isfinite(sc.plant.rotor_tau_s) || sc.plant.rotor_tau_s < 0.0 ||
      sc.plant.rotor_tau_s > 1.0) {
    return bad("plant.rotor_tau_s", "must be in [0, 1] s");
  }
  for (std::size_t a = 0; a < 3; ++a) {
    if (!std::isfinite(sc.plant.viscous_nm_s[a]) || sc.plant.viscous_nm_s[a] < 0.0 ||
        !std::isfinite(sc.plant.coulomb_nm[a]) || sc.plant.coulomb_nm[a] < 0.0) {
      return bad("plant", "friction coefficients must be finite and >= 0");
    }
  }
  return true;
}

double setpoint_at(const Scenario& sc, int axis, double t_s) {
  double v = 0.0, latest = -1.0;
  for (const SetpointChange& c : sc.setpoints) {
    if (c.axis == axis && c.t_s <= t_s && c.t_s >= latest) {
      v = c.deg;
      latest = c.t_s;
    }
  }
  return v;
}

}  // namespace lqdg::sil
