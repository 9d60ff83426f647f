// The report of `lqdg-design rig` (lqdg/host/design_report.hpp).
#include "lqdg/host/design_report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>

#include "lqdg/control/loop_instances.hpp"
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
  appendf(out, "%spoles A-BK:     %s\n", kIndent, poles_text(sol.controller_eigenvalues(), dt).c_str());
  if (game) {
    appendf(out, "%spoles A-BK+EKd: %s\n", kIndent,
            poles_text(sol.closed_loop_eigenvalues(), dt).c_str());
    appendf(out, "%ssaddle margin lambda_min(Rd - E'PE) = %.6g\n", kIndent, sol.saddle_margin);
  }
  appendf(out, "%sresidual %.3g, %d iterations\n", kIndent, sol.residual, sol.iterations);
}

Json hinf_json(const HinfNorm& h) {
  Json j = Json::object();
  j["stable"] = h.stable;
  j["norm"] = number_or_null(h.stable ? h.value : std::nan(""));
  j["upper"] = number_or_null(h.stable ? h.upper : std::nan(""));
  j["peak_hz"] = number_or_null(h.stable ? h.freq_hz : std::nan(""));
  j["peak_rad_per_sample"] = number_or_null(h.stable ? h.theta : std::nan(""));
  j["spectral_radius"] = h.spectral_radius;
  return j;
}

/// A number, or null for ±inf/NaN with the reason beside it in "<key>_note".
void finite_or_note(Json& j, const char* key, double v, const char* inf_note) {
  j[key] = number_or_null(v);
  if (!std::isfinite(v)) j[std::string(key) + "_note"] = inf_note;
}

Json margins_json(const LoopMargins& m) {
  Json j = Json::object();
  j["closed_loop_stable"] = m.stable;
  finite_or_note(j, "gain_margin_up_db", m.gm_up_db, "no phase crossover: no upper limit");
  j["gain_margin_up_hz"] = m.gm_up_hz;
  finite_or_note(j, "gain_margin_down_db", m.gm_down_db, "no phase crossover: no lower limit");
  j["gain_margin_down_hz"] = m.gm_down_hz;
  finite_or_note(j, "phase_margin_deg", m.pm_deg, "no gain crossover");
  j["phase_margin_hz"] = m.pm_hz;
  finite_or_note(j, "delay_margin_ms", m.delay_margin_ms, "no gain crossover");
  j["disk_margin_alpha"] = m.disk_alpha;
  finite_or_note(j, "disk_gain_margin_db", m.disk_gm_db, "alpha >= 2");
  j["disk_phase_margin_deg"] = m.disk_pm_deg;
  j["disk_margin_hz"] = m.disk_hz;
  return j;
}

Json axis_robustness_json(const AxisRobustness& r) {
  Json j = Json::object();
  j["hinf_d_to_z"] = hinf_json(r.perf);
  j["hinf_d_to_angle_rad_per_nm"] = hinf_json(r.angle);
  j["margins"] = margins_json(r.margins);
  return j;
}

Json loop_model_json(const AxisLoopModel& m) {
  Json j = Json::object();
  j["inertia"] = m.inertia;
  j["rotor_tau_s"] = m.tau;
  j["delay_s"] = m.delay;
  j["dt"] = m.dt;
  return j;
}

std::string db_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s;
  appendf(s, "%+.2f", v);
  return s;
}

/// v with `digits` decimals (general: significant digits, %g).
std::string num_text(double v, int digits, bool general = false) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "-";
  std::string s;
  if (general) {
    appendf(s, "%.*g", digits, v);
  } else {
    appendf(s, "%.*f", digits, v);
  }
  return s;
}

void robustness_rows(std::string& out, const std::array<AxisRobustness, 3>& rows) {
  appendf(out, "    %-5s %-22s %-24s %7s %7s %7s %7s %14s %7s\n", "", "|d->z|inf (peak Hz)",
          "|d->angle|inf rad/Nm (Hz)", "GM+ dB", "GM- dB", "PM deg", "DM ms", "disk a (dB/deg)",
          "");
  for (std::size_t c = 0; c < rows.size(); ++c) {
    const AxisRobustness& r = rows[c];
    std::string perf = r.perf.stable ? num_text(r.perf.value, 6) + " (" +
                                           num_text(r.perf.freq_hz, 3, true) + ")"
                                     : std::string("unstable");
    std::string ang = r.angle.stable ? num_text(r.angle.value, 6, true) + " (" +
                                           num_text(r.angle.freq_hz, 3, true) + ")"
                                     : std::string("unstable");
    const LoopMargins& m = r.margins;
    std::string disk = m.stable ? num_text(m.disk_alpha, 3) + " (" + num_text(m.disk_gm_db, 1) +
                                      "/" + num_text(m.disk_pm_deg, 1) + ")"
                                : std::string("unstable");
    appendf(out, "    %-5s %-22s %-24s %7s %7s %7s %7s %14s\n",
            kControllerNames[c], perf.c_str(), ang.c_str(), db_text(m.gm_up_db).c_str(),
            db_text(m.gm_down_db).c_str(), num_text(m.pm_deg, 1).c_str(),
            num_text(m.delay_margin_ms, 2).c_str(), disk.c_str());
  }
}

}  // namespace

RigRobustness rig_robustness(const RigConfig& cfg) {
  const LoopSetup<double> setup = make_loop_setup<double>(cfg);
  return analyse_rig(cfg, setup);
}

std::string certificate_failures(const RigRobustness& rob) {
  std::string out;
  if (!rob.ok) return "no gains to analyse (the design failed)\n";
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    if (rob.certified[ua]) continue;
    const HinfNorm& h = rob.design[ua][0].perf;
    if (!h.stable)
      appendf(out, "%s: the LQIR-DG loop on its design model is unstable (spectral radius %.6f)\n",
              kAxisNames[ua], h.spectral_radius);
    else
      appendf(out,
              "%s: LQIR-DG certificate violated: ||d -> z||inf = %.9g > sqrt(R_d) = %.9g at %.4g Hz\n",
              kAxisNames[ua], h.value, rob.bound[ua], h.freq_hz);
  }
  return out;
}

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

Json rig_to_json(const RigDesign<double>& d, const RigConfig& cfg, std::string_view config_path,
                 const RigRobustness* rob) {
  Json j = Json::object();
  j["config"] = std::string(config_path);
  j["dt"] = d.dt;
  j["ok"] = d.ok();
  j["model"] = kDesignModelNames[static_cast<std::size_t>(d.model)];
  j["loop_delay_s"] = d.loop_delay_s;
  j["rotor_tau_s"] = cfg.design.rotor_tau_s;
  if (rob != nullptr) j["certified"] = rob->all_certified();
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
    if (d.model == DesignModel::delay_aware) {
      const DelayAxisDesign& da = d.delay[ua];
      Json dj = Json::object();
      dj["lqdg"] = solution_to_json(da.lqdg, true, TimeDomain::discrete);
      dj["lqir"] = solution_to_json(da.lqir, false, TimeDomain::discrete);
      dj["lqr"] = solution_to_json(da.lqr, false, TimeDomain::discrete);
      dj["history_steps"] = da.row.steps;
      dj["torque_row"] = {da.row.a, da.row.b_recent, da.row.b_old};
      dj["rd_min"] = number_or_null(da.rd_min);
      dj["rd_margin"] = number_or_null(rd / da.rd_min - 1.0);
      ax["delay_aware"] = std::move(dj);
    }
    if (rob != nullptr && rob->ok) {
      Json rj = Json::object();
      Json real = Json::object(), design = Json::object();
      for (std::size_t c = 0; c < kAnalysedControllers.size(); ++c) {
        real[kControllerNames[c]] = axis_robustness_json(rob->real[ua][c]);
        design[kControllerNames[c]] = axis_robustness_json(rob->design[ua][c]);
      }
      rj["real_loop"] = loop_model_json(rob->real_model[ua]);
      rj["design_loop"] = loop_model_json(rob->design_model[ua]);
      rj["real"] = std::move(real);
      rj["design"] = std::move(design);
      rj["bound_sqrt_rd"] = rob->bound[ua];
      rj["certified"] = rob->certified[ua];
      ax["robustness"] = std::move(rj);
    }
    axes[kAxisNames[ua]] = std::move(ax);
  }
  j["axes"] = std::move(axes);
  Json flags = Json::array();
  for (const std::string& f : design_flags(d, cfg)) flags.push_back(f);
  j["flags"] = std::move(flags);
  return j;
}

std::string rig_table(const RigDesign<double>& d, const RigConfig& cfg,
                      std::string_view config_path, const RigRobustness* rob) {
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
    if (d.model == DesignModel::delay_aware) {
      const DelayAxisDesign& da = d.delay[ua];
      appendf(out, "  delay-aware design (flown): rotor lag %g ms, loop delay %g ms = %d period(s) "
              "of command history\n",
              1e3 * cfg.design.rotor_tau_s, 1e3 * d.loop_delay_s, da.row.steps);
      if (std::isfinite(da.rd_min))
        appendf(out, "  game R_d = %g; smallest admissible R_d on this model = %.6g; margin %+.1f %%\n",
                rd, da.rd_min, 100.0 * (rd / da.rd_min - 1.0));
      solution_table(out, kControllerNames[0], da.lqdg, true, d.dt,
                     "[rate, angle, int(ref - angle), torque, u(k-1)..]");
      solution_table(out, kControllerNames[1], da.lqir, false, d.dt,
                     "[rate, angle, int(ref - angle), torque, u(k-1)..]");
      solution_table(out, kControllerNames[2], da.lqr, false, d.dt, "[rate, angle, torque, u(k-1)..]");
    }
    if (rob != nullptr && rob->ok) {
      const AxisLoopModel& rm = rob->real_model[ua];
      const AxisLoopModel& dm = rob->design_model[ua];
      appendf(out, "  robustness of the flown gains (H-inf: Bruinsma-Steinbuch on the bilinear map; "
              "margins at the plant input)\n");
      appendf(out, "   on the loop with %g ms rotors and %g ms of delay:\n", 1e3 * rm.tau,
              1e3 * rm.delay);
      robustness_rows(out, rob->real[ua]);
      if (dm.tau != rm.tau || dm.delay != rm.delay) {
        appendf(out, "   on the design model (%s):\n",
                dm.delay > 0.0 ? "delay-aware" : "double integrator: torque at once, no delay");
        robustness_rows(out, rob->design[ua]);
      }
      const HinfNorm& h = rob->design[ua][0].perf;
      appendf(out, "  LQIR-DG certificate ||d->z||inf <= sqrt(R_d) = %.6f on the design model: %s\n",
              rob->bound[ua],
              rob->certified[ua] ? (std::string("holds (") + num_text(h.value, 6) + ")").c_str()
                                 : "VIOLATED");
    }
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
