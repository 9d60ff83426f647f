// The SIL: scenarios, metrics, and closed-loop flights of the flight stack against the
// nonlinear plant with sensor noise (sil/simulation.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "lqdg/control/loop_instances.hpp"
#include "lqdg/dronecan/settings.hpp"
#include "lqdg/flight/stack.hpp"
#include "lqdg/host/config_toml.hpp"
#include "sil/metrics.hpp"
#include "sil/outputs.hpp"
#include "sil/scenario.hpp"
#include "sil/sim_rig.hpp"
#include "sil/simulation.hpp"

namespace {

using namespace lqdg;
using namespace lqdg::sil;
using namespace lqdg::host;

const RigConfig& config() {
  static const RigConfig c = [] {
    const Result<RigConfig> r = load_config_file(std::string(LQDG_SOURCE_DIR) + "/config/rig.toml");
    EXPECT_TRUE(r.ok()) << r.message();
    return r.ok() ? r.value() : RigConfig{};
  }();
  return c;
}
const LoopSetup<double>& setup() {
  static const LoopSetup<double> s = make_loop_setup<double>(config());
  return s;
}
Scenario scenario_file(const std::string& name) {
  auto sc = load_scenario_file(std::string(LQDG_SOURCE_DIR) + "/sil/scenarios/" + name);
  EXPECT_TRUE(sc.ok()) << sc.message();
  return sc.ok() ? sc.value() : Scenario{};
}

// ----------------------------------------------------------------------------------------------
// Scenarios

TEST(SilScenario, ShippedFilesLoad) {
  for (const char* f : {"default.toml", "setpoint-steps.toml", "sine-disturbance.toml",
                        "random-disturbance.toml", "ident-chirp.toml", "ident-prbs.toml"}) {
    SCOPED_TRACE(f);
    const Scenario sc = scenario_file(f);
    EXPECT_FALSE(sc.name.empty());
    EXPECT_GT(sc.duration_s, 0.0);
  }
  const Scenario d = scenario_file("default.toml");
  EXPECT_EQ(d.initial_deg[0], 10.0);
  EXPECT_EQ(d.initial_deg[1], -8.0);
  ASSERT_EQ(d.disturbances.size(), 1U);
  EXPECT_EQ(d.disturbances[0].axis, 1);
  EXPECT_EQ(d.disturbances[0].value, 0.1);
  EXPECT_EQ(d.disturbances[0].t_s, 4.0);
  EXPECT_EQ(d.controllers.size(), 3U);
}

TEST(SilScenario, CommandLineForms) {
  Scenario sc;
  ASSERT_TRUE(parse_initial("roll:10", sc).ok());
  EXPECT_EQ(sc.initial_deg[0], 10.0);
  ASSERT_TRUE(parse_initial("yaw:-45.5", sc).ok());
  EXPECT_EQ(sc.initial_deg[2], -45.5);
  SetpointChange c;
  c = parse_setpoint("pitch:5@3").value();
  EXPECT_EQ(c.axis, 1);
  EXPECT_EQ(c.deg, 5.0);
  EXPECT_EQ(c.t_s, 3.0);
  c = parse_setpoint("roll:-2").value();
  EXPECT_EQ(c.t_s, 0.0);
  ScenarioDisturbance d;
  d = parse_disturbance("pitch:step:0.05@2").value();
  EXPECT_EQ(d.kind, DisturbanceKind::step);
  EXPECT_EQ(d.value, 0.05);
  EXPECT_EQ(d.t_s, 2.0);
  EXPECT_TRUE(std::isinf(d.duration_s));
  d = parse_disturbance("pitch:step:0.05@2:1.5").value();
  EXPECT_EQ(d.duration_s, 1.5);
  d = parse_disturbance("roll:impulse:0.02@6:0.03").value();
  EXPECT_EQ(d.kind, DisturbanceKind::impulse);
  EXPECT_EQ(d.width_s, 0.03);  // an impulse's DURATION is its width
  EXPECT_TRUE(std::isinf(d.duration_s));
  d = parse_disturbance("yaw:sine:0.01@1:4").value();
  EXPECT_EQ(d.kind, DisturbanceKind::sine);
  EXPECT_EQ(d.axis, 2);
  EXPECT_EQ(d.duration_s, 4.0);
  for (const char* bad : {"roll", "rol:10", "roll:x", "roll:10:", ""}) {
    const auto r = parse_initial(bad, sc);
    EXPECT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.message().find("--initial"), std::string::npos);
  }
  for (const char* bad : {"pitch:5@", "pitch@3", "pitch:five@3", "x:1@1"}) {
    EXPECT_FALSE(parse_setpoint(bad).ok()) << bad;
  }
  for (const char* bad : {"pitch:step:0.05", "pitch:kick:0.05@2", "pitch:step:a@2",
                          "pitch:step:0.05@2:b", "step:0.05@2"}) {
    const auto r = parse_disturbance(bad);
    EXPECT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.message().find("AXIS:KIND:VALUE@SECONDS"), std::string::npos);
  }
  // A long bad argument is quoted by its start only.
  const auto long_bad = parse_setpoint(std::string(100000, 'x'));
  EXPECT_FALSE(long_bad.ok());
  EXPECT_LT(long_bad.message().size(), 300U) << long_bad.message().substr(0, 300);
  EXPECT_NE(long_bad.message().find("(100000 bytes)"), std::string::npos);
}

/// The error of loading `text` as x.toml ("" if it loads).
std::string scenario_error(const char* text) {
  const auto r = load_scenario_string(text, "x.toml");
  return r.ok() ? std::string() : r.message();
}

TEST(SilScenario, BadFilesAreRefusedWithTheKeyAndItsPosition) {
  // One format for every TOML input: file:line:col: key: reason.
  EXPECT_EQ(scenario_error("[scenario]\nduraton_s = 3\n"),
            "x.toml:2:1: scenario.duraton_s: unknown key (valid in [scenario]: name, description, "
            "duration_s, controllers, seed)");
  EXPECT_EQ(scenario_error("[[disturbance]]\naxis = \"tilt\"\n"),
            "x.toml:2:8: disturbance[0].axis: unknown axis 'tilt'; valid values are \"roll\", "
            "\"pitch\", \"yaw\"");
  EXPECT_NE(scenario_error("[[disturbance]]\naxis = \"roll\"\nkind = \"kick\"\n")
                .find("x.toml:3:8: disturbance[0].kind: unknown disturbance kind 'kick'"),
            std::string::npos);
  // A value refused after reading is reported at its line too.
  EXPECT_EQ(scenario_error("[scenario]\nduration_s = -1\n"),
            "x.toml:2:14: scenario.duration_s: must be in (0, 86400] s");
  EXPECT_EQ(scenario_error("[[setpoint]]\naxis = \"roll\"\n[[disturbance]]\naxis = \"roll\"\n"
                           "[[disturbance]]\naxis = \"yaw\"\nt_s = -2\n"),
            "x.toml:7:7: disturbance[1].t_s: must be >= 0");
  EXPECT_NE(scenario_error("[initial]\nattitude_deg = [1, 2]\n").find("initial.attitude_deg"),
            std::string::npos);
  EXPECT_NE(scenario_error("[scenario]\ncontrollers = [\"pid\"]\n")
                .find("x.toml:2:16: scenario.controllers[0]: expected one of"),
            std::string::npos);
  EXPECT_NE(scenario_error("[sensor]\nlatency_s = 1.0\n").find("x.toml:2:13: sensor.latency_s"),
            std::string::npos);
  EXPECT_NE(scenario_error("[plant\n").find("x.toml:1:"), std::string::npos);
  EXPECT_NE(scenario_error("[plant\n").find("TOML syntax error"), std::string::npos);
  EXPECT_NE(scenario_error("[wind]\n").find("x.toml:1:2: wind: unknown table"), std::string::npos)
      << scenario_error("[wind]\n");
  EXPECT_NE(scenario_error("[plant]\nsubsteps = 0\n").find("x.toml:2:12: plant.substeps"),
            std::string::npos);
  EXPECT_NE(scenario_error("[scenario]\nseed = -1\n").find("scenario.seed: must be >= 0"),
            std::string::npos);
  const auto missing = load_scenario_file("/nonexistent/s.toml");
  EXPECT_FALSE(missing.ok());
  EXPECT_EQ(missing.message(), "/nonexistent/s.toml: cannot read scenario file: no such file");
}

TEST(SilScenario, ExcitationSignalsAreTheDocumentedOnes) {
  Excitation e = parse_excitation("roll:chirp:2:0.1-1.5@1:30").value();
  EXPECT_EQ(e.axis, 0);
  EXPECT_EQ(e.kind, ExcitationKind::chirp);
  EXPECT_EQ(e.amplitude_deg, 2.0);
  EXPECT_EQ(e.f0_hz, 0.1);
  EXPECT_EQ(e.f1_hz, 1.5);
  EXPECT_EQ(e.t_s, 1.0);
  EXPECT_EQ(e.duration_s, 30.0);
  e.taper_s = 0.0;
  // Outside [t_s, t_s + duration_s) nothing; inside A sin(2π f0 T (k^(τ/T) - 1) / ln k).
  EXPECT_EQ(excitation_at(e, 1, 0.999), 0.0);
  EXPECT_EQ(excitation_at(e, 1, 31.0), 0.0);
  const double k = 15.0, T = 30.0;
  for (const double tau : {0.3, 7.7, 21.0, 29.9}) {
    const double phase = 2.0 * kPi * 0.1 * T * (std::pow(k, tau / T) - 1.0) / std::log(k);
    EXPECT_NEAR(excitation_at(e, 1, 1.0 + tau), 2.0 * std::sin(phase), 1e-9) << tau;
  }
  // The taper fades the ends in and out: no setpoint step at the start or the end.
  e.taper_s = 0.5;
  EXPECT_LT(std::abs(excitation_at(e, 1, 1.001)), 1e-4);
  EXPECT_LT(std::abs(excitation_at(e, 1, 30.999)), 1e-4);
  // PRBS: exactly +-A, constant within a bit, both signs, depends on the seed.
  const Excitation p = parse_excitation("pitch:prbs:1.5:0.25@2:20").value();
  EXPECT_EQ(p.kind, ExcitationKind::prbs);
  EXPECT_EQ(p.bit_s, 0.25);
  int plus = 0, differ = 0;
  for (int bit = 0; bit < 80; ++bit) {
    const double t0 = 2.0 + 0.25 * bit;
    const double v = excitation_at(p, 1, t0 + 0.01);
    EXPECT_EQ(std::abs(v), 1.5);
    EXPECT_EQ(excitation_at(p, 1, t0 + 0.24), v);
    plus += v > 0.0 ? 1 : 0;
    differ += v != excitation_at(p, 2, t0 + 0.01) ? 1 : 0;
  }
  EXPECT_GT(plus, 20);
  EXPECT_LT(plus, 60);
  EXPECT_GT(differ, 20);
  // setpoint_at adds it to the setpoint changes.
  Scenario sc;
  sc.duration_s = 40.0;
  sc.setpoints.push_back({1, 3.0, 0.0});
  sc.excitations.push_back(p);
  EXPECT_EQ(setpoint_at(sc, 1, 5.01), 3.0 + excitation_at(p, sc.seed, 5.01));
  EXPECT_EQ(setpoint_at(sc, 0, 5.01), 0.0);
  for (const char* bad : {"roll:chirp:2:0.1@1", "roll:sine:2:0.1-1@1", "roll:prbs:2:x@1",
                          "roll:chirp:2:0.1-1", "tilt:prbs:2:0.25@1", "roll:prbs:2:0.25@1:y"}) {
    const auto r = parse_excitation(bad);
    EXPECT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.message().find("AXIS:chirp:AMPLITUDE_DEG:F0-F1@START"), std::string::npos);
  }
}

/// check_flight's refusal of `sc` with the shipped config ("" if it may be flown).
std::string flight_refusal(const Scenario& sc) {
  if (const ScenarioCheck c = check_scenario(sc); !c.ok()) return c.key + ": " + c.reason;
  const ScenarioCheck c = check_flight(sc, config());
  return c.ok() ? std::string() : c.key + ": " + c.reason;
}

TEST(SilScenario, ExcitationOutOfRangeIsRefusedWithTheReason) {
  Scenario sc;
  sc.duration_s = 32.0;
  sc.excitations.push_back(parse_excitation("roll:chirp:2:0.1-1.5@1:30").value());
  EXPECT_EQ(flight_refusal(sc), "");
  sc.excitations[0].f1_hz = 3.0;  // 2π 3 Hz 2 deg = 37.7 deg/s > 20 deg/s
  EXPECT_NE(flight_refusal(sc).find("excitation[0].f1_hz: at 3 Hz a 2 deg chirp slews at "
                                    "37.6991 deg/s, faster than control.rate_limit_dps[0] = 20"),
            std::string::npos)
      << flight_refusal(sc);
  sc.excitations[0].f1_hz = 1.5;
  sc.excitations[0].amplitude_deg = 10.5;
  EXPECT_NE(flight_refusal(sc).find("excitation[0].amplitude_deg: must be in (0, 10] deg"),
            std::string::npos);
  sc.excitations[0].amplitude_deg = 2.0;
  sc.setpoints.push_back({0, 29.0, 0.0});  // 29 + 2 > angle_limit_deg 30
  EXPECT_NE(flight_refusal(sc).find("reaches beyond control.angle_limit_deg[0] = 30"),
            std::string::npos)
      << flight_refusal(sc);
  sc.setpoints.clear();
  sc.excitations[0].duration_s = 40.0;
  EXPECT_NE(flight_refusal(sc).find("excitation[0].duration_s: the excitation ends at 41 s"),
            std::string::npos);
  sc.excitations[0] = parse_excitation("yaw:prbs:2:0.1@1:30").value();  // 4 deg takes 0.2 s
  EXPECT_NE(flight_refusal(sc).find("excitation[0].bit_s: 0.1 s is shorter than the 0.2 s"),
            std::string::npos)
      << flight_refusal(sc);
  sc.excitations[0].bit_s = 0.2;
  EXPECT_EQ(flight_refusal(sc), "");
  sc.excitations.push_back(parse_excitation("yaw:chirp:1:0.1-1@1:30").value());
  EXPECT_NE(flight_refusal(sc).find("excitation[1].axis: a second excitation on yaw"),
            std::string::npos);
  // A file's key of the other kind would be ignored: refused.
  EXPECT_NE(scenario_error("[scenario]\nduration_s = 30\n[[excitation]]\naxis = \"roll\"\n"
                           "kind = \"prbs\"\namplitude_deg = 1\nduration_s = 20\nf1_hz = 2\n")
                .find("x.toml:8:9: excitation[0].f1_hz: applies to chirp excitations only"),
            std::string::npos)
      << scenario_error("[scenario]\nduration_s = 30\n[[excitation]]\naxis = \"roll\"\n"
                        "kind = \"prbs\"\namplitude_deg = 1\nduration_s = 20\nf1_hz = 2\n");
  EXPECT_NE(scenario_error("[[excitation]]\naxis = \"roll\"\nkind = \"chirp\"\n"
                           "duration_s = 5\n")
                .find("excitation[0].amplitude_deg"),
            std::string::npos);
}

// ----------------------------------------------------------------------------------------------
// Metrics on traces with known answers

AxisTrace exponential(double e0, double tau, double dt, double T) {
  AxisTrace tr;
  for (double t = 0; t <= T + 1e-12; t += dt) {
    tr.t.push_back(t);
    tr.angle.push_back(e0 * std::exp(-t / tau));  // error = 0 - angle
    tr.setpoint.push_back(0.0);
    tr.torque.push_back(1.0);
    tr.saturated.push_back(t < 1.0 ? 1 : 0);
  }
  return tr;
}

TEST(SilMetrics, FirstOrderDecay) {
  const double e0 = 0.2, tau = 0.5, dt = 1e-4;
  const AxisMetrics m = compute_metrics(exponential(e0, tau, dt, 10.0), MetricOptions{});
  ASSERT_TRUE(m.settling_time_s.has_value());
  EXPECT_NEAR(*m.settling_time_s, tau * std::log(50.0), 2 * dt);  // |e| = 2 % of e0
  ASSERT_TRUE(m.overshoot_pct.has_value());
  EXPECT_NEAR(*m.overshoot_pct, 0.0, 1e-12);
  EXPECT_NEAR(m.iae_rad_s, e0 * tau * (1 - std::exp(-20.0)), 1e-6);
  EXPECT_NEAR(m.control_effort, 10.0, 1e-9);
  EXPECT_NEAR(m.saturation_fraction, 0.1, 1e-3);
  EXPECT_FALSE(m.peak_deviation_rad.has_value());
  ASSERT_TRUE(m.steady_state_error_rad.has_value());
  EXPECT_NEAR(*m.steady_state_error_rad, 0.0, 1e-7);
}

TEST(SilMetrics, DampedOscillationOvershootAndDisturbancePeak) {
  // angle(t) = 1 - e^{-zeta w t}(cos wd t + ...) for a unit step: overshoot exp(-pi zeta/sqrt(1-zeta^2))
  const double zeta = 0.3, w = 5.0, wd = w * std::sqrt(1 - zeta * zeta), dt = 1e-4;
  AxisTrace tr;
  for (double t = 0; t <= 8.0; t += dt) {
    const double y = 1 - std::exp(-zeta * w * t) *
                             (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
    tr.t.push_back(t);
    tr.angle.push_back(0.1 * y + (t >= 6.0 ? 0.01 : 0.0));  // a 10 mrad bump after t = 6
    tr.setpoint.push_back(0.1);
    tr.torque.push_back(0.0);
    tr.saturated.push_back(0);
  }
  MetricOptions o;
  o.first_disturbance_s = 6.0;
  const AxisMetrics m = compute_metrics(tr, o);
  ASSERT_TRUE(m.overshoot_pct.has_value());
  EXPECT_NEAR(*m.overshoot_pct, 100 * std::exp(-std::acos(-1.0) * zeta / std::sqrt(1 - zeta * zeta)),
              0.01);
  ASSERT_TRUE(m.settling_time_s.has_value());
  EXPECT_GT(*m.settling_time_s, 4.0 / (zeta * w) * 0.7);  // the classic 4/(zeta w) estimate
  EXPECT_LT(*m.settling_time_s, 4.0 / (zeta * w) * 1.3);
  ASSERT_TRUE(m.peak_deviation_rad.has_value());
  EXPECT_NEAR(*m.peak_deviation_rad, 0.01, 1e-4);
}

TEST(SilMetrics, NoStepMeansNoSettlingOrOvershoot) {
  AxisTrace tr = exponential(0.001, 0.5, 1e-3, 5.0);  // 1 mrad: below the 0.5 deg threshold
  const AxisMetrics m = compute_metrics(tr, MetricOptions{});
  EXPECT_FALSE(m.settling_time_s.has_value());
  EXPECT_FALSE(m.overshoot_pct.has_value());
  // a step that never settles
  AxisTrace slow = exponential(0.2, 50.0, 1e-3, 5.0);
  EXPECT_FALSE(compute_metrics(slow, MetricOptions{}).settling_time_s.has_value());
}

/// A setpoint step at t = 0 to `target` whose reference slews at `v` rad/s, followed by an angle
/// with a first-order lag `tau` behind the reference (exact solution, sampled every dt).
AxisTrace slewed_step(double target, double v, double tau, double dt, double T, bool wrap) {
  AxisTrace tr;
  const double tr_end = std::abs(target) / v, dir = target > 0 ? 1.0 : -1.0;
  const auto y_ramp = [&](double t) { return v * (t - tau + tau * std::exp(-t / tau)); };
  for (double t = 0; t <= T + 1e-12; t += dt) {
    double ref = 0.0, y = 0.0;
    if (t < tr_end) {
      ref = v * t;
      y = y_ramp(t);
    } else {
      ref = std::abs(target);
      const double y0 = y_ramp(tr_end);
      y = ref - (ref - y0) * std::exp(-(t - tr_end) / tau);
    }
    tr.t.push_back(t);
    const double r = dir * ref, a = dir * y;
    tr.reference.push_back(wrap ? std::remainder(r, 2 * kPi) : r);
    tr.angle.push_back(a);  // the plant's angle is never wrapped
    tr.setpoint.push_back(wrap ? std::remainder(target, 2 * kPi) : target);
    tr.torque.push_back(0.0);
    tr.saturated.push_back(0);
  }
  return tr;
}

TEST(SilMetrics, SlewedStepIsJudgedFromTheReferenceNotCutByAnotherAxis) {
  const double target = 0.5, v = 0.35, tau = 0.1, dt = 1e-4;
  const AxisTrace tr = slewed_step(target, v, tau, dt, 5.0, false);
  MetricOptions o;
  o.first_disturbance_s = 0.5;  // a disturbance on another axis while this one still slews
  o.axis_disturbance_s = std::numeric_limits<double>::infinity();
  const AxisMetrics m = compute_metrics(tr, o);
  // Settling: e(t) = (target - y(T_r)) e^{-(t - T_r)/tau} reaches 2 % of the step.
  const double tr_end = target / v;
  const double y0 = v * (tr_end - tau + tau * std::exp(-tr_end / tau));
  const double want = tr_end + tau * std::log((target - y0) / (0.02 * target));
  ASSERT_TRUE(m.settling_time_s.has_value());
  EXPECT_NEAR(*m.settling_time_s, want, 2 * dt);
  ASSERT_TRUE(m.overshoot_pct.has_value());
  EXPECT_NEAR(*m.overshoot_pct, 0.0, 1e-9);
  // The peak deviation is from the reference (the ramp's lag v tau (1 - e^{-t/tau})), not the
  // distance to the final setpoint while slewing.
  ASSERT_TRUE(m.peak_deviation_rad.has_value());
  EXPECT_NEAR(*m.peak_deviation_rad, v * tau * (1 - std::exp(-tr_end / tau)), 1e-6);
}

TEST(SilMetrics, ExactHalfTurnYawStepDoesNotOvershoot) {
  // Setpoint 180 deg; the loop slews the reference the negative way (to -180); the yaw angle
  // follows without ever passing it. The error against the wrapped setpoint flips sign at once
  // (+pi - (-0.01) wraps to -pi + 0.01): judged that way it was "100 % overshoot".
  // tau = 0.3 s: the ramp's lag v tau (0.105 rad) exceeds the 2 % band (0.063 rad), so the
  // angle settles after the reference arrives and the closed form below holds.
  const double dt = 1e-4, tau = 0.3, v = 0.35;
  const AxisTrace tr = slewed_step(-kPi, v, tau, dt, 12.0, true);
  AxisTrace flipped = tr;
  for (double& s : flipped.setpoint) s = kPi;  // the operator asked for +180
  MetricOptions o;
  o.wrap = true;
  const AxisMetrics m = compute_metrics(flipped, o);
  ASSERT_TRUE(m.overshoot_pct.has_value());
  EXPECT_LT(*m.overshoot_pct, 1e-9);
  ASSERT_TRUE(m.settling_time_s.has_value());
  const double tr_end = kPi / v;
  const double y0 = v * (tr_end - tau + tau * std::exp(-tr_end / tau));
  EXPECT_NEAR(*m.settling_time_s, tr_end + tau * std::log((kPi - y0) / (0.02 * kPi)), 2 * dt);
}

TEST(SilMetrics, AnotherAxisStepAfterArrivalEndsTheWindowOneDuringTheSlewDoesNot) {
  // A 0.5 rad step; at t = 3 s (settled) another axis steps and its coupling pushes this one
  // out of the band (a 20 mrad bump from 3.2 s to 3.4 s).
  const double target = 0.5, v = 0.35, tau = 0.1, dt = 1e-4;
  AxisTrace tr = slewed_step(target, v, tau, dt, 5.0, false);
  for (std::size_t i = 0; i < tr.t.size(); ++i)
    if (tr.t[i] >= 3.2 && tr.t[i] < 3.4) tr.angle[i] += 0.02;
  const double tr_end = target / v;
  const double y0 = v * (tr_end - tau + tau * std::exp(-tr_end / tau));
  const double want = tr_end + tau * std::log((target - y0) / (0.02 * target));
  MetricOptions o;
  const AxisMetrics bumped = compute_metrics(tr, o);  // nothing ends the window: the bump counts
  ASSERT_TRUE(bumped.settling_time_s.has_value());
  EXPECT_NEAR(*bumped.settling_time_s, 3.4, 2 * dt);
  o.other_steps_s = {0.5, 3.0};  // 0.5 s: during the slew, ignored; 3.0 s: ends the window
  const AxisMetrics m = compute_metrics(tr, o);
  ASSERT_TRUE(m.settling_time_s.has_value());
  EXPECT_NEAR(*m.settling_time_s, want, 2 * dt);
  o.other_steps_s = {0.5};  // only the one during the slew: the bump counts again
  EXPECT_NEAR(*compute_metrics(tr, o).settling_time_s, 3.4, 2 * dt);
}

TEST(SilMetrics, ADisturbanceOnTheSameAxisDuringTheSlewLeavesTheStepUnjudged) {
  const AxisTrace tr = slewed_step(0.5, 0.35, 0.1, 1e-3, 5.0, false);
  MetricOptions o;
  o.first_disturbance_s = 0.5;
  o.axis_disturbance_s = 0.5;
  const AxisMetrics m = compute_metrics(tr, o);
  EXPECT_FALSE(m.settling_time_s.has_value());  // the reference had not arrived
  EXPECT_FALSE(m.settled);
}

// ----------------------------------------------------------------------------------------------
// Closed-loop flights on the nonlinear plant

TEST(SilFlight, DefaultScenarioMeetsTheLoopTargetsAndTheGameBeatsLqr) {
  ASSERT_TRUE(setup().gains_ok) << setup().reason.c_str();
  const Scenario sc = scenario_file("default.toml");
  std::vector<RunResult> runs;
  for (const ControllerKind c : {ControllerKind::lqdg, ControllerKind::lqir, ControllerKind::lqr}) {
    runs.push_back(run_scenario(config(), setup(), sc, c));
    const RunResult& r = runs.back();
    ASSERT_TRUE(r.ok) << to_string(c) << ": " << r.failure;
    EXPECT_EQ(r.rows.size(), static_cast<std::size_t>(std::llround(sc.duration_s / 0.002)) + 1);
    EXPECT_EQ(r.counters.esc_command_refused, 0U);
    EXPECT_GT(r.ahrs_accepted, 5000U);
    EXPECT_EQ(r.ahrs_rejected, 0U);
    for (int a = 0; a < 2; ++a) {  // roll and pitch start tilted
      SCOPED_TRACE(std::string(to_string(c)) + " axis " + std::to_string(a));
      const AxisMetrics m = axis_metrics(sc, r, a);
      ASSERT_TRUE(m.settling_time_s.has_value()) << "did not settle";
      EXPECT_LT(*m.settling_time_s, 3.0);
      ASSERT_TRUE(m.overshoot_pct.has_value());
      EXPECT_LT(*m.overshoot_pct, 10.0);
    }
  }
  const AxisMetrics game = axis_metrics(sc, runs[0], 1);
  const AxisMetrics lqir = axis_metrics(sc, runs[1], 1);
  const AxisMetrics lqr = axis_metrics(sc, runs[2], 1);
  ASSERT_TRUE(game.peak_deviation_rad && lqr.peak_deviation_rad && lqir.peak_deviation_rad);
  EXPECT_LT(*game.peak_deviation_rad, *lqr.peak_deviation_rad);
  EXPECT_LT(*game.peak_deviation_rad, *lqir.peak_deviation_rad);
  // integral action removes the constant disturbance's offset; LQR keeps one (about tau/K)
  ASSERT_TRUE(game.steady_state_error_rad && lqr.steady_state_error_rad);
  EXPECT_LT(std::abs(*game.steady_state_error_rad), 1e-3);
  EXPECT_GT(std::abs(*lqr.steady_state_error_rad), 5e-3);
}

TEST(SilFlight, SetpointStepsSettleOnTheNonlinearPlant) {
  const Scenario sc = scenario_file("setpoint-steps.toml");
  const RunResult r = run_scenario(config(), setup(), sc, ControllerKind::lqdg);
  ASSERT_TRUE(r.ok) << r.failure;
  for (int a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    const AxisMetrics m = axis_metrics(sc, r, a);
    ASSERT_TRUE(m.settling_time_s.has_value());
    EXPECT_LT(*m.settling_time_s, 3.0);
    EXPECT_LT(*m.overshoot_pct, 10.0);
  }
  // yaw at 30 deg from t = 7 s until the end
  EXPECT_NEAR(r.rows.back().angle[2], 30.0 * kRadPerDeg, 0.5 * kRadPerDeg);
}

TEST(SilFlight, ExcitationKeepsTheRigNearLevelAndMovesTheRotors) {
  Scenario sc = scenario_file("ident-prbs.toml");
  sc.duration_s = 8.0;
  for (Excitation& e : sc.excitations) e.duration_s = 6.0;
  const RunResult r = run_scenario(config(), setup(), sc, ControllerKind::lqdg);
  ASSERT_TRUE(r.ok) << r.failure;
  std::array<double, 3> peak{}, torque_peak{};
  double omega_lo = 1e9, omega_hi = 0.0;
  for (const Row& x : r.rows) {
    for (std::size_t a = 0; a < 3; ++a) {
      EXPECT_EQ(x.setpoint[a], setpoint_at(sc, static_cast<int>(a), x.t) * kRadPerDeg);
      peak[a] = std::max(peak[a], std::abs(x.angle[a]));
      torque_peak[a] = std::max(torque_peak[a], std::abs(x.torque_demand[a]));
    }
    for (const double w : x.omega) {
      omega_lo = std::min(omega_lo, w);
      omega_hi = std::max(omega_hi, w);
    }
  }
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_GT(peak[a], 1.5 * kRadPerDeg) << a;  // it follows the +-2 deg bits ...
    EXPECT_LT(peak[a], 3.0 * kRadPerDeg) << a;  // ... and stays near level
    EXPECT_GT(torque_peak[a], 0.01) << a;
  }
  EXPECT_GT(omega_hi - omega_lo, 20.0);  // the rotors move: something to identify
}

TEST(SilFlight, DeterministicForASeedAndNoiseChangesWithIt) {
  Scenario sc = scenario_file("random-disturbance.toml");
  sc.duration_s = 2.0;
  // the random torques only: the roll impulse at 6 s would be after the end (refused)
  ASSERT_EQ(sc.disturbances.size(), 4U);
  sc.disturbances.pop_back();
  const RunResult a = run_scenario(config(), setup(), sc, ControllerKind::lqdg);
  const RunResult b = run_scenario(config(), setup(), sc, ControllerKind::lqdg);
  ASSERT_TRUE(a.ok && b.ok) << a.failure << b.failure;
  ASSERT_EQ(a.rows.size(), b.rows.size());
  bool same = true;
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    same = same && a.rows[i].angle == b.rows[i].angle && a.rows[i].torque == b.rows[i].torque;
  }
  EXPECT_TRUE(same);
  sc.seed += 1;
  const RunResult c = run_scenario(config(), setup(), sc, ControllerKind::lqdg);
  EXPECT_NE(c.rows.back().angle, a.rows.back().angle);
}

TEST(SilFlight, NoControlDriftsAndAWrongAhrsNodeNeverArms) {
  Scenario sc = scenario_file("default.toml");
  sc.duration_s = 2.0;
  sc.disturbances[0].t_s = 0.5;
  const RunResult none = run_scenario(config(), setup(), sc, ControllerKind::none);
  ASSERT_TRUE(none.ok) << none.failure;
  // Without control the 0.1 N m pitch torque spins the rig up about body y: q = tau t / Iyy
  // after t = 1.5 s of it (the rotors stay balanced, so no gyroscopic coupling; the Euler
  // angles themselves pass the pitch singularity, so the rates are what to check).
  const Row& end = none.rows.back();
  EXPECT_NEAR(end.rate[1], 0.1 * (end.t - 0.5) / config().rig.iyy, 1e-3);
  EXPECT_NEAR(end.rate[0], 0.0, 1e-9);
  EXPECT_NEAR(end.rate[2], 0.0, 1e-9);
  sc.sensor.node_id = 99;  // the AHRS sends from 99, the config trusts 20: refused -> stale
  const RunResult r = run_scenario(config(), setup(), sc, ControllerKind::lqdg);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("did not arm"), std::string::npos) << r.failure;
  EXPECT_NE(r.failure.find("ahrs_stale"), std::string::npos) << r.failure;
}

// The firmware's step wakes at now_us and then drains the bus: a frame that reaches the bus in
// between carries a later stamp (SocketCAN stamps on arrival, or on the read). Here every
// device frame of the step is put on the bus `lag` after the step's time, as when the drain
// runs that much after the wake-up. The stack must take those as fresh, not as samples from
// the future (ahrs_stale) or ESCs stamped ahead (esc_missing): it arms and holds the rig.
// (The arm64 VM flight, whose emulated step drains the bus milliseconds after its wake-up,
// went ARMING -> FAILSAFE (esc_missing) this way.)
TEST(FlightStackClock, FramesThatArriveWhileTheStepDrainsTheBusAreFresh) {
  const std::uint64_t period = setup().period_us;
  // Lags under a period: each step's frames are all taken in that step.
  for (const std::uint64_t lag : {std::uint64_t{0}, period / 8, 3 * period / 4}) {
    SCOPED_TRACE(lag);
    const std::uint64_t t0 = 1'000'000;
    SimRig rig(SimRigParams::from_config(config()), t0);
    FlightStack<double> stack(setup(), dronecan::node_settings<double>(config()), t0);
    OperatorCommand<double> cmd{};
    cmd.controller = config().control.controller;
    cmd.heartbeat = true;
    bool failsafe = false, armed = false, released = false;
    std::uint64_t step = 0;
    for (std::uint64_t now = t0; now < t0 + 3'000'000; now += period, ++step) {
      rig.set_time(now + lag);  // the devices' frames of this step are on the bus lag later
      rig.deliver_ahrs();
      rig.publish_escs();
      cmd.request = step == 100 ? Request::arm : Request::none;
      stack.step(now, cmd, rig.stack_port(), nullptr);
      failsafe = failsafe || stack.loop().state() == LoopState::failsafe;
      armed = armed || stack.loop().state() == LoopState::armed;
      const Vec4 w = rig.receive_escs();
      if (rig.held() && rig.rotors_at(0.9)) {
        rig.release();
        released = true;
      }
      rig.step_plant(static_cast<double>(period) * 1e-6, w, Vec3{});
      (void)rig.sample_ahrs();
    }
    EXPECT_FALSE(failsafe) << to_string(stack.outputs().telemetry.event.reason);
    EXPECT_TRUE(armed);
    EXPECT_TRUE(released);
    EXPECT_LT(std::abs(rig.state().euler[0]), 0.5 * kRadPerDeg);
    EXPECT_LT(std::abs(rig.state().euler[1]), 0.5 * kRadPerDeg);
    if (lag == 0) {
      EXPECT_EQ(stack.counters().rx_after_wake, 0U);
    } else {  // every AHRS and ESC frame of every step came in after its wake-up
      EXPECT_GT(stack.counters().rx_after_wake, stack.counters().steps);
      EXPECT_EQ(stack.counters().rx_after_wake, stack.counters().rx_frames);
    }
  }
}

TEST(SilFlight, CsvAndMetricsJsonHaveTheDocumentedShape) {
  Scenario sc = scenario_file("default.toml");
  sc.duration_s = 5.0;
  std::vector<RunResult> runs{run_scenario(config(), setup(), sc, ControllerKind::lqdg)};
  const auto j = metrics_json(sc, runs);
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    const auto& m = j.at("lqdg").at(axis);
    for (const char* k : {"settling_time_s", "overshoot_pct", "steady_state_error_rad",
                          "peak_deviation_rad", "iae_rad_s", "control_effort",
                          "saturation_fraction"}) {
      EXPECT_TRUE(m.contains(k)) << axis << "." << k;
    }
  }
  EXPECT_TRUE(j["lqdg"]["yaw"]["settling_time_s"].is_null());  // yaw starts level: no step
  EXPECT_TRUE(j["lqdg"]["pitch"]["peak_deviation_rad"].is_number());
  const std::string path = ::testing::TempDir() + "lqdg_sil_test.csv";
  const auto written = write_csv(path, runs[0]);
  ASSERT_TRUE(written.ok()) << written.message();
  std::ifstream f(path);
  std::string header, first;
  std::getline(f, header);
  std::getline(f, first);
  EXPECT_EQ(header.rfind("t,roll,pitch,yaw,p,q,r,roll_meas,", 0), 0U) << header;
  EXPECT_NE(header.find(",omega4,d_roll,d_pitch,d_yaw,sat_roll,sat_pitch,sat_yaw,state"),
            std::string::npos);
  const auto commas = [](const std::string& s) { return std::count(s.begin(), s.end(), ','); };
  EXPECT_EQ(commas(first), commas(header));
  EXPECT_EQ(first.rfind("0,0.1745329", 0), 0U) << first;  // t = 0 at the 10 deg roll tilt
}

}  // namespace
