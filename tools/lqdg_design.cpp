// lqdg-design: the command-line face of the Riccati solvers (issue 2, "lqdg-design").
//
//   lqdg-design solve  < problem.json     P, K, Kd, poles, ... as JSON
//   lqdg-design gamma  < game.json        smallest admissible scale of R_d
//   lqdg-design rig [--config PATH] [--json] [--emit-header FILE] [--no-gamma]
//
// Exit status: 0 on success, 2 on any failure (bad usage, bad input, a design that has no
// solution). Failures of solve/gamma are reported as {"error", "message"} JSON on stdout;
// those of rig on stderr. Nothing is thrown out of main.
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>

#include "lqdg/host/cli.hpp"
#include "lqdg/host/config_toml.hpp"
#include "lqdg/host/design_json.hpp"
#include "lqdg/host/design_report.hpp"
#include "lqdg/host/gains_header.hpp"
#include "lqdg/host/text_file.hpp"
#include "lqdg/host/text_format.hpp"

#ifndef LQDG_VERSION
#define LQDG_VERSION "unknown"
#endif

namespace {

namespace dj = lqdg::host::design_json;
using lqdg::Status;

constexpr int kExitFailure = 2;
constexpr std::size_t kMaxInputBytes = std::size_t{16} << 20U;

constexpr const char* kInputFormat = R"(Input: one JSON object on stdin (or --input FILE)
  {"kind": "lqr" | "game", "time": "discrete" | "continuous",
   "A": [[...], ...], "B": [[...]], "Q": [[...]], "R": [[...]],
   "E": [[...]], "Rd": [[...]],        (games only: required for "game", refused for "lqr")
   "dt": 0.002}                        (optional, only with "time": "continuous")
  Matrices are lists of rows: A n x n, B n x m, E n x d, Q n x n (symmetric PSD),
  R m x m and Rd d x d (symmetric positive definite); n <= 12, m <= 4, d <= 4.
  Discrete: x+ = A x + B u + E d.  Continuous: x' = A x + B u + E d; with a "dt" the model
  is ZOH-discretized over dt and solved in discrete time.
  Cost J = sum/integral of x'Qx + u'Ru - d'Rd d; u = -K x, worst-case d = Kd x.)";

constexpr const char* kSolveOutput = R"(Output (stdout, exit 0):
  {"P": [[...]], "K": [[...]], "Kd": [[...]] (games), "closed_loop_eigenvalues": [[re, im], ...]
   (of A - BK + E Kd), "controller_eigenvalues": [[re, im], ...] (of A - BK),
   "saddle_margin": x (discrete game: lambda_min(Rd - E'PE); continuous: lambda_min(P)
   relative; null for lqr), "residual": x, "iterations": n, "time": domain solved}
  Numbers have 17 significant digits.
On failure (exit 2): {"error": "invalid_input" | "not_stabilizable" | "not_detectable" |
  "no_saddle_point" | "not_converged" | "unstable_closed_loop" | "residual_too_large",
  "message": "what failed and what to change"}
Example:
  echo '{"kind":"lqr","time":"continuous","A":[[0,1],[0,0]],"B":[[0],[1]],
         "Q":[[1,0],[0,1]],"R":[[1]]}' | lqdg-design solve      # K = [1, 1.7320508...])";

constexpr const char* kGammaOutput = R"(Output (stdout, exit 0): {"s_min": x, "solves": n}
  s_min is the smallest scalar s for which the game with s * Rd has a saddle point (found by
  bisection to --rel-tol relative); the smallest admissible disturbance weight is s_min * Rd.
  "solves" counts the Riccati solves it took. Errors as for solve (exit 2).)";

constexpr const char* kRigHelp = R"(Designs the three axes (roll, pitch, yaw) of the configured rig at its loop period
for the three controllers: lqdg (the LQIR-DG game on [rate, angle, int(angle_ref - angle)]),
lqir (LQR on the same model) and lqr (the LQR paper's baseline on [rate, angle]), and
prints per axis and controller: status, K (and Kd for lqdg), closed-loop poles (|z| and
s = ln(z)/dt), the saddle margin and the smallest admissible R_d; with design.model =
"delay_aware" (the default) also the designs on the model with the rotor lag and the loop
delay, which the loop flies.
Then what the flown gains guarantee, per axis and controller, on the loop with the
configuration's rotor lag (design.rotor_tau_s) and delay (one period + design.sensor_latency_s)
and on the design model: the exact H-infinity norm from the disturbance torque to the game's
performance output z = [Q^1/2 x; R^1/2 u] and to the angle (rad/N m) with the peak frequency,
the gain margins up and down (dB), the phase margin (deg), the delay margin (ms) and the
symmetric disk margin at the plant input; and the LQIR-DG certificate ||d->z|| <= sqrt(R_d)
on the design model (docs/robustness.md).
Exit status 2 if the config cannot be loaded, any design failed or a certificate is violated
(everything is still printed; --emit-header then refuses to write the header).)";

/// The problem's text from `path` ("-" = stdin), refused before it is read when it cannot be
/// one (text_file.hpp: a directory, a device, empty, over kMaxInputBytes, ...).
lqdg::host::Result<std::string> read_input(const std::string& path) {
  if (path == "-") return lqdg::host::read_text_stdin("the design problem", kMaxInputBytes);
  return lqdg::host::read_text_file(path, "the design problem", kMaxInputBytes);
}

int print_json(const dj::Json& j, Status status) {
  std::cout << dj::to_text(j) << '\n' << std::flush;
  return status == Status::ok ? 0 : kExitFailure;
}

int run_solve_or_gamma(const std::string& input_path, bool gamma, double rel_tol) {
  const lqdg::host::Result<std::string> text = read_input(input_path);
  if (!text) {
    return print_json(dj::error_to_json(Status::invalid_input, text.message()),
                      Status::invalid_input);
  }
  const lqdg::host::Result<dj::DesignInput> parsed = dj::parse_design_input(*text);
  if (!parsed) {
    return print_json(dj::error_to_json(Status::invalid_input, parsed.message()),
                      Status::invalid_input);
  }
  Status status = Status::ok;
  const dj::Json out =
      gamma ? dj::gamma_to_json(*parsed, rel_tol, status) : dj::solve_to_json(*parsed, status);
  return print_json(out, status);
}

struct RigOptions {
  std::string config;
  bool json = false;
  std::string header;
  bool no_gamma = false;
};

int run_rig(const RigOptions& o) {
  const lqdg::host::Result<lqdg::host::ConfigFile> cfg = lqdg::host::load_config(o.config);
  if (!cfg) {
    std::cerr << "lqdg-design rig: " << cfg.message() << '\n';
    return kExitFailure;
  }
  const std::string& path = cfg->path;
  const lqdg::RigDesign<double> design = lqdg::host::design_rig_double(cfg->config, !o.no_gamma);
  const lqdg::host::RigRobustness rob = lqdg::host::rig_robustness(cfg->config);
  if (o.json)
    std::cout << dj::to_text(lqdg::host::rig_to_json(design, cfg->config, path, &rob)) << '\n';
  else
    std::cout << lqdg::host::rig_table(design, cfg->config, path, &rob);
  std::cout << std::flush;
  int rc = design.ok() ? 0 : kExitFailure;
  if (design.ok() && !rob.all_certified()) {
    std::cerr << "lqdg-design rig: " << lqdg::host::certificate_failures(rob);
    rc = kExitFailure;
  }
  if (!o.header.empty()) {
    const lqdg::host::Result<std::string> text =
        lqdg::host::rig_gains_header(design, cfg->config, path);
    if (!text) {
      std::cerr << "lqdg-design rig: --emit-header " << lqdg::host::quoted_path(o.header) << ": "
                << text.message() << '\n';
      return kExitFailure;
    }
    std::ofstream out(o.header, std::ios::out | std::ios::binary | std::ios::trunc);
    if (out) out << *text;
    if (out) out.close();
    if (!out) {
      std::cerr << "lqdg-design rig: cannot write the header '" << lqdg::host::quoted_path(o.header)
                << "': " << std::strerror(errno) << '\n';
      return kExitFailure;
    }
    std::cerr << "lqdg-design rig: wrote " << o.header << '\n';
  }
  return rc;
}

int run(int argc, char** argv) {
  CLI::App app{"lqdg-design: LQR and LQ-differential-game (LQIR-DG) gain design for the 3-DoF "
               "quadrotor rig.\nThe Riccati solvers check existence (stabilizability, "
               "detectability, saddle point, closed-loop stability, residual) and say what to "
               "change when a design has no solution.",
               "lqdg-design"};
  app.set_version_flag("--version", std::string("lqdg-design ") + LQDG_VERSION);
  app.require_subcommand(1);
  app.footer("Run 'lqdg-design <subcommand> --help' for the input and output formats.\n"
             "Exit status: 0 on success, 2 on any failure.");

  std::string solve_input = "-";
  CLI::App* solve = app.add_subcommand(
      "solve", "Solve one LQR or game Riccati problem (JSON on stdin); print P, K, Kd, poles");
  solve->add_option("-i,--input", solve_input,
                    "Read the problem from FILE instead of stdin ('-'); at most 16 MiB")
      ->type_name("FILE")
      ->capture_default_str();
  solve->footer(std::string(kInputFormat) + "\n" + kSolveOutput);

  std::string gamma_input = "-";
  double rel_tol = 1e-4;
  CLI::App* gamma = app.add_subcommand(
      "gamma", "Smallest admissible scale s of Rd for a game (same JSON input as solve)");
  gamma->add_option("-i,--input", gamma_input,
                    "Read the problem from FILE instead of stdin ('-'); at most 16 MiB")
      ->type_name("FILE")
      ->capture_default_str();
  gamma->add_option("--rel-tol", rel_tol,
                    "Relative tolerance of the bisection on s, a finite number in [1e-12, 0.5] "
                    "(checked like the input: a value outside, NaN or inf is an invalid_input "
                    "error)")
      ->type_name("FLOAT:[1e-12, 0.5]")
      ->capture_default_str();
  gamma->footer(std::string(kInputFormat) + "\n" + kGammaOutput);

  RigOptions rig_opt;
  CLI::App* rig = app.add_subcommand(
      "rig", "Design all three axes of the configured rig (lqdg, lqir, lqr) and print a table");
  rig->add_option("--config", rig_opt.config,
                  std::string("Rig configuration (TOML); default ") + lqdg::host::default_config_path())
      ->type_name("PATH");
  rig->add_flag("--json", rig_opt.json, "Print one JSON object instead of the table");
  rig->add_option("--emit-header", rig_opt.header,
                  "Write a C++ header of constexpr gains (namespace lqdg::generated) to FILE; "
                  "refused if any design failed")
      ->type_name("FILE");
  rig->add_flag("--no-gamma", rig_opt.no_gamma,
                "Skip the search for the smallest admissible R_d (about 20 solves per axis)");
  rig->footer(kRigHelp);

  if (const auto rc = lqdg::host::cli::parse(app, argc, argv)) return *rc;
  if (solve->parsed()) return run_solve_or_gamma(solve_input, false, rel_tol);
  if (gamma->parsed()) return run_solve_or_gamma(gamma_input, true, rel_tol);
  return run_rig(rig_opt);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cout << "{\"error\": \"internal_error\", \"message\": \"unexpected exception\"}\n";
    std::cerr << "lqdg-design: internal error: " << e.what() << '\n';
  } catch (...) {
    std::cout << "{\"error\": \"internal_error\", \"message\": \"unexpected exception\"}\n";
    std::cerr << "lqdg-design: internal error\n";
  }
  return kExitFailure;
}
