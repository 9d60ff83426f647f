// SIL scenarios from TOML files and the command line (scenario.hpp; docs/sil.md).
//
// Files go through the project's one strict TOML reader (lqdg/host/toml_reader.hpp): unknown
// keys and tables refused, types checked, every error `file:line:col: key: reason`; a value
// that validate_scenario() refuses is reported at its line too.
#include "sil/scenario.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "lqdg/host/text_file.hpp"
#include "lqdg/host/text_format.hpp"
#include "lqdg/host/toml_reader.hpp"

namespace lqdg::sil {

using host::Need;
using host::quoted_prefix;
using host::TomlTable;

namespace {

constexpr Need kOpt = Need::optional;
constexpr std::array<const char*, 3> kAxisNames3{"roll", "pitch", "yaw"};

bool parse_number(std::string_view s, double& out) {
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, out);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(out);
}

/// The required "axis" of a [[setpoint]] or [[disturbance]] table.
bool read_axis(TomlTable& t, int& axis) {
  std::size_t i = 0;
  if (!t.choice("axis", kAxisNames3, i, Need::required, "axis")) return false;
  axis = static_cast<int>(i);
  return true;
}

bool load(TomlTable root, Scenario& sc) {
  if (!root.only({"scenario", "initial", "setpoint", "disturbance", "excitation", "sensor",
                  "plant"})) {
    return false;
  }
  TomlTable s = root.table("scenario", kOpt);
  if (!s.only({"name", "description", "duration_s", "controllers", "seed"}) ||
      !s.string("name", sc.name, kOpt, "a name") ||
      !s.string("description", sc.description, kOpt, "one line") ||
      !s.number("duration_s", sc.duration_s, kOpt, "s") ||
      !s.integer("seed", sc.seed, kOpt, "a random seed")) {
    return false;
  }
  if (s.has("controllers")) {
    std::vector<ControllerKind> list;
    if (!s.choices("controllers", kControllerNames, 16,
                   [&](std::size_t i) { list.push_back(static_cast<ControllerKind>(i)); }, kOpt,
                   "controller")) {
      return false;
    }
    sc.controllers = list;
  }
  TomlTable init = root.table("initial", kOpt);
  if (!init.only({"attitude_deg", "rate_dps"}) ||
      !init.numbers("attitude_deg", sc.initial_deg, kOpt, "[roll, pitch, yaw]", "an angle in deg") ||
      !init.numbers("rate_dps", sc.initial_rate_dps, kOpt, "[roll, pitch, yaw]",
                    "a rate in deg/s")) {
    return false;
  }
  if (!root.tables("setpoint", [&](TomlTable& t) {
        SetpointChange c;
        if (!t.only({"axis", "deg", "t_s"}) || !read_axis(t, c.axis) ||
            !t.number("deg", c.deg, kOpt, "deg") || !t.number("t_s", c.t_s, kOpt, "s")) {
          return false;
        }
        sc.setpoints.push_back(c);
        return true;
      })) {
    return false;
  }
  if (!root.tables("disturbance", [&](TomlTable& t) {
        ScenarioDisturbance d;
        std::size_t kind = 0;
        if (!t.only({"axis", "kind", "value", "t_s", "duration_s", "width_s", "freq_hz",
                     "phase_deg", "cutoff_hz"}) ||
            !read_axis(t, d.axis) ||
            !t.choice("kind", kDisturbanceKindNames, kind, kOpt, "disturbance kind") ||
            !t.number("value", d.value, kOpt, "N m, or N m s for an impulse") ||
            !t.number("t_s", d.t_s, kOpt, "s") ||
            !t.number("duration_s", d.duration_s, kOpt, "s") ||
            !t.number("width_s", d.width_s, kOpt, "s") ||
            !t.number("freq_hz", d.freq_hz, kOpt, "Hz") ||
            !t.number("phase_deg", d.phase_deg, kOpt, "deg") ||
            !t.number("cutoff_hz", d.cutoff_hz, kOpt, "Hz")) {
          return false;
        }
        d.kind = static_cast<DisturbanceKind>(kind);
        // A key of another kind would be read and never used: refused with the reason.
        struct KindKey {
          const char* key;
          bool applies;
          const char* why;
        };
        const bool impulse = d.kind == DisturbanceKind::impulse;
        const KindKey kind_keys[] = {
            {"width_s", impulse, "applies to impulses only"},
            {"duration_s", !impulse, "does not apply to an impulse, whose width_s is its duration"},
            {"freq_hz", d.kind == DisturbanceKind::sine, "applies to sine disturbances only"},
            {"phase_deg", d.kind == DisturbanceKind::sine, "applies to sine disturbances only"},
            {"cutoff_hz", d.kind == DisturbanceKind::random, "applies to random disturbances only"},
        };
        for (const KindKey& k : kind_keys) {
          if (!k.applies && t.has(k.key)) {
            return t.fail(k.key, std::string(k.why) + "; this one is a " +
                                     kDisturbanceKindNames[kind] + " and would ignore it");
          }
        }
        sc.disturbances.push_back(d);
        return true;
      })) {
    return false;
  }
  if (!root.tables("excitation", [&](TomlTable& t) {
        Excitation e;
        std::size_t kind = 0;
        if (!t.only({"axis", "kind", "amplitude_deg", "t_s", "duration_s", "f0_hz", "f1_hz",
                     "taper_s", "bit_s"}) ||
            !read_axis(t, e.axis) ||
            !t.choice("kind", kExcitationKindNames, kind, Need::required, "excitation kind") ||
            !t.number("amplitude_deg", e.amplitude_deg, Need::required, "deg") ||
            !t.number("t_s", e.t_s, kOpt, "s") ||
            !t.number("duration_s", e.duration_s, Need::required, "s") ||
            !t.number("f0_hz", e.f0_hz, kOpt, "Hz") || !t.number("f1_hz", e.f1_hz, kOpt, "Hz") ||
            !t.number("taper_s", e.taper_s, kOpt, "s") || !t.number("bit_s", e.bit_s, kOpt, "s")) {
          return false;
        }
        e.kind = static_cast<ExcitationKind>(kind);
        const bool chirp = e.kind == ExcitationKind::chirp;
        for (const char* k : {"f0_hz", "f1_hz", "taper_s"}) {
          if (!chirp && t.has(k)) {
            return t.fail(k, "applies to chirp excitations only; this one is a prbs and would "
                             "ignore it");
          }
        }
        if (chirp && t.has("bit_s")) {
          return t.fail("bit_s", "applies to prbs excitations only; this one is a chirp and "
                                 "would ignore it");
        }
        sc.excitations.push_back(e);
        return true;
      })) {
    return false;
  }
  TomlTable sensor = root.table("sensor", kOpt);
  if (!sensor.only({"angle_noise_deg", "rate_noise_dps", "gyro_bias_dps", "latency_s", "rate_hz",
                    "node_id"}) ||
      !sensor.integer("node_id", sc.sensor.node_id, kOpt, "a node ID, 0..127") ||
      !sensor.number("angle_noise_deg", sc.sensor.angle_noise_deg, kOpt, "deg") ||
      !sensor.number("rate_noise_dps", sc.sensor.rate_noise_dps, kOpt, "deg/s") ||
      !sensor.numbers("gyro_bias_dps", sc.sensor.gyro_bias_dps, kOpt, "[roll, pitch, yaw]",
                      "a bias in deg/s") ||
      !sensor.number("latency_s", sc.sensor.latency_s, kOpt, "s") ||
      !sensor.number("rate_hz", sc.sensor.rate_hz, kOpt, "Hz")) {
    return false;
  }
  TomlTable plant = root.table("plant", kOpt);
  return plant.only({"rotor_tau_s", "substeps", "viscous_nm_s", "coulomb_nm", "rotor_reaction",
                     "cg_offset_m", "mass_kg", "inertia_scale", "thrust_coeff_scale",
                     "drag_coeff_scale", "esc_full_scale_scale"}) &&
         plant.boolean("rotor_reaction", sc.plant.rotor_reaction, kOpt,
                       "the rotors' acceleration reaction torque on yaw") &&
         plant.number("cg_offset_m", sc.plant.cg_offset_m, kOpt, "m below the gimbal centre") &&
         plant.number("mass_kg", sc.plant.mass_kg, kOpt, "kg; 0: 4 b Omega_mean^2 / g") &&
         plant.numbers("inertia_scale", sc.plant.inertia_scale, kOpt, "[roll, pitch, yaw]",
                       "a factor on the configured inertia") &&
         plant.number("thrust_coeff_scale", sc.plant.thrust_coeff_scale, kOpt, "a factor") &&
         plant.number("drag_coeff_scale", sc.plant.drag_coeff_scale, kOpt, "a factor") &&
         plant.number("esc_full_scale_scale", sc.plant.esc_full_scale_scale, kOpt, "a factor") &&
         plant.number("rotor_tau_s", sc.plant.rotor_tau_s, kOpt, "s") &&
         plant.integer("substeps", sc.plant.substeps, kOpt, "RK4 steps per period, 1..1000") &&
         plant.numbers("viscous_nm_s", sc.plant.viscous_nm_s, kOpt, "[roll, pitch, yaw]",
                       "N m s/rad") &&
         plant.numbers("coulomb_nm", sc.plant.coulomb_nm, kOpt, "[roll, pitch, yaw]", "N m");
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

host::Result<Scenario> load_scenario_string(std::string_view text, std::string_view name) {
  host::Result<host::TomlDocument> doc = host::TomlDocument::parse(text, name);
  if (!doc) return doc.error();
  Scenario sc;
  if (!load(doc->root(), sc)) return doc->error();
  const ScenarioCheck check = check_scenario(sc);
  if (!check.ok()) {
    doc->fail_at(check.key, check.reason);
    return doc->error();
  }
  return sc;
}

host::Result<Scenario> load_scenario_file(const std::string& path) {
  host::Result<std::string> text = host::read_text_file(path, "scenario file", kMaxScenarioBytes);
  if (!text) return text.error();
  return load_scenario_string(*text, path);
}

host::Result<void> parse_initial(std::string_view s, Scenario& sc) {
  const std::size_t colon = s.find(':');
  const auto axis = parse_axis(s.substr(0, colon));
  double v = 0.0;
  if (colon == std::string_view::npos || !axis || !parse_number(s.substr(colon + 1), v)) {
    return host::error("--initial " + quoted_prefix(s) + ": expected AXIS:DEGREES, e.g. roll:10");
  }
  sc.initial_deg[static_cast<std::size_t>(*axis)] = v;
  return host::ok();
}

host::Result<void> parse_initials(const std::vector<std::string>& args, Scenario& sc) {
  sc.initial_deg = {0.0, 0.0, 0.0};
  std::array<bool, 3> seen{};
  for (const std::string& a : args) {
    if (auto r = parse_initial(a, sc); !r) return r;
    const auto axis = parse_axis(std::string_view(a).substr(0, a.find(':')));
    auto& was = seen[static_cast<std::size_t>(*axis)];
    if (was) {
      return host::error("--initial " + quoted_prefix(a) + ": " + kAxisNames3[static_cast<std::size_t>(*axis)] +
                         " is given twice; give each axis once");
    }
    was = true;
  }
  return host::ok();
}

host::Result<SetpointChange> parse_setpoint(std::string_view s) {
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
    return host::error("--setpoint " + quoted_prefix(s) +
                       ": expected AXIS:DEGREES[@SECONDS], e.g. pitch:5@3");
  }
  return SetpointChange{*axis, deg, t};
}

host::Result<ScenarioDisturbance> parse_disturbance(std::string_view s) {
  // axis:kind:value@t[:duration]
  const auto fail = [&]() -> host::Result<ScenarioDisturbance> {
    return host::error("--disturbance " + quoted_prefix(s) +
                       ": expected AXIS:KIND:VALUE@SECONDS[:DURATION] with KIND step, impulse, "
                       "sine or random, e.g. pitch:step:0.05@2:3");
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
  return d;
}

ScenarioCheck check_scenario(const Scenario& sc) {
  ScenarioCheck c;
  const auto bad = [&](std::string key, const char* why) {
    c.key = std::move(key);
    c.reason = why;
    return c;
  };
  const auto at = [](const char* table, std::size_t i, const char* key) {
    return std::string(table) + "[" + std::to_string(i) + "]." + key;
  };
  if (!std::isfinite(sc.duration_s) || !(sc.duration_s > 0.0) || !(sc.duration_s <= 86400.0)) {
    return bad("scenario.duration_s", "must be in (0, 86400] s");
  }
  if (sc.controllers.empty()) return bad("scenario.controllers", "must name at least one");
  for (std::size_t i = 0; i < sc.controllers.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (sc.controllers[j] == sc.controllers[i]) {
        return bad("scenario.controllers", "names a controller twice (its second flight would "
                                           "replace the first in metrics.json); name each once");
      }
    }
  }
  const double end = sc.duration_s;
  const auto after_end = [&](const std::string& key, double t) {
    c.key = key;
    c.reason = host::format("starts at %g s, not before the end of the flight "
                            "(scenario.duration_s = %g s), so it would never be flown; move it "
                            "or make the flight longer",
                            t, end);
    return c;
  };
  for (std::size_t a = 0; a < 3; ++a) {
    if (!std::isfinite(sc.initial_deg[a]) || std::abs(sc.initial_deg[a]) > (a == 2 ? 180.0 : 60.0)) {
      return bad("initial.attitude_deg", "must be finite, |roll|, |pitch| <= 60, |yaw| <= 180");
    }
    if (!std::isfinite(sc.initial_rate_dps[a]) || std::abs(sc.initial_rate_dps[a]) > 1000.0) {
      return bad("initial.rate_dps", "must be finite and |rate| <= 1000 deg/s");
    }
  }
  if (sc.setpoints.size() > kMaxSetpoints) {
    return bad("setpoint", "more than 1000 setpoint changes; a flight is checked against every "
                           "one at every step");
  }
  for (std::size_t i = 0; i < sc.setpoints.size(); ++i) {
    const SetpointChange& p = sc.setpoints[i];
    if (!std::isfinite(p.deg)) return bad(at("setpoint", i, "deg"), "must be finite");
    if (!std::isfinite(p.t_s) || p.t_s < 0.0) return bad(at("setpoint", i, "t_s"), "must be finite and >= 0");
    if (!(p.t_s < end)) return after_end(at("setpoint", i, "t_s"), p.t_s);
    for (std::size_t j = 0; j < i; ++j) {
      if (sc.setpoints[j].axis == p.axis && sc.setpoints[j].t_s == p.t_s) {
        c.key = at("setpoint", i, "t_s");
        c.reason = host::format("a second %s setpoint at t = %g s (setpoint[%zu] is the first); "
                                "one of the two would never be flown",
                                kAxisNames3[static_cast<std::size_t>(p.axis)], p.t_s, j);
        return c;
      }
    }
  }
  std::array<std::size_t, kDisturbanceKindNames.size()> per_kind{};
  for (std::size_t i = 0; i < sc.disturbances.size(); ++i) {
    const ScenarioDisturbance& d = sc.disturbances[i];
    if (!std::isfinite(d.value) || std::abs(d.value) > 10.0) {
      return bad(at("disturbance", i, "value"), "must be finite and within +-10 (N m or N m s)");
    }
    if (!std::isfinite(d.t_s) || d.t_s < 0.0) return bad(at("disturbance", i, "t_s"), "must be >= 0");
    if (++per_kind[static_cast<std::size_t>(d.kind)] > kMaxDisturbancesPerKind) {
      c.key = at("disturbance", i, "kind");
      c.reason = host::format("more than %zu %s disturbances; a flight has at most %zu of each "
                              "kind",
                              kMaxDisturbancesPerKind,
                              kDisturbanceKindNames[static_cast<std::size_t>(d.kind)],
                              kMaxDisturbancesPerKind);
      return c;
    }
    if (!(d.t_s < end)) return after_end(at("disturbance", i, "t_s"), d.t_s);
    if (std::isnan(d.duration_s) || !(d.duration_s > 0.0)) {
      return bad(at("disturbance", i, "duration_s"), "must be > 0");
    }
    if (d.kind == DisturbanceKind::impulse && (!std::isfinite(d.width_s) || !(d.width_s > 0.0))) {
      return bad(at("disturbance", i, "width_s"), "must be > 0");
    }
    if (d.kind == DisturbanceKind::impulse && d.t_s + d.width_s > end) {
      c.key = at("disturbance", i, "width_s");
      c.reason = host::format("the impulse ends at %g s, after the end of the flight "
                              "(scenario.duration_s = %g s), so not all of its area would be "
                              "delivered; end it by then",
                              d.t_s + d.width_s, end);
      return c;
    }
    if (d.kind == DisturbanceKind::sine && (!std::isfinite(d.freq_hz) || !(d.freq_hz > 0.0))) {
      return bad(at("disturbance", i, "freq_hz"), "must be > 0");
    }
    if (d.kind == DisturbanceKind::random && (!std::isfinite(d.cutoff_hz) || !(d.cutoff_hz > 0.0))) {
      return bad(at("disturbance", i, "cutoff_hz"), "must be > 0");
    }
  }
  for (std::size_t i = 0; i < sc.excitations.size(); ++i) {
    const Excitation& e = sc.excitations[i];
    if (const host::ExcitationCheck x = host::check_excitation(e, end); !x.ok()) {
      c.key = at("excitation", i, x.key.c_str());
      c.reason = x.reason;
      return c;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (sc.excitations[j].axis == e.axis) {
        c.key = at("excitation", i, "axis");
        c.reason = host::format("a second excitation on %s (excitation[%zu] is the first); "
                                "excite each axis once",
                                kAxisNames3[static_cast<std::size_t>(e.axis)], j);
        return c;
      }
    }
  }
  const SensorSpec& s = sc.sensor;
  if (!std::isfinite(s.angle_noise_deg) || s.angle_noise_deg < 0.0) {
    return bad("sensor.angle_noise_deg", "must be finite and >= 0");
  }
  if (!std::isfinite(s.rate_noise_dps) || s.rate_noise_dps < 0.0) {
    return bad("sensor.rate_noise_dps", "must be finite and >= 0");
  }
  for (const double b : s.gyro_bias_dps) {
    if (!std::isfinite(b) || std::abs(b) > 100.0) return bad("sensor.gyro_bias_dps", "must be within +-100");
  }
  if (!std::isfinite(s.latency_s) || s.latency_s < 0.0 || s.latency_s > 0.05) {
    return bad("sensor.latency_s", "must be in [0, 0.05] s");
  }
  if (s.latency_s > 0.0 && s.latency_s < 1e-6) {
    return bad("sensor.latency_s", "must be 0 or at least 1e-6 s: the simulated bus counts "
                                   "microseconds, so a shorter latency would be none");
  }
  if (s.node_id < 0 || s.node_id > 127) return bad("sensor.node_id", "must be in [0, 127]");
  if (!std::isfinite(s.rate_hz) || s.rate_hz < 10.0 || s.rate_hz > 2000.0) {
    return bad("sensor.rate_hz", "must be in [10, 2000] Hz");
  }
  if (!std::isfinite(sc.plant.rotor_tau_s) || sc.plant.rotor_tau_s < 0.0 ||
      sc.plant.rotor_tau_s > 1.0) {
    return bad("plant.rotor_tau_s", "must be in [0, 1] s");
  }
  if (sc.plant.substeps < 1 || sc.plant.substeps > 1000) {
    return bad("plant.substeps", "must be in [1, 1000]");
  }
  const auto factor_ok = [](double f) { return std::isfinite(f) && f >= 0.1 && f <= 10.0; };
  for (std::size_t a = 0; a < 3; ++a) {
    if (!factor_ok(sc.plant.inertia_scale[a])) {
      return bad("plant.inertia_scale", "factors must be in [0.1, 10]");
    }
  }
  if (!factor_ok(sc.plant.thrust_coeff_scale)) return bad("plant.thrust_coeff_scale", "must be in [0.1, 10]");
  if (!factor_ok(sc.plant.drag_coeff_scale)) return bad("plant.drag_coeff_scale", "must be in [0.1, 10]");
  if (!factor_ok(sc.plant.esc_full_scale_scale)) {
    return bad("plant.esc_full_scale_scale", "must be in [0.1, 10]");
  }
  if (!std::isfinite(sc.plant.cg_offset_m) || std::abs(sc.plant.cg_offset_m) > 0.1) {
    return bad("plant.cg_offset_m", "must be in [-0.1, 0.1] m");
  }
  if (!std::isfinite(sc.plant.mass_kg) || sc.plant.mass_kg < 0.0 || sc.plant.mass_kg > 100.0) {
    return bad("plant.mass_kg", "must be in [0, 100] kg (0: the hover mass)");
  }
  for (std::size_t a = 0; a < 3; ++a) {
    if (!std::isfinite(sc.plant.viscous_nm_s[a]) || sc.plant.viscous_nm_s[a] < 0.0) {
      return bad("plant.viscous_nm_s", "friction coefficients must be finite and >= 0");
    }
    if (!std::isfinite(sc.plant.coulomb_nm[a]) || sc.plant.coulomb_nm[a] < 0.0) {
      return bad("plant.coulomb_nm", "friction torques must be finite and >= 0");
    }
  }
  return c;
}

host::Result<void> validate_scenario(const Scenario& sc) {
  const ScenarioCheck c = check_scenario(sc);
  if (c.ok()) return host::ok();
  return host::error(c.key + ": " + c.reason);
}

std::uint64_t flight_steps(const Scenario& sc, double period_s) {
  return static_cast<std::uint64_t>(std::ceil(sc.duration_s / period_s - 1e-9));
}

ScenarioCheck check_flight(const Scenario& sc, const RigConfig& cfg) {
  ScenarioCheck c;
  const double dt = cfg.loop.period_s;
  if (!(sc.duration_s >= dt)) {
    c.key = "scenario.duration_s";
    c.reason = host::format("%g s is shorter than one loop period (loop.period_s = %g s), so "
                            "nothing would be flown",
                            sc.duration_s, dt);
    return c;
  }
  const std::uint64_t steps = flight_steps(sc, dt);
  if (steps > kMaxFlightSteps) {
    c.key = "scenario.duration_s";
    c.reason = host::format("%g s is %llu control steps at loop.period_s = %g s; a flight has at "
                            "most %llu per controller (its rows are kept in memory for the "
                            "metrics, about 330 bytes a step)",
                            sc.duration_s, static_cast<unsigned long long>(steps), dt,
                            static_cast<unsigned long long>(kMaxFlightSteps));
    return c;
  }
  for (std::size_t i = 0; i < sc.setpoints.size(); ++i) {
    const SetpointChange& p = sc.setpoints[i];
    const auto a = static_cast<std::size_t>(p.axis);
    const double limit = cfg.control.angle_limit_deg[a];
    // yaw wraps: a heading is flown as its equivalent in [-180, 180]
    const double flown = a == 2 ? std::remainder(p.deg, 360.0) : p.deg;
    if (std::abs(flown) > limit * (1.0 + 1e-12)) {
      c.key = "setpoint[" + std::to_string(i) + "].deg";
      c.reason = host::format("%g deg is beyond the rig's control.angle_limit_deg[%zu] = %g deg; "
                              "the loop would clamp it to %g deg and the metrics would measure "
                              "against a setpoint that was never flown",
                              p.deg, a, limit, std::copysign(limit, flown));
      return c;
    }
  }
  for (std::size_t i = 0; i < sc.excitations.size(); ++i) {
    const Excitation& e = sc.excitations[i];
    const auto a = static_cast<std::size_t>(e.axis);
    double base = 0.0;  // the largest setpoint the excitation rides on
    for (const SetpointChange& p : sc.setpoints) {
      if (p.axis == e.axis) base = std::max(base, std::abs(a == 2 ? std::remainder(p.deg, 360.0) : p.deg));
    }
    if (const host::ExcitationCheck x = host::check_excitation_flight(e, base, cfg); !x.ok()) {
      c.key = "excitation[" + std::to_string(i) + "]." + x.key;
      c.reason = x.reason;
      return c;
    }
  }
  return c;
}

double setpoint_at(const Scenario& sc, int axis, double t_s) {
  double v = 0.0, latest = -1.0;
  for (const SetpointChange& c : sc.setpoints) {
    if (c.axis == axis && c.t_s <= t_s && c.t_s >= latest) {
      v = c.deg;
      latest = c.t_s;
    }
  }
  for (const Excitation& e : sc.excitations) {
    if (e.axis == axis) v += excitation_at(e, sc.seed, t_s);
  }
  return v;
}

}  // namespace lqdg::sil
