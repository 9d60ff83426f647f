// Closed loop against the discretized linear design model, with the shipped tuning:
//  - gains and controller-only responses against an independent scipy/numpy implementation
//    (tests/data/loop_reference.json, made by tools/python/make_loop_reference.py);
//  - the targets through the whole loop (mixer, ESC quantization): a 10 deg step on
//    each axis settles within 3 s (2 % band) with under 10 % overshoot;
//  - the integral action removes the steady-state error under a constant disturbance torque,
//    which the LQR baseline cannot, and the game (LQIR-DG) deviates least.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "lqdg/config/defaults.hpp"
#include "lqdg/control/loop_instances.hpp"
#include "support/linear_rig.hpp"

namespace lqdg {
namespace {

using Json = nlohmann::json;
constexpr double kDeg = kPi / 180.0;
constexpr std::array<ControllerKind, 3> kKinds{ControllerKind::lqdg, ControllerKind::lqir,
                                               ControllerKind::lqr};

const Json& reference() {
  static const Json j = [] {
    std::ifstream f(std::string(LQDG_TEST_DATA_DIR) + "/loop_reference.json");
    EXPECT_TRUE(f.good()) << "tests/data/loop_reference.json missing";
    return Json::parse(f);
  }();
  return j;
}

/// The configuration tests/data/loop_reference.json was made for: the shipped weights designed
/// on the double integrator with R_d = 8 (make_loop_reference.py applies the same overrides).
RigConfig di_config() {
  RigConfig c = default_rig_config();
  c.design.model = DesignModel::double_integrator;
  for (auto& g : c.design.game) g.rd = 8.0;
  return c;
}

const LoopSetup<double>& setup() {
  static const LoopSetup<double> s = make_loop_setup<double>(di_config());
  return s;
}

TEST(LoopReference, MadeFromTheShippedConfiguration) {
  // The JSON was generated from config/rig.toml; the constexpr default must still be it.
  EXPECT_EQ(reference().at("dt").get<double>(), default_rig_config().loop.period_s);
  EXPECT_EQ(reference().at("config"), "config/rig.toml");
  ASSERT_TRUE(setup().gains_ok) << setup().reason.c_str();
}

TEST(LoopReference, GainsAndIntegratorRowMatchScipy) {
  for (int a = 0; a < 3; ++a) {
    const auto i = static_cast<std::size_t>(a);
    SCOPED_TRACE(kAxisNames[i]);
    const Json& r = reference().at("axes").at(kAxisNames[i]);
    const AxisGains<double>& g = setup().gains[i];
    for (int j = 0; j < 3; ++j) {
      const double want_g = r.at("gains").at("lqdg").at(j).get<double>();
      const double want_l = r.at("gains").at("lqir").at(j).get<double>();
      EXPECT_NEAR(g.lqdg[static_cast<std::size_t>(j)], want_g, 1e-8 * std::abs(want_g));
      EXPECT_NEAR(g.lqir[static_cast<std::size_t>(j)], want_l, 1e-8 * std::abs(want_l));
    }
    for (int j = 0; j < 2; ++j) {
      const double want = r.at("gains").at("lqr").at(j).get<double>();
      EXPECT_NEAR(g.lqr[static_cast<std::size_t>(j)], want, 1e-8 * std::abs(want));
    }
    const Json& row = r.at("integrator_row");
    EXPECT_NEAR(g.i_rate, row.at(0).get<double>(), 1e-18);
    EXPECT_NEAR(g.i_angle, row.at(1).get<double>(), 1e-15);
  }
}

/// The controller alone against the exact ZOH double integrator, torque = demand (the
/// reference script's simulation, step for step).
struct AxisRun {
  std::vector<double> angle, torque, integrator;
};

AxisRun run_axis(int a, ControllerKind k, double duration_s, double step_at_s, double step_rad,
                 double dist_at_s, double dist_nm) {
  const auto i = static_cast<std::size_t>(a);
  const auto& s = setup();
  AxisController<double> c(s.gains[i], s.limits[i], s.dt, s.bumpless_tau_s, k);
  c.reset(0.0, k);
  const double inertia = default_rig_config().rig.inertia(static_cast<Axis>(a));
  const double dt = s.dt;
  double angle = 0, rate = 0;
  AxisRun out;
  const int n = static_cast<int>(std::lround(duration_s / dt));
  for (int kstep = 0; kstep < n; ++kstep) {
    const double t = kstep * dt;
    const double sp = t >= step_at_s - 1e-12 ? step_rad : 0.0;
    const double u = c.update(k, sp, angle, rate);
    c.integrate(false, false);
    const double d = t >= dist_at_s - 1e-12 ? dist_nm : 0.0;
    angle += rate * dt + (u + d) / (2 * inertia) * dt * dt;
    rate += (u + d) / inertia * dt;
    out.angle.push_back(angle);
    out.torque.push_back(u);
    out.integrator.push_back(c.integrator());
  }
  return out;
}

TEST(LoopReference, StepAndDisturbanceResponsesMatchTheReferenceSimulation) {
  const Json& ref = reference();
  const double step = ref.at("step_deg").get<double>() * kDeg;
  const int every = ref.at("sample_every").get<int>();
  for (int a = 0; a < 3; ++a) {
    for (ControllerKind k : kKinds) {
      SCOPED_TRACE(std::string(kAxisNames[static_cast<std::size_t>(a)]) + " " + to_string(k));
      const Json& r = ref.at("axes").at(kAxisNames[static_cast<std::size_t>(a)]).at("controllers").at(to_string(k));
      const AxisRun s = run_axis(a, k, ref.at("step_duration_s"), ref.at("step_at_s"), step, 1e9, 0);
      const Json& want = r.at("step").at("angle");
      ASSERT_EQ(want.size(), (s.angle.size() + every - 1) / every);
      double worst = 0;
      for (std::size_t j = 0; j < want.size(); ++j) {
        worst = std::max(worst, std::abs(s.angle[j * every] - want.at(j).get<double>()));
      }
      EXPECT_LT(worst, 1e-9) << "rad";
      const auto start = static_cast<std::size_t>(std::lround(ref.at("step_at_s").get<double>() / 0.002));
      const auto m = test::step_metrics(std::vector<double>(s.angle.begin() + static_cast<long>(start), s.angle.end()), 0.002, step);
      EXPECT_NEAR(m.settling_time_s, r.at("step").at("settling_time_s").get<double>(), 1e-9);
      EXPECT_NEAR(m.overshoot_pct, r.at("step").at("overshoot_pct").get<double>(), 1e-6);

      const AxisRun d = run_axis(a, k, ref.at("disturbance_duration_s"), 1e9, 0,
                                 ref.at("disturbance_at_s"), ref.at("disturbance_nm"));
      const Json& dw = r.at("disturbance").at("angle");
      double dworst = 0;
      for (std::size_t j = 0; j < dw.size(); ++j) {
        dworst = std::max(dworst, std::abs(d.angle[j * every] - dw.at(j).get<double>()));
      }
      EXPECT_LT(dworst, 1e-9) << "rad";
    }
  }
}

TEST(LoopReference, IntegralActionRemovesTheSteadyStateErrorAndTheGameDeviatesLeast) {
  const Json& ref = reference();
  const double dist = ref.at("disturbance_nm").get<double>();
  for (int a = 0; a < 3; ++a) {
    SCOPED_TRACE(kAxisNames[static_cast<std::size_t>(a)]);
    std::array<double, 3> peak{}, final_angle{};
    for (std::size_t k = 0; k < 3; ++k) {
      const AxisRun d = run_axis(a, kKinds[k], ref.at("disturbance_duration_s"), 1e9, 0,
                                 ref.at("disturbance_at_s"), dist);
      for (double x : d.angle) peak[k] = std::max(peak[k], std::abs(x));
      final_angle[k] = d.angle.back();
    }
    EXPECT_LT(std::abs(final_angle[0]), 1e-5);  // lqdg: integrated away
    EXPECT_LT(std::abs(final_angle[1]), 1e-5);  // lqir
    // LQR has none: it settles where its angle gain balances the torque.
    const double k_angle = setup().gains[static_cast<std::size_t>(a)].lqr[1];
    EXPECT_NEAR(final_angle[2], dist / k_angle, 1e-3 * dist / k_angle);
    EXPECT_LT(peak[0], peak[1]);  // the game rejects the disturbance best
    EXPECT_LT(peak[0], peak[2]);
  }
}

/// A 10 deg step on the given axes through the whole loop (mixer, ESC command quantization).
std::array<test::StepMetrics, 3> loop_step(ControllerKind k, std::array<bool, 3> axes,
                                           double duration_s = 4.0) {
  RigConfig cfg = default_rig_config();
  cfg.control.controller = k;
  const auto s = make_loop_setup<double>(cfg);
  test::LinearRig<double> rig(s);
  EXPECT_TRUE(rig.arm());
  for (int a = 0; a < 3; ++a) {
    if (axes[static_cast<std::size_t>(a)]) rig.in.command.setpoint[static_cast<std::size_t>(a)] = 10 * kDeg;
  }
  std::array<std::vector<double>, 3> angle;
  const int n = static_cast<int>(duration_s / 0.002);
  for (int j = 0; j < n; ++j) {
    rig.step();
    for (int a = 0; a < 3; ++a) angle[static_cast<std::size_t>(a)].push_back(rig.angle[static_cast<std::size_t>(a)]);
  }
  std::array<test::StepMetrics, 3> m{};
  for (int a = 0; a < 3; ++a) {
    if (axes[static_cast<std::size_t>(a)]) m[static_cast<std::size_t>(a)] = test::step_metrics(angle[static_cast<std::size_t>(a)], 0.002, 10 * kDeg);
  }
  return m;
}

TEST(LoopTargets, TenDegreeStepOnEachAxisSettlesWithin3sUnder10PercentOvershoot) {
  for (ControllerKind k : kKinds) {
    for (int a = 0; a < 3; ++a) {
      SCOPED_TRACE(std::string(to_string(k)) + " " + kAxisNames[static_cast<std::size_t>(a)]);
      std::array<bool, 3> axes{};
      axes[static_cast<std::size_t>(a)] = true;
      const auto m = loop_step(k, axes)[static_cast<std::size_t>(a)];
      EXPECT_LT(m.settling_time_s, 3.0);
      EXPECT_LT(m.overshoot_pct, 10.0);
      RecordProperty(std::string(to_string(k)) + "_" + kAxisNames[static_cast<std::size_t>(a)] + "_settle_ms",
                     static_cast<int>(m.settling_time_s * 1000));
    }
  }
}

TEST(LoopTargets, AllThreeAxesAtOnce) {
  // The mixer has to share the rotors: yaw gives way first, and still everything settles.
  const auto m = loop_step(ControllerKind::lqdg, {true, true, true});
  for (int a = 0; a < 3; ++a) {
    SCOPED_TRACE(kAxisNames[static_cast<std::size_t>(a)]);
    EXPECT_LT(m[static_cast<std::size_t>(a)].settling_time_s, 3.0);
    EXPECT_LT(m[static_cast<std::size_t>(a)].overshoot_pct, 10.0);
  }
}

TEST(LoopTargets, ConstantDisturbanceIsRejectedThroughTheWholeLoop) {
  const auto s = make_loop_setup<double>(default_rig_config());
  test::LinearRig<double> rig(s);
  ASSERT_TRUE(rig.arm());
  rig.disturbance = {0.1, -0.1, 0.05};
  for (int j = 0; j < 5000; ++j) rig.step();
  for (int a = 0; a < 3; ++a) {
    // ESC commands are integers: the torque comes in steps, so a little residual remains.
    EXPECT_LT(std::abs(rig.angle[static_cast<std::size_t>(a)]), 2e-4) << kAxisNames[static_cast<std::size_t>(a)];
  }
}

}  // namespace
}  // namespace lqdg
