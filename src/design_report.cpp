// The report of `lqdg-design rig` (lqdg/host/design_report.hpp).
#include "lqdg/host/design_report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>

#include "lqdg/design/instances.hpp"  // the solvers, instantiated once
#include "lqdg/host/design_flags.hpp"
#include "lqdg/host/text_format.hpp"

namespace lqdg::host {

using design_json::Json;
using design_json::number_or_null;
using design_json::solution_to_json;

namespace {

constexpr int kControllers = 3;
constexpr std::array<const char*, kControllers> kControllerNames{"lqdg", "lqir", "lqr"};

template <typename Derived>
std::string row_text(const Eigen::MatrixBase<Derived>& m, Eigen::Index i) {
  std::string s = "[";
  for (Eigen::Index j = 0; j < m.cols(); ++j) appendf(s, "%s%.6g", j ? ", " : "", double(m(i, j)));
  return s + "]";
}

/// "|z| = 0.99, 0.98;  s = ln(z)/dt = -5 ± 3i, -10 1/s"
template <typename Derived>
std::string poles_text(const Eigen::MatrixBase<Derived>& z, double dt) {
  std::string mags = "|z| = ", s = "s = ln(z)/dt = ";
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    const std::complex<double> zi = z(i);
    appendf(mags, "%s%.6f", i ? ", " : "", std::abs(zi));
    const std::complex<double> si = std::log(zi) / dt;
    if (std::abs(si.imag()) < 1e-9 * std::max(1.0, std::abs(si.real())))
      appendf(s, "%s%.4g", i ? ", " : "", si.real());
    else
      appendf(s, "%s%.4g%+.4gi", i ? ", " : "", si.real(), si.imag());
  }
  return mags + ";  " + s + " 1/s";
}

template <int N, int M, int D>
void solution_table(std::string& out, const char* name, const RiccatiSolution<double, N, M, D>& sol,
                    bool game, double dt, const char* states) {
  constexpr const char* kIndent = "              ";
  if (!sol.ok()) {
    appendf(out, "  %-5s FAILED  %s: %s\n", name, to_string(sol.status), sol.message.c_str());
    return;
  }
  appendf(out, "  %-5s ok      x = %s; u = -K x%s\n", name, states,
          game ? ", worst-case disturbance d = Kd x" : "");
  for (Eigen::Index i = 0; i < sol.K.rows(); ++i)
    appendf(out, "%sK  = %s\n", kIndent, row_text(sol.K, i).c_str());
  if (game)
    for (Eigen::Index i = 0; i < sol.Kd.rows(); ++i)
      appendf(out, "%sKd = %s\n", kIndent, row_text(sol.Kd, i).c_str());
  appendf(out, "%spoles A-BK:     %s\n", kIndent, poles_text(sol.controller_eigenvalues, dt).c_str());
  if (game) {
    appendf(out, "%spoles A-BK+EKd: %s\n", kIndent,
            poles_text(sol.closed_loop_eigenvalues, dt).c_str());
    appendf(out, "%ssaddle margin lambda_min(Rd - E'PE) = %.6g\n", kIndent, sol.saddle_margin);
  }
  appendf(out, "%sresidual %.3g, %d iterations\n", kIndent, sol.residual, sol.iterations);
}

}  // namespace

int failed_designs(const RigDesign<double>& d) {
  int failed = 0;
  for (std::size_t a = 0; a < static_cast<std::size_t>(kAxisCount); ++a)
    failed += int(!d.lqdg[a].ok()) + int(!d.lqir[a].ok()) + int(!d.lqr[a].ok());
  return failed;
}

double rd_min_of(const RigDesign<double>& d, const RigConfig& cfg, int a) {
  return d.rd_scale_min[static_cast<std::size_t>(a)] *
         cfg.design.game[static_cast<std::size_t>(a)].rd;
}

std::string one_line(std::string_view s) {
  std::string out;
  for (const char c : s) out += (static_cast<unsigned char>(c) < 0x20U || c == 0x7F) ? '?' : c;
  return out;
}

RigDesign<double> design_rig_double(const RigConfig& cfg, bool with_scale_min) {
  return design_rig<double>(cfg, with_scale_min);
}

Json rig_to_json(const RigDesign<double>& d, const RigConfig& cfg, std::string_view config_path) {
  Json j = Json::object();
  j["config"] = std::string(config_path);
  j["dt"] = d.dt;
  j["ok"] = d.ok();
  Json axes = Json::object();
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    Json ax = Json::object();
    ax["lqdg"] = solution_to_json(d.lqdg[ua], true, TimeDomain::discrete);
    ax["lqir"] = solution_to_json(d.lqir[ua], false, TimeDomain::discrete);
    ax["lqr"] = solution_to_json(d.lqr[ua], false, TimeDomain::discrete);
    const double rd = cfg.design.game[ua].rd;
    const double rd_min = rd_min_of(d, cfg, a);
    ax["rd"] = rd;
    ax["rd_min"] = number_or_null(rd_min);
    ax["rd_margin"] = number_or_null(rd / rd_min - 1.0);
    axes[kAxisNames[ua]] = std::move(ax);
  }
  j["axes"] = std::move(axes);
  Json flags = Json::array();
  for (const std::string& f : design_flags(d, cfg)) flags.push_back(f);
  j["flags"] = std::move(flags);
  return j;
}

std::string rig_table(const RigDesign<double>& d, const RigConfig& cfg,
                      std::string_view config_path) {
  std::string out;
  const bool four = cfg.design.augmentation == Augmentation::paper_4state;
  const char* game_states =
      four ? "[rate, angle, int rate, int angle]" : "[rate, angle, int(angle_ref - angle)]";
  appendf(out, "lqdg-design rig: %s\n", one_line(config_path).c_str());
  appendf(out, "loop period dt = %g s (%g Hz), exact ZOH + discrete Riccati; augmentation %s\n",
          d.dt, 1.0 / d.dt, four ? "paper_4state" : "angle_integral");
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const double rd = cfg.design.game[ua].rd;
    const double rd_min = rd_min_of(d, cfg, a);
    appendf(out, "\n%s axis (I = %g kg m^2)\n", kAxisNames[ua],
            cfg.rig.inertia(static_cast<Axis>(a)));
    if (std::isfinite(rd_min))
      appendf(out, "  game R_d = %g; smallest admissible R_d = %.6g (%.6g x R_d); margin %+.1f %%\n",
              rd, rd_min, d.rd_scale_min[ua], 100.0 * (rd / rd_min - 1.0));
    else
      appendf(out, "  game R_d = %g; smallest admissible R_d not computed\n", rd);
    solution_table(out, kControllerNames[0], d.lqdg[ua], true, d.dt, game_states);
    solution_table(out, kControllerNames[1], d.lqir[ua], false, d.dt, game_states);
    solution_table(out, kControllerNames[2], d.lqr[ua], false, d.dt, "[rate, angle]");
  }
  const std::vector<std::string> flags = design_flags(d, cfg);
  if (!flags.empty()) {
    appendf(out, "\nflags (the designs solve, but would fly badly):\n");
    for (const std::string& f : flags) out += "  - " + f + "\n";
  }
  const int failed = failed_designs(d);
  if (failed == 0)
    appendf(out, "\nall %d designs ok\n", kAxisCount * kControllers);
  else
    appendf(out, "\n%d of %d designs FAILED\n", failed, kAxisCount * kControllers);
  return out;
}

}  // namespace lqdg::host
