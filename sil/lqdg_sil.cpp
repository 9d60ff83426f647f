// lqdg-sil: the control core flown against the simulated rig (see --help and docs/sil.md).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "lqdg/control/loop_instances.hpp"
#include "lqdg/host/cli.hpp"
#include "lqdg/host/flight_setup.hpp"
#include "lqdg/host/install_paths.hpp"
#include "lqdg/host/text_format.hpp"
#include "sil/metrics.hpp"
#include "sil/outputs.hpp"
#include "sil/scenario.hpp"
#include "sil/simulation.hpp"
#include "sil/sweep.hpp"
#if LQDG_SIL_WITH_LCM
#include "lqdg/host/telemetry_lcm.hpp"
#endif

namespace {

namespace fs = std::filesystem;
using lqdg::ControllerKind;

constexpr const char* kDescription =
    "Flies the lqdg control core (the firmware's DroneCAN node and control loop) against a\n"
    "nonlinear simulation of the 3-DoF rig: rigid body with rotor gyroscopics, rotor lag, an\n"
    "AHRS with noise, latency and float16 messages, four ESCs, all on a simulated CAN bus.\n"
    "With no arguments it flies the default scenario (level hold from a tilt, then a pitch\n"
    "disturbance torque) with LQIR-DG, LQIR and LQR, prints a comparison table and writes\n"
    "CSV files, metrics.json and plots to --out.";

struct Options {
  std::string config;
  std::string scenario;
  std::string controller;
  double duration = 0.0;
  std::vector<std::string> initial, setpoints, disturbances, excitations;
  std::int64_t seed = -1;
  std::int64_t sweep_seed = -1, draw = -1;  // replay draw `draw` of an lqdg-sweep with that seed
  std::string sweep_file;
  bool design_follows_tau = false;  // with --draw: gains designed for the draw's rotor τ
  std::string out = "sil-out";
  bool fast = false, realtime = false, no_plots = false, no_lcm = false, quiet = false;
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
};

lqdg::host::Result<std::vector<ControllerKind>> parse_controllers(const std::string& s) {
  if (s == "all") {
    return std::vector<ControllerKind>{ControllerKind::lqdg, ControllerKind::lqir, ControllerKind::lqr,
                                       ControllerKind::none};
  }
  std::vector<ControllerKind> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const std::size_t comma = s.find(',', pos);
    const std::string name = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    const auto c = lqdg::sil::controller_of(name);
    if (!c) {
      return lqdg::host::error("--controller " + lqdg::host::quoted_prefix(s) +
                               ": expected lqdg, lqir, lqr, none, all or a comma list");
    }
    if (std::find(out.begin(), out.end(), *c) != out.end()) {
      return lqdg::host::error("--controller " + lqdg::host::quoted_prefix(s) + ": names " + name +
                               " twice; name each controller once");
    }
    out.push_back(*c);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

/// The shipped default scenario, found next to the program (share/lqdg/scenarios/).
std::string default_scenario_path() { return lqdg::host::data_path("scenarios/default.toml"); }

/// A progress bar on a terminal for runs that take a while.
class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled && isatty(2) != 0) {}
  void update(const char* what, double fraction) {
    if (!enabled_) return;
    const int width = 30;
    const int done = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\r%-5s [%.*s%*s] %3.0f %%", what, done,
                 "##############################", width - done, "", 100.0 * fraction);
    std::fflush(stderr);
    shown_ = true;
  }
  void clear() {
    if (shown_) std::fprintf(stderr, "\r%60s\r", "");
    shown_ = false;
  }

 private:
  bool enabled_;
  bool shown_ = false;
};

int run(const Options& o) {
  // Configuration and gains.
  const lqdg::host::Result<lqdg::host::FlightSetup> flight = lqdg::host::load_flight_setup(o.config);
  if (!flight) {
    std::cerr << "lqdg-sil: " << flight.message() << "\n";
    return 2;
  }
  const lqdg::host::ConfigFile* cfg = &flight->file;
  lqdg::LoopSetup<double> setup = flight->loop;
  for (const std::string& w : flight->warnings) std::cerr << "lqdg-sil: warning: " << w << "\n";

  // Scenario: the file (default.toml unless --scenario), then the command line on top.
  const std::string sc_path = o.scenario.empty() ? default_scenario_path() : o.scenario;
  lqdg::host::Result<lqdg::sil::Scenario> loaded = lqdg::sil::load_scenario_file(sc_path);
  if (!loaded) {
    std::cerr << "lqdg-sil: " << loaded.message() << "\n";
    return 2;
  }
  lqdg::sil::Scenario sc = *loaded;
  if (!o.controller.empty()) {
    auto controllers = parse_controllers(o.controller);
    if (!controllers) {
      std::cerr << "lqdg-sil: " << controllers.message() << "\n";
      return 2;
    }
    sc.controllers = std::move(*controllers);
  }
  if (o.duration > 0.0) sc.duration_s = o.duration;
  if (o.seed >= 0) sc.seed = static_cast<std::uint64_t>(o.seed);
  if (!o.initial.empty()) {
    if (const auto r = lqdg::sil::parse_initials(o.initial, sc); !r) {
      std::cerr << "lqdg-sil: " << r.message() << "\n";
      return 2;
    }
  }
  if (!o.setpoints.empty()) sc.setpoints.clear();
  for (const std::string& s : o.setpoints) {
    const auto c = lqdg::sil::parse_setpoint(s);
    if (!c) {
      std::cerr << "lqdg-sil: " << c.message() << "\n";
      return 2;
    }
    sc.setpoints.push_back(*c);
  }
  if (!o.disturbances.empty()) sc.disturbances.clear();
  for (const std::string& s : o.disturbances) {
    const auto d = lqdg::sil::parse_disturbance(s);
    if (!d) {
      std::cerr << "lqdg-sil: " << d.message() << "\n";
      return 2;
    }
    sc.disturbances.push_back(*d);
  }
  if (!o.excitations.empty()) sc.excitations.clear();
  for (const std::string& s : o.excitations) {
    const auto e = lqdg::sil::parse_excitation(s);
    if (!e) {
      std::cerr << "lqdg-sil: " << e.message() << "\n";
      return 2;
    }
    sc.excitations.push_back(*e);
  }
  if ((o.draw >= 0) != (o.sweep_seed >= 0)) {
    std::cerr << "lqdg-sil: --draw and --sweep-seed go together (the replay of an lqdg-sweep "
                 "flight)\n";
    return 2;
  }
  if (o.draw >= 0) {
    lqdg::sil::SweepDistributions dist;
    lqdg::sil::SweepSpec spec;
    if (!o.sweep_file.empty()) {
      if (const auto r = lqdg::sil::load_sweep_file(o.sweep_file, dist, spec); !r) {
        std::cerr << "lqdg-sil: " << r.message() << "\n";
        return 2;
      }
    }
    const lqdg::sil::Draw d = lqdg::sil::make_draw(dist, sc, static_cast<std::uint64_t>(o.sweep_seed),
                                                   static_cast<std::uint64_t>(o.draw));
    sc = lqdg::sil::apply_draw(sc, d);
    if (o.design_follows_tau) {  // as lqdg-sweep --design-follows-tau flew it
      lqdg::RigConfig c = cfg->config;
      c.design.rotor_tau_s = d.rotor_tau_s;
      setup = lqdg::sil::design_for_tau(c);
      if (!setup.gains_ok) {
        std::cerr << "lqdg-sil: no valid gains designed for draw " << o.draw
                  << "'s rotor time constant (" << d.rotor_tau_s * 1e3 << " ms): "
                  << setup.reason.c_str() << "\n";
        return 2;
      }
    }
  } else if (!o.sweep_file.empty() || o.design_follows_tau) {
    std::cerr << "lqdg-sil: " << (o.design_follows_tau ? "--design-follows-tau" : "--sweep")
              << " needs --draw and --sweep-seed\n";
    return 2;
  }
  if (const auto v = lqdg::sil::validate_scenario(sc); !v) {
    std::cerr << "lqdg-sil: scenario " << sc_path << ": " << v.message() << "\n";
    return 2;
  }
  if (const lqdg::sil::ScenarioCheck c = lqdg::sil::check_flight(sc, cfg->config); !c.ok()) {
    std::cerr << "lqdg-sil: scenario " << sc_path << " with config " << cfg->path << ": " << c.key
              << ": " << c.reason << "\n";
    return 2;
  }

  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) {
    std::cerr << "lqdg-sil: cannot create " << lqdg::host::quoted_path(o.out) << ": "
              << ec.message() << "\n";
    return 2;
  }

  // Live telemetry.
  lqdg::sil::RunHooks hooks;
  hooks.realtime = o.realtime;
#if LQDG_SIL_WITH_LCM
  std::unique_ptr<lqdg::host::LcmTelemetry> lcm;
  if (!o.no_lcm) {
    auto opened = lqdg::host::LcmTelemetry::open(o.lcm_url, "LQDG_");
    if (opened) {
      lcm = std::move(*opened);
    } else {
      // The flight does not need telemetry: say so and fly without it.
      std::cerr << "lqdg-sil: telemetry off: LCM " << o.lcm_url << ": " << opened.message()
                << " (--lcm-url to choose another, --no-lcm to silence this)\n";
    }
  }
  if (lcm) {
    hooks.telemetry = lcm.get();
    hooks.on_row = [&](const lqdg::sil::Row& r) {
      lqdg::host::SimTruth t{};
      t.t_us = r.t_us;  // the loop clock, as the step's telemetry (not the time since release)
      t.step = r.step;
      for (std::size_t i = 0; i < 3; ++i) {
        t.angle[i] = r.angle[i];
        t.rate[i] = r.rate[i];
        t.disturbance[i] = r.disturbance[i];
      }
      for (std::size_t i = 0; i < 4; ++i) t.rotor_speed[i] = r.omega[i];
      (void)lcm->publish_truth(t);
    };
  }
#endif

  if (!o.quiet) {
    const double period = cfg->config.loop.period_s;
    const std::uint64_t steps = lqdg::sil::flight_steps(sc, period);
    std::string flown;  // said when the duration is not a whole number of loop periods
    if (std::abs(static_cast<double>(steps) * period - sc.duration_s) > 1e-9 * sc.duration_s) {
      flown = " (" + std::to_string(steps) + " loop periods: " +
              lqdg::host::exact_number(static_cast<double>(steps) * period) + " s flown)";
    }
    std::cout << "scenario " << sc.name << ": " << sc.description << "\n"
              << "  " << sc.duration_s << " s" << flown << ", seed " << sc.seed << ", config "
              << cfg->path
              << ", loop " << 1.0 / cfg->config.loop.period_s << " Hz, "
              << (o.realtime ? "real time" : "as fast as possible") << "\n";
  }
  Progress progress(!o.quiet && !o.realtime);
  std::vector<lqdg::sil::RunResult> results;
  int status = 0;
  for (const ControllerKind c : sc.controllers) {
    const char* name = lqdg::to_string(c);
    hooks.progress = [&](double f) { progress.update(name, f); };
#if LQDG_SIL_WITH_LCM
    if (lcm) (void)lcm->begin_flight();  // each controller's flight has its own flight_id
#endif
    results.push_back(lqdg::sil::run_scenario(cfg->config, setup, sc, c, hooks));
    progress.clear();
    const lqdg::sil::RunResult& r = results.back();
    if (!r.ok) {
      std::cerr << "lqdg-sil: " << name << ": " << r.failure << "\n";
      status = 1;
    }
    const std::string csv = (fs::path(o.out) / (std::string(name) + ".csv")).string();
    if (const auto w = lqdg::sil::write_csv(csv, r); !w) {
      std::cerr << "lqdg-sil: " << w.message() << "\n";
      return 2;
    }
  }
#if LQDG_SIL_WITH_LCM
  if (lcm) lcm->stop();
#endif

  const nlohmann::ordered_json metrics = lqdg::sil::metrics_json(sc, results);
  for (const auto& [file, j] :
       {std::pair{"metrics.json", metrics}, std::pair{"run.json", lqdg::sil::run_json(sc, results)}}) {
    const std::string path = (fs::path(o.out) / file).string();
    std::ofstream f(path);
    f << j.dump(2) << "\n";
    if (!f) {
      std::cerr << "lqdg-sil: cannot write " << path << "\n";
      return 2;
    }
  }
  if (!o.quiet) {
    std::cout << lqdg::sil::comparison_table(sc, results, metrics);
    std::cout << "wrote " << o.out << "/{" ;
    for (const auto& r : results) std::cout << lqdg::to_string(r.controller) << ".csv,";
    std::cout << "metrics.json,run.json}\n";
  }
  if (!o.no_plots) {
    const lqdg::host::Result<std::string> plots = lqdg::sil::make_plots(o.out, sc);
    if (plots) {
      if (!o.quiet) std::cout << *plots << "\n";
    } else {
      std::cerr << "lqdg-sil: plots skipped: " << plots.message() << "\n";
    }
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = lqdg::host::cli;
  CLI::App app{kDescription, "lqdg-sil"};
  app.footer("Exit status: 0 if every controller flew; 1 if a flight failed (the loop did not "
             "arm, left ARMED or\nthe rig diverged; the other flights and all outputs are "
             "still written); 2 for bad input\n(command line, configuration, scenario: the "
             "message names the flag or the key) or an output\nthat cannot be written.");
  Options o;
  app.add_option("--config", o.config,
                 std::string("rig configuration (TOML); default ") + lqdg::host::default_config_path());
  app.add_option("--scenario", o.scenario,
                 "scenario file (TOML); default " + default_scenario_path() +
                     "; others in that directory");
  app.add_option("--controller", o.controller,
                 "lqdg|lqir|lqr|none|all or a comma list (default: the scenario's)");
  app.add_option("--duration", o.duration,
                 "seconds of flight after the release, per controller (default: the "
                 "scenario's); the pre-release hold comes on top (arming 0.3 s in, then "
                 "failsafe.arming_ramp_s of spin-up: 2.3 s with the shipped config), so the "
                 "default run of 3 x 10 s simulates 3 x 12.3 = 36.9 s; at most 1,000,000 loop "
                 "periods")
      ->check(cli::number(0.0, 86400.0, "s", cli::Ends::open_low));
  app.add_option("--initial", o.initial,
                 "initial attitude AXIS:DEG, e.g. roll:10 (repeatable, each axis once; |roll|, "
                 "|pitch| <= 60, |yaw| <= 180; the others 0). The file's initial.rate_dps stay");
  app.add_option("--setpoint", o.setpoints,
                 "setpoint AXIS:DEG@T, e.g. pitch:5@3 (repeatable); DEG within the config's "
                 "control.angle_limit_deg, T in [0, duration)");
  app.add_option("--disturbance", o.disturbances,
                 "disturbance AXIS:KIND:VALUE@T[:DURATION] with KIND step|impulse|sine|random "
                 "(N m; N m s for impulse, whose DURATION is its width), e.g. pitch:step:0.05@2 "
                 "(repeatable); |VALUE| <= 10, T in [0, duration), at most 8 of each KIND");
  app.add_option("--excitation", o.excitations,
                 "identification excitation added to one axis' setpoint (replaces the file's): "
                 "AXIS:chirp:AMP_DEG:F0-F1@T[:DURATION] (logarithmic sweep F0..F1 Hz) or "
                 "AXIS:prbs:AMP_DEG:BIT_S@T[:DURATION] (random +-AMP, bit time BIT_S), e.g. "
                 "roll:chirp:2:0.1-1.5@1:30; AMP in (0, 10] deg, one per axis, it must end by "
                 "the end of the flight and stay within the slew and angle limits of the config "
                 "(docs/identification.md)");
  app.add_option("--seed", o.seed, "random seed (sensor noise, random disturbances)")
      ->check(cli::integer(0, std::numeric_limits<std::int64_t>::max()));
  app.add_option("--sweep-seed", o.sweep_seed,
                 "with --draw: replay draw --draw of an lqdg-sweep run with this --seed (its rig, "
                 "sensor, disturbances and noise seed; applied after the options above)")
      ->check(cli::integer(0, std::numeric_limits<std::int64_t>::max()));
  app.add_option("--draw", o.draw, "the draw index to replay (lqdg-sweep's worst flights list it)")
      ->check(cli::integer(0, std::numeric_limits<std::int64_t>::max()));
  app.add_option("--sweep", o.sweep_file, "the lqdg-sweep --sweep file of that run, if it had one");
  app.add_flag("--design-follows-tau", o.design_follows_tau,
               "with --draw: the gains designed for the draw's rotor time constant, as "
               "lqdg-sweep --design-follows-tau flies it");
  app.add_option("--out", o.out, "output directory (default sil-out)");
  auto* fast = app.add_flag("--fast", o.fast, "as fast as the machine goes (the default)");
  app.add_flag("--realtime", o.realtime, "pace to the wall clock (to watch in lcm-spy)")
      ->excludes(fast);
  app.add_flag("--no-plots", o.no_plots, "do not make the PNG plots");
#if LQDG_SIL_WITH_LCM
  app.add_option("--lcm-url", o.lcm_url, "LCM URL for the telemetry (default " + o.lcm_url + ")");
  app.add_flag("--no-lcm", o.no_lcm, "publish no telemetry");
#endif
  app.add_flag("-q,--quiet", o.quiet, "print only errors");
  if (const auto rc = cli::parse(app, argc, argv)) return *rc;
  return run(o);
}
