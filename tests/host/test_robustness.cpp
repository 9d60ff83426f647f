// src/robustness.cpp: the H-infinity norms, margins and the LQIR-DG certificate, against
//  - systems with a known answer (a first-order lag, a discrete integrator loop), and
//  - tests/data/robustness_reference.json: scipy's dense sweep + SLICOT AB13DD for the norms,
//    python-control's stability_margins / disk_margins for the margins, on the shipped
//    configuration and three variants (tools/python/make_robustness_reference.py).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <utility>
#include <nlohmann/json.hpp>

#include "lqdg/config/defaults.hpp"
#include "lqdg/control/loop_instances.hpp"
#include "lqdg/host/config_toml.hpp"
#include "lqdg/host/design_report.hpp"
#include "lqdg/host/robustness.hpp"

namespace lqdg::host {
namespace {

using Json = nlohmann::json;
using Eigen::MatrixXd;
constexpr double kPi = 3.14159265358979323846;

TEST(HinfNorm, FirstOrderLagPeaksAtDc) {
  // G(z) = b / (z - a): |G| is largest at z = 1, b / (1 - a).
  StateSpace g;
  g.A = MatrixXd::Constant(1, 1, 0.9);
  g.B = MatrixXd::Constant(1, 1, 1.0);
  g.C = MatrixXd::Constant(1, 1, 0.5);
  g.D = MatrixXd::Zero(1, 1);
  const HinfNorm h = hinf_norm(g, 0.01);
  ASSERT_TRUE(h.stable);
  EXPECT_NEAR(h.value, 0.5 / 0.1, 1e-9 * 5.0);
  EXPECT_NEAR(h.theta, 0.0, 1e-6);
  EXPECT_LE(h.value, h.upper);
  EXPECT_LE(h.upper, h.value * (1 + 1e-9));
}

TEST(HinfNorm, NegativePoleAndLightlyDampedPair) {
  // A pole at -0.8 peaks at θ = π: 1 / (1 - 0.8).
  StateSpace g;
  g.A = MatrixXd::Constant(1, 1, -0.8);
  g.B = MatrixXd::Constant(1, 1, 1.0);
  g.C = MatrixXd::Constant(1, 1, 1.0);
  g.D = MatrixXd::Zero(1, 1);
  const HinfNorm h = hinf_norm(g, 0.01);
  EXPECT_NEAR(h.value, 5.0, 5e-9);
  EXPECT_NEAR(h.theta, kPi, 1e-6);
  // A resonance r e^{±jφ}: the peak sits near φ and is checked against a brute-force sweep.
  const double r = 0.98, phi = 0.7;
  StateSpace p;
  p.A = MatrixXd(2, 2);
  p.A << 2 * r * std::cos(phi), -r * r, 1, 0;
  p.B = MatrixXd(2, 1);
  p.B << 1, 0;
  p.C = MatrixXd(1, 2);
  p.C << 0.3, -0.1;
  p.D = MatrixXd::Constant(1, 1, 0.05);
  const HinfNorm hp = hinf_norm(p, 0.002);
  double brute = 0.0;
  for (int i = 0; i <= 400000; ++i) brute = std::max(brute, sigma_max(p, kPi * i / 400000.0));
  EXPECT_GE(hp.value, brute * (1 - 1e-12));
  EXPECT_LE(hp.value, brute * (1 + 1e-6));
  EXPECT_NEAR(hp.theta, phi, 0.05);
}

TEST(HinfNorm, UnstableIsInfinite) {
  StateSpace g;
  g.A = MatrixXd::Constant(1, 1, 1.01);
  g.B = g.C = MatrixXd::Constant(1, 1, 1.0);
  g.D = MatrixXd::Zero(1, 1);
  EXPECT_FALSE(hinf_norm(g, 0.01).stable);
}

TEST(LoopMargins, DiscreteIntegratorHasKnownMargins) {
  // L(z) = k dt / (z - 1): |L| = k dt / (2 sin(θ/2)), arg L = -(π + θ)/2. The gain crossover
  // θc = 2 asin(k dt / 2) gives PM = 90° - θc/2; at θ = π, L = -k dt / 2: GM = 2 / (k dt).
  const double k = 40.0, dt = 0.002;
  StateSpace l;
  l.A = MatrixXd::Constant(1, 1, 1.0);
  l.B = MatrixXd::Constant(1, 1, 1.0);
  l.C = MatrixXd::Constant(1, 1, k * dt);
  l.D = MatrixXd::Zero(1, 1);
  const LoopMargins m = loop_margins(l, dt);
  ASSERT_TRUE(m.stable);
  const double thc = 2 * std::asin(k * dt / 2);
  EXPECT_NEAR(m.pm_deg, 90.0 - thc / 2 * 180 / kPi, 1e-6);
  EXPECT_NEAR(m.pm_hz, thc / (2 * kPi * dt), 1e-6 * thc / (2 * kPi * dt));
  EXPECT_NEAR(m.gm_up_db, 20 * std::log10(2 / (k * dt)), 1e-6);
  EXPECT_TRUE(std::isinf(m.gm_down_db));
  EXPECT_NEAR(m.delay_margin_ms, 1e3 * (90.0 - thc / 2 * 180 / kPi) * kPi / 180 / (thc / dt), 1e-6);
  // Disk margin: α = 2 / max |(1 - L)/(1 + L)|, by brute force here.
  double worst = 0.0;
  for (int i = 1; i <= 200000; ++i) {
    const double th = kPi * i / 200000.0;
    const std::complex<double> L = k * dt / (std::polar(1.0, th) - 1.0);
    worst = std::max(worst, std::abs((1.0 - L) / (1.0 + L)));
  }
  EXPECT_NEAR(m.disk_alpha, 2.0 / worst, 1e-6);
  EXPECT_NEAR(m.disk_pm_deg, 2 * std::atan(m.disk_alpha / 2) * 180 / kPi, 1e-9);
}

// --------------------------------------------------------------------------------------------
// The rig against the independent reference

const Json& reference() {
  static const Json j = [] {
    std::ifstream f(std::string(LQDG_TEST_DATA_DIR) + "/robustness_reference.json");
    EXPECT_TRUE(f.good()) << "tests/data/robustness_reference.json missing";
    return Json::parse(f);
  }();
  return j;
}

RigConfig case_config(const Json& c) {
  const std::string path = std::string(LQDG_SOURCE_DIR) + "/" + c.at("config").get<std::string>();
  const Result<RigConfig> loaded = load_config_file(path);
  EXPECT_TRUE(loaded) << path;
  RigConfig cfg = loaded ? *loaded : default_rig_config();
  for (const auto& [k, v] : c.at("overrides").items()) {
    if (k == "rd") {
      for (auto& g : cfg.design.game) g.rd = v.get<double>();
    } else if (k == "model") {
      cfg.design.model = v.get<std::string>() == "delay_aware" ? DesignModel::delay_aware
                                                              : DesignModel::double_integrator;
    } else if (k == "rotor_tau_s") {
      cfg.design.rotor_tau_s = v.get<double>();
    } else if (k == "sensor_latency_s") {
      cfg.design.sensor_latency_s = v.get<double>();
    } else {
      ADD_FAILURE() << "unknown override " << k;
    }
  }
  return cfg;
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

TEST(RigRobustness, MatchesScipyAndPythonControl) {
  double worst_norm = 0.0, worst_margin = 0.0;
  for (const Json& c : reference().at("cases")) {
    const std::string name = c.at("name").get<std::string>();
    SCOPED_TRACE(name);
    const RigConfig cfg = case_config(c);
    const LoopSetup<double> setup = make_loop_setup<double>(cfg);
    ASSERT_TRUE(setup.gains_ok) << setup.reason.c_str();
    const RigRobustness rob = analyse_rig(cfg, setup);
    ASSERT_TRUE(rob.ok);
    for (int a = 0; a < kAxisCount; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      SCOPED_TRACE(kAxisNames[ua]);
      const Json& ax = c.at("axes").at(kAxisNames[ua]);
      EXPECT_EQ(setup.gains[ua].history, ax.at("history").get<int>());
      for (std::size_t ci = 0; ci < kAnalysedControllers.size(); ++ci) {
        const char* kname = to_string(kAnalysedControllers[ci]);
        SCOPED_TRACE(kname);
        const auto& K = kAnalysedControllers[ci] == ControllerKind::lqdg
                            ? setup.gains[ua].lqdg
                            : (kAnalysedControllers[ci] == ControllerKind::lqir ? setup.gains[ua].lqir
                                                                               : setup.gains[ua].lqr);
        const Json& kg = ax.at("gains").at(kname);
        for (std::size_t j = 0; j < kg.size(); ++j)
          EXPECT_NEAR(K[j], kg.at(j).get<double>(), 1e-7 * std::max(1.0, std::abs(kg.at(j).get<double>())))
              << "gain " << j;
        for (const char* loop : {"real", "design"}) {
          SCOPED_TRACE(loop);
          const AxisRobustness& r = std::string(loop) == "real" ? rob.real[ua][ci] : rob.design[ua][ci];
          const Json& want = ax.at(loop).at(kname);
          const bool stable = want.at("spectral_radius").get<double>() < 1.0;
          EXPECT_EQ(r.perf.stable, stable);
          if (!stable) continue;
          const Json& hz = want.at("hinf_d_to_z");
          const Json& ha = want.at("hinf_d_to_angle");
          EXPECT_LT(rel(r.perf.value, hz.at("norm").get<double>()), 1e-6);
          EXPECT_LT(rel(r.angle.value, ha.at("norm").get<double>()), 1e-6);
          worst_norm = std::max({worst_norm, rel(r.perf.value, hz.at("norm").get<double>()),
                                 rel(r.angle.value, ha.at("norm").get<double>())});
          // The peak frequency: the reference's to 1e-3, or, where the peak is flat, inside the
          // band in which the reference's sigma_max stays within 1e-6 of the norm.
          for (const auto& [got, h] : {std::pair{r.perf.freq_hz, &hz}, std::pair{r.angle.freq_hz, &ha}}) {
            const double want_hz = h->at("peak_hz").get<double>();
            const double lo = h->at("peak_band_hz").at(0).get<double>();
            const double hi = h->at("peak_band_hz").at(1).get<double>();
            EXPECT_TRUE(rel(got, want_hz) < 1e-3 || (got >= lo * (1 - 1e-3) && got <= hi * (1 + 1e-3)))
                << got << " Hz vs " << want_hz << " Hz, flat band [" << lo << ", " << hi << "]";
          }
          const Json& m = want.at("margins");
          const auto near = [&](double got, const char* key, double tol) {
            if (m.at(key).is_null()) {
              EXPECT_TRUE(std::isinf(got)) << key << " = " << got;
              return;
            }
            const double w = m.at(key).get<double>();
            EXPECT_NEAR(got, w, tol * std::max(1.0, std::abs(w))) << key;
            worst_margin = std::max(worst_margin, std::abs(got - w) / std::max(1.0, std::abs(w)));
          };
          near(r.margins.gm_up_db, "gain_margin_up_db", 1e-4);
          near(r.margins.gm_down_db, "gain_margin_down_db", 1e-4);
          near(r.margins.pm_deg, "phase_margin_deg", 1e-4);
          near(r.margins.delay_margin_ms, "delay_margin_ms", 1e-4);
          near(r.margins.disk_alpha, "disk_margin_alpha", 1e-4);
        }
      }
    }
  }
  RecordProperty("worst_norm_rel_error_e12", static_cast<int>(worst_norm * 1e12));
  std::printf("worst relative error: norms %.3g, margins %.3g\n", worst_norm, worst_margin);
}

TEST(RigRobustness, ShippedConfigurationIsCertifiedAndTheDoubleIntegratorIsNotOnTheRealLoop) {
  const RigConfig cfg = default_rig_config();
  const RigRobustness rob = rig_robustness(cfg);
  ASSERT_TRUE(rob.ok);
  EXPECT_TRUE(rob.all_certified()) << certificate_failures(rob);
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    EXPECT_LE(rob.design[ua][0].perf.upper, std::sqrt(cfg.design.game[ua].rd));
    EXPECT_TRUE(rob.real[ua][0].margins.stable);
  }
  // The old gains (double integrator, R_d = 8): certified on their model only; with 40 ms rotors
  // and 10 ms of delay the LQIR-DG loop is unstable (the linear analysis).
  RigConfig di = cfg;
  di.design.model = DesignModel::double_integrator;
  for (auto& g : di.design.game) g.rd = 8.0;
  const LoopSetup<double> s = make_loop_setup<double>(di);
  const RigRobustness ok = analyse_rig(di, s);
  EXPECT_TRUE(ok.all_certified());
  const RigRobustness slow = analyse_rig(di, s, 0.040, 0.008);
  EXPECT_FALSE(slow.real[0][0].margins.stable);
  EXPECT_FALSE(slow.real[0][0].perf.stable);
  // ... where the delay-aware gains still fly.
  const RigRobustness da = analyse_rig(cfg, make_loop_setup<double>(cfg), 0.040, 0.008);
  for (int a = 0; a < kAxisCount; ++a) EXPECT_TRUE(da.real[static_cast<std::size_t>(a)][0].margins.stable);
}

TEST(RigRobustness, AViolatedCertificateIsReported) {
  // Gains designed for R_d = 16 but judged against R_d = 4.5 (below what the model admits).
  RigConfig cfg = default_rig_config();
  const LoopSetup<double> s = make_loop_setup<double>(cfg);
  for (auto& g : cfg.design.game) g.rd = 4.5;
  const RigRobustness rob = analyse_rig(cfg, s);
  EXPECT_FALSE(rob.all_certified());
  EXPECT_NE(certificate_failures(rob).find("certificate violated"), std::string::npos);
}

}  // namespace
}  // namespace lqdg::host
