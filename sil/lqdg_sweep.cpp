// lqdg-sweep: Monte Carlo sweeps of the SIL over drawn rig parameters (see --help and
// docs/robustness.md). A thin main over sil/sweep.hpp.
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "lqdg/control/loop_instances.hpp"
#include "lqdg/host/cli.hpp"
#include "lqdg/host/flight_setup.hpp"
#include "lqdg/host/install_paths.hpp"
#include "lqdg/host/text_file.hpp"
#include "lqdg/host/text_format.hpp"
#include "sil/scenario.hpp"
#include "sil/sweep.hpp"

namespace {

namespace fs = std::filesystem;
using lqdg::ControllerKind;
using Json = nlohmann::ordered_json;

constexpr const char* kDescription =
    "Monte Carlo sweep of the SIL: N flights per controller of a scenario, each on a rig whose\n"
    "inertias, rotor time constant, thrust and drag coefficients, ESC full scale, AHRS latency,\n"
    "sensor noise, centre-of-gravity offset (a pendulum torque) and rotor reaction torque, and\n"
    "the scenario's disturbances, are drawn around the configuration the gains were designed\n"
    "for; each flight judged against a spec. Writes sweep.json (deterministic: the same seed\n"
    "gives the same bytes for any --threads and any --shard split), run.json (wall time,\n"
    "threads), and box plots and CDFs as PNG.";

constexpr const char* kFooter = R"(Distributions (uniform; override any in a --sweep TOML file, [distributions]):
  inertia ±30 % per axis, rotor time constant 10..80 ms, thrust and drag coefficients ±15 %,
  ESC full scale ±10 %, AHRS latency 0..10 ms, sensor noise x0.5..3, CG 0..5 mm below the
  gimbal centre, rotor reaction torque on with probability 0.5, each disturbance's value ±50 %
  and start ±0.5 s.
Spec (flags, or [spec] in the --sweep file): every setpoint step (the release from the
  initial attitude included) settles within --settle-s with under --overshoot-pct; for the
  integrating controllers |steady-state error| < --sse-mrad on every axis; the loop armed,
  never left ARMED, never diverged; optionally peak deviation < --peak-mrad.
Replay a flight: lqdg-sil --scenario SAME --sweep-seed SEED --draw INDEX --controller C
  [--sweep FILE] (the worst flights list the command).
Beyond one machine: --shard i/N runs draws [i*D/N, (i+1)*D/N); merge the shards'
  sweep.json with `lqdg-sweep merge --out DIR a/sweep.json b/sweep.json ...`: the result is
  byte-identical to the single run (docs/robustness.md shows GNU parallel and Slurm).
Exit status: 0 done (whatever the success rate), 2 bad input (options, files, shards that do
  not belong together), 3 output could not be written.)";

struct Options {
  std::string config, scenario, sweep_file, out = "sweep-out", controller, shard;
  std::uint64_t draws = 1000, seed = 1;
  unsigned threads = 0;
  int worst = 5;
  // Unset (NaN: the config's spec applies). NAN is a float, which -Wdouble-promotion refuses.
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();
  double settle_s = kUnset, overshoot_pct = kUnset, sse_mrad = kUnset, peak_mrad = kUnset;
  bool no_plots = false, quiet = false;
  bool design_follows_tau = false;  // each draw flies gains designed for its rotor τ
  std::vector<std::string> merge_inputs;
};

bool parse_shard(const std::string& s, std::uint64_t& i, std::uint64_t& n) {
  const std::size_t slash = s.find('/');
  if (slash == std::string::npos) return false;
  try {
    std::size_t a = 0, b = 0;
    const std::string si = s.substr(0, slash), sn = s.substr(slash + 1);
    if (si.empty() || sn.empty() || si[0] == '-' || sn[0] == '-') return false;
    i = std::stoull(si, &a);
    n = std::stoull(sn, &b);
    return a == si.size() && b == sn.size() && n >= 1 && n <= 100000 && i < n;
  } catch (...) {
    return false;
  }
}

int write_outputs(const Options& o, const lqdg::sil::SweepResult& r, const Json& run_info) {
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) {
    std::cerr << "lqdg-sweep: cannot create " << o.out << ": " << ec.message() << "\n";
    return 3;
  }
  const Json report = lqdg::sil::sweep_json(r);
  for (const auto& [file, j] : {std::pair{"sweep.json", report}, std::pair{"run.json", run_info}}) {
    const std::string path = (fs::path(o.out) / file).string();
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << j.dump(1) << "\n";
    if (!f) {
      std::cerr << "lqdg-sweep: cannot write " << path << "\n";
      return 3;
    }
  }
  if (!o.quiet) {
    std::printf("%-6s %8s %8s   %-19s  %s\n", "ctrl", "flights", "passed", "success (95 % CI)",
                "most missed");
    for (const auto& [name, s] : report.at("summary").items()) {
      std::string worst_reason = "-";
      std::uint64_t worst_count = 0;
      for (const auto& [why, c] : s.at("missed").items()) {
        if (c.get<std::uint64_t>() > worst_count) {
          worst_count = c.get<std::uint64_t>();
          worst_reason = why + " (" + std::to_string(worst_count) + ")";
        }
      }
      std::printf("%-6s %8llu %8llu   %5.1f %% (%4.1f-%5.1f)  %s\n", name.c_str(),
                  static_cast<unsigned long long>(s.at("flights").get<std::uint64_t>()),
                  static_cast<unsigned long long>(s.at("passed").get<std::uint64_t>()),
                  100.0 * s.at("success_rate").get<double>(), 100.0 * s.at("ci95")[0].get<double>(),
                  100.0 * s.at("ci95")[1].get<double>(), worst_reason.c_str());
    }
    std::printf("wrote %s/sweep.json, %s/run.json\n", o.out.c_str(), o.out.c_str());
  }
  if (!o.no_plots) {
    const std::string script = lqdg::host::data_path("plot_sweep.py");
    const char* python = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
    std::string quoted = "'";
    for (const char c : o.out) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    quoted += "'";
    const std::string cmd = std::string(python) + " '" + script + "' " + quoted + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    std::string text;
    if (p != nullptr) {
      char buf[256];
      while (std::fgets(buf, sizeof buf, p) != nullptr) text += buf;
      const int st = pclose(p);
      if (st != 0) std::cerr << "lqdg-sweep: plots skipped: " << text;
      else if (!o.quiet) std::cout << text;
    }
  }
  return 0;
}

int run_merge(const Options& o) {
  std::vector<lqdg::sil::SweepResult> shards;
  for (const std::string& path : o.merge_inputs) {
    const lqdg::host::Result<std::string> text =
        lqdg::host::read_text_file(path, "shard report", std::size_t{1} << 30);
    if (!text) {
      std::cerr << "lqdg-sweep merge: " << text.message() << "\n";
      return 2;
    }
    const Json j = Json::parse(*text, nullptr, false);
    if (j.is_discarded()) {
      std::cerr << "lqdg-sweep merge: " << path << ": not JSON\n";
      return 2;
    }
    auto r = lqdg::sil::sweep_from_json(j);
    if (!r) {
      std::cerr << "lqdg-sweep merge: " << path << ": " << r.message() << "\n";
      return 2;
    }
    shards.push_back(std::move(*r));
  }
  const auto merged = lqdg::sil::merge_shards(shards);
  if (!merged) {
    std::cerr << "lqdg-sweep merge: " << merged.message() << "\n";
    return 2;
  }
  Json info;
  info["merged_from"] = o.merge_inputs;
  return write_outputs(o, *merged, info);
}

int run_sweep(const Options& o) {
  std::uint64_t shard = 0, shards = 1;
  if (!o.shard.empty() && !parse_shard(o.shard, shard, shards)) {
    std::cerr << "lqdg-sweep: --shard " << lqdg::host::quoted_prefix(o.shard)
              << ": expected i/N with 0 <= i < N <= 100000, e.g. 0/4\n";
    return 2;
  }
  const lqdg::host::Result<lqdg::host::FlightSetup> flight = lqdg::host::load_flight_setup(o.config);
  if (!flight) {
    std::cerr << "lqdg-sweep: " << flight.message() << "\n";
    return 2;
  }
  const std::string sc_path =
      o.scenario.empty() ? lqdg::host::data_path("scenarios/default.toml") : o.scenario;
  auto loaded = lqdg::sil::load_scenario_file(sc_path);
  if (!loaded) {
    std::cerr << "lqdg-sweep: " << loaded.message() << "\n";
    return 2;
  }
  lqdg::sil::Scenario sc = *loaded;
  lqdg::sil::SweepDistributions dist;
  lqdg::sil::SweepSpec spec;
  if (!o.sweep_file.empty()) {
    if (const auto r = lqdg::sil::load_sweep_file(o.sweep_file, dist, spec); !r) {
      std::cerr << "lqdg-sweep: " << r.message() << "\n";
      return 2;
    }
  }
  if (std::isfinite(o.settle_s)) spec.settle_s = o.settle_s;
  if (std::isfinite(o.overshoot_pct)) spec.overshoot_pct = o.overshoot_pct;
  if (std::isfinite(o.sse_mrad)) spec.sse_rad = o.sse_mrad * 1e-3;
  if (std::isfinite(o.peak_mrad)) spec.peak_rad = o.peak_mrad * 1e-3;
  lqdg::sil::SweepOptions opt;
  opt.draws = o.draws;
  opt.seed = o.seed;
  opt.threads = o.threads;
  opt.shard = shard;
  opt.shards = shards;
  opt.worst = o.worst;
  opt.design_follows_tau = o.design_follows_tau;
  opt.controllers = sc.controllers;
  if (!o.controller.empty()) {
    opt.controllers.clear();
    std::stringstream ss(o.controller);
    std::string name;
    while (std::getline(ss, name, ',')) {
      const auto k = lqdg::sil::controller_of(name);
      if (!k || *k == ControllerKind::none) {
        std::cerr << "lqdg-sweep: --controller " << lqdg::host::quoted_prefix(o.controller)
                  << ": expected a comma list of lqdg, lqir, lqr\n";
        return 2;
      }
      opt.controllers.push_back(*k);
    }
  }
  // Every draw's scenario must be valid: check the extremes' shape on draw 0.
  const lqdg::sil::Scenario probe = lqdg::sil::apply_draw(sc, lqdg::sil::make_draw(dist, sc, o.seed, 0));
  if (const auto v = lqdg::sil::validate_scenario(probe); !v) {
    std::cerr << "lqdg-sweep: the drawn scenario is not valid: " << v.message() << "\n";
    return 2;
  }
  const bool tty = isatty(2) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  double last_print = -1.0;
  const auto progress = [&](std::uint64_t done, std::uint64_t total) {
    if (o.quiet || total == 0) return;
    const double f = static_cast<double>(done) / static_cast<double>(total);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (tty) {
      const int w = 30, k = static_cast<int>(f * w);
      std::fprintf(stderr, "\rsweep [%.*s%*s] %3.0f %%  %llu/%llu flights  %.0f s", k,
                   "##############################", w - k, "", 100 * f,
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(total), el);
      if (done == total) std::fprintf(stderr, "\n");
    } else if (f >= last_print + 0.1 || done == total) {
      last_print = f;
      std::fprintf(stderr, "lqdg-sweep: %llu of %llu flights (%.0f %%), %.0f s\n",
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(total),
                   100 * f, el);
    }
  };
  const lqdg::sil::SweepResult r =
      lqdg::sil::run_sweep(flight->file.config, flight->loop, sc, dist, spec, opt, progress,
                           lqdg::sil::design_for_tau);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Json info;
  info["config"] = flight->file.path;
  info["scenario"] = sc_path;
  info["threads"] = r.workers;  // the worker threads that flew
  info["wall_seconds"] = wall;
  info["flights"] = r.flights.size();
  info["flights_per_second"] = wall > 0 ? static_cast<double>(r.flights.size()) / wall : 0.0;
  return write_outputs(o, r, info);
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = lqdg::host::cli;
  CLI::App app{kDescription, "lqdg-sweep"};
  app.footer(kFooter);
  Options o;
  app.add_option("--config", o.config,
                 std::string("rig configuration (TOML); default ") + lqdg::host::default_config_path());
  app.add_option("--scenario", o.scenario, "scenario file (TOML); default the shipped default.toml");
  app.add_option("--draws", o.draws, "rigs drawn, each flown by every controller")
      ->check(cli::integer(1, 1000000))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "base seed of the draws (lqdg-sil --sweep-seed replays one)")
      ->check(cli::integer(0, std::numeric_limits<std::int64_t>::max()))
      ->capture_default_str();
  app.add_option("--controller", o.controller, "comma list of lqdg, lqir, lqr (default: the scenario's)");
  app.add_option("--threads", o.threads, "worker threads, 0 = every core")
      ->check(cli::integer(0, 1024))
      ->capture_default_str();
  app.add_option("--shard", o.shard, "run slice i of N (i/N, 0 <= i < N): draws [i*D/N, (i+1)*D/N)");
  app.add_option("--sweep", o.sweep_file, "TOML file with [distributions] and [spec] (docs/robustness.md)");
  // The spec's flags: unset (NaN inside) leaves the --sweep file's or the default spec; a
  // NaN or infinite value given is refused (it would have read as unset: silently ignored).
  app.add_option("--settle-s", o.settle_s, "spec: settling time limit (default 3)")
      ->check(cli::number(0.0, 1e4, "s", cli::Ends::open_low));
  app.add_option("--overshoot-pct", o.overshoot_pct, "spec: overshoot limit (default 10)")
      ->check(cli::number(0.0, 1e4, "%", cli::Ends::open_low));
  app.add_option("--sse-mrad", o.sse_mrad,
                 "spec: |steady-state error| limit for lqdg and lqir (default 1)")
      ->check(cli::number(0.0, 1e4, "mrad", cli::Ends::open_low));
  app.add_option("--peak-mrad", o.peak_mrad, "spec: peak deviation limit (default: not judged)")
      ->check(cli::number(0.0, 1e4, "mrad"));
  app.add_option("--worst", o.worst, "worst flights listed per controller")
      ->check(cli::integer(0, 1000))
      ->capture_default_str();
  app.add_flag("--design-follows-tau", o.design_follows_tau,
               "each draw flies gains designed for its own rotor time constant (design.rotor_tau_s "
               "= the drawn one, as after identifying the rotors; an axis whose game has no saddle "
               "point there gets R_d = 1.25 x its smallest admissible); default: the "
               "configuration's gains for every draw");
  app.add_option("--out", o.out, "output directory (default sweep-out)");
  app.add_flag("--no-plots", o.no_plots, "do not make the PNG plots");
  app.add_flag("-q,--quiet", o.quiet, "print only errors");
  CLI::App* merge = app.add_subcommand("merge", "merge the sweep.json of every shard of one sweep");
  merge->add_option("shards", o.merge_inputs, "the shards' sweep.json files")->required();
  merge->add_option("--out", o.out, "output directory (default sweep-out)");
  merge->add_flag("--no-plots", o.no_plots, "do not make the PNG plots");
  merge->add_flag("-q,--quiet", o.quiet, "print only errors");
  if (const std::optional<int> rc = lqdg::host::cli::parse(app, argc, argv)) return *rc;
  if (merge->parsed()) return run_merge(o);
  return run_sweep(o);
}
