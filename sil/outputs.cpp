#include "sil/outputs.hpp"

#include "lqdg/host/install_paths.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace lqdg::sil {

namespace {

constexpr const char* kAxes[3] = {"roll", "pitch", "yaw"};

void put(std::string& s, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  s += buf;
}

/// The first disturbance's start, on any axis (axis < 0) or on `axis`.
double first_disturbance(const Scenario& sc, int axis = -1) {
  double t = std::numeric_limits<double>::infinity();
  for (const ScenarioDisturbance& d : sc.disturbances)
    if (axis < 0 || d.axis == axis) t = std::min(t, d.t_s);
  return t;
}

nlohmann::ordered_json opt(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

}  // namespace

std::vector<std::string> csv_columns() {
  std::vector<std::string> c{"t"};
  const char* ang[3] = {"roll", "pitch", "yaw"};
  const char* rat[3] = {"p", "q", "r"};
  for (const char* a : ang) c.emplace_back(a);
  for (const char* a : rat) c.emplace_back(a);
  for (const char* a : ang) c.push_back(std::string(a) + "_meas");
  for (const char* a : rat) c.push_back(std::string(a) + "_meas");
  for (const char* a : ang) c.push_back(std::string(a) + "_setpoint");
  for (const char* a : ang) c.push_back(std::string(a) + "_ref");
  for (const char* a : ang) c.push_back(std::string(a) + "_integrator");
  for (const char* a : ang) c.push_back("u_" + std::string(a) + "_demand");
  for (const char* a : ang) c.push_back("u_" + std::string(a));
  for (int i = 1; i <= 4; ++i) c.push_back("omega" + std::to_string(i) + "_cmd");
  for (int i = 1; i <= 4; ++i) c.push_back("omega" + std::to_string(i));
  for (const char* a : ang) c.push_back("d_" + std::string(a));
  for (const char* a : ang) c.push_back("sat_" + std::string(a));
  c.emplace_back("state");
  return c;
}

host::Result<void> write_csv(const std::string& path, const RunResult& r) {
  std::ofstream f(path);
  if (!f) return host::error("cannot write " + path);
  std::string line;
  const auto cols = csv_columns();
  for (std::size_t i = 0; i < cols.size(); ++i) line += (i ? "," : "") + cols[i];
  f << line << '\n';
  for (const Row& x : r.rows) {
    line.clear();
    put(line, x.t);
    auto add3 = [&](const Vec3& v) {
      for (const double d : v) {
        line += ',';
        put(line, d);
      }
    };
    auto add4 = [&](const Vec4& v) {
      for (const double d : v) {
        line += ',';
        put(line, d);
      }
    };
    add3(x.angle);
    add3(x.rate);
    add3(x.angle_meas);
    add3(x.rate_meas);
    add3(x.setpoint);
    add3(x.reference);
    add3(x.integrator);
    add3(x.torque_demand);
    add3(x.torque);
    add4(x.omega_cmd);
    add4(x.omega);
    add3(x.disturbance);
    for (int a = 0; a < 3; ++a) line += (x.saturated >> a) & 1U ? ",1" : ",0";
    line += ',';
    line += to_string(x.state);
    f << line << '\n';
  }
  if (!f) return host::error("error writing " + path);
  return host::ok();
}

AxisMetrics axis_metrics(const Scenario& sc, const RunResult& r, int axis) {
  AxisTrace tr;
  const auto a = static_cast<std::size_t>(axis);
  for (const Row& x : r.rows) {
    tr.t.push_back(x.t);
    tr.angle.push_back(x.angle[a]);
    tr.setpoint.push_back(x.setpoint[a]);
    tr.reference.push_back(x.reference[a]);
    tr.torque.push_back(x.torque[a]);
    tr.saturated.push_back(static_cast<std::uint8_t>((x.saturated >> axis) & 1U));
  }
  MetricOptions o;
  o.first_disturbance_s = first_disturbance(sc);
  o.axis_disturbance_s = first_disturbance(sc, axis);
  for (std::size_t i = 1; i < r.rows.size(); ++i) {
    for (std::size_t b = 0; b < 3; ++b) {
      if (b != a && r.rows[i].setpoint[b] != r.rows[i - 1].setpoint[b]) {
        o.other_steps_s.push_back(r.rows[i].t);
        break;
      }
    }
  }
  o.wrap = axis == 2;
  return compute_metrics(tr, o);
}

nlohmann::ordered_json metrics_json(const Scenario& sc, const std::vector<RunResult>& runs) {
  nlohmann::ordered_json j;
  for (const RunResult& r : runs) {
    nlohmann::ordered_json c;
    for (int a = 0; a < 3; ++a) {
      const AxisMetrics m = axis_metrics(sc, r, a);
      c[kAxes[a]] = {{"settling_time_s", opt(m.settling_time_s)},
                     {"overshoot_pct", opt(m.overshoot_pct)},
                     {"steady_state_error_rad", opt(m.steady_state_error_rad)},
                     {"peak_deviation_rad", opt(m.peak_deviation_rad)},
                     {"iae_rad_s", m.iae_rad_s},
                     {"control_effort", m.control_effort},
                     {"saturation_fraction", m.saturation_fraction}};
    }
    j[to_string(r.controller)] = c;
  }
  return j;
}

nlohmann::ordered_json run_json(const Scenario& sc, const std::vector<RunResult>& runs) {
  nlohmann::ordered_json run;
  run["scenario"] = sc.name;
  run["duration_s"] = sc.duration_s;
  run["seed"] = sc.seed;
  for (const RunResult& r : runs) {
    run["runs"][to_string(r.controller)] = {
        {"ok", r.ok},
        {"failure", r.ok ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.failure)},
        {"flight_s", r.rows.empty() ? 0.0 : r.rows.back().t},  // recorded: t of the last row
        {"sim_seconds", r.sim_seconds},
        {"wall_seconds", r.wall_seconds},
        {"realtime_factor", r.wall_seconds > 0 ? r.sim_seconds / r.wall_seconds : 0.0},
        {"cpu_seconds", r.cpu_seconds},
        {"realtime_factor_cpu", r.cpu_seconds > 0 ? r.sim_seconds / r.cpu_seconds : 0.0},
        {"ahrs_accepted", r.ahrs_accepted},
        {"ahrs_rejected", r.ahrs_rejected},
        {"bus_frames", r.bus_frames}};
  }
  return run;
}

std::string comparison_table(const Scenario& sc, const std::vector<RunResult>& runs,
                             const nlohmann::ordered_json& metrics) {
  std::ostringstream s;
  char buf[256];
  auto cell = [&](const nlohmann::ordered_json& v, double scale, int decimals) {
    if (v.is_null()) return std::string("-");
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v.get<double>() * scale);
    return std::string(buf);
  };
  s << "\n";
  std::snprintf(buf, sizeof buf, "%-10s %-5s %10s %10s %12s %14s %12s %14s %7s\n", "controller",
                "axis", "settle s", "overshoot%", "ss err mrad", "peak dev mrad", "IAE mrad s",
                "effort N2m2s", "sat %");
  s << buf;
  for (const RunResult& r : runs) {
    const auto& c = metrics[to_string(r.controller)];
    for (int a = 0; a < 3; ++a) {
      const auto& m = c[kAxes[a]];
      std::snprintf(buf, sizeof buf, "%-10s %-5s %10s %10s %12s %14s %12s %14s %7s\n",
                    a == 0 ? to_string(r.controller) : "", kAxes[a],
                    cell(m["settling_time_s"], 1.0, 3).c_str(),
                    cell(m["overshoot_pct"], 1.0, 2).c_str(),
                    cell(m["steady_state_error_rad"], 1e3, 3).c_str(),
                    cell(m["peak_deviation_rad"], 1e3, 2).c_str(),
                    cell(m["iae_rad_s"], 1e3, 1).c_str(),
                    cell(m["control_effort"], 1.0, 4).c_str(),
                    cell(m["saturation_fraction"], 100.0, 1).c_str());
      s << buf;
    }
  }
  s << "\n";
  for (const RunResult& r : runs) {
    std::snprintf(buf, sizeof buf,
                  "%-5s %s  %.1f s simulated in %.3f s wall: %.0fx real time (%.0fx per CPU second); "
                  "AHRS samples %" PRIu64 " accepted, %" PRIu64 " refused; %" PRIu64 " CAN frames\n",
                  to_string(r.controller), r.ok ? "ok  " : "FAIL", r.sim_seconds, r.wall_seconds,
                  r.wall_seconds > 0 ? r.sim_seconds / r.wall_seconds : 0.0,
                  r.cpu_seconds > 0 ? r.sim_seconds / r.cpu_seconds : 0.0, r.ahrs_accepted,
                  r.ahrs_rejected, r.bus_frames);
    s << buf;
  }
  (void)sc;
  return s.str();
}

host::Result<std::string> make_plots(const std::string& dir, const Scenario& sc) {
  const std::string script = host::data_path("plot_sil.py");
  const auto quoted = [](const std::string& x) {
    std::string q = "'";
    for (const char c : x) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  std::string title;
  for (const char c : sc.name) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') title += c;
  }
  // Debian's interpreter, which python3-matplotlib installs into (a python3 earlier on PATH,
  // e.g. pyenv's, does not see it).
  const char* python = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
  const std::string cmd = std::string(python) + " " + quoted(script) + " " + quoted(dir) +
                          " --title '" + title + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return host::error("cannot run python3");
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int st = pclose(p);
  while (!out.empty() && out.back() == '\n') out.pop_back();
  if (st != 0) return host::error(out.empty() ? script + " failed" : out);
  return out;
}

}  // namespace lqdg::sil
