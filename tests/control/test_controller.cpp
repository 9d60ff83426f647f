// Per-axis controllers (include/lqdg/control/controller.hpp): angle wrapping, setpoint shaping,
// the integrator row, anti-windup, and the bumpless switch between LQIR-DG, LQIR and LQR.
// Bryson's rule, which made the weights: tests/design/test_bryson.cpp.
#include <gtest/gtest.h>

#include <cmath>

#include "lqdg/config/defaults.hpp"
#include "lqdg/control/controller.hpp"
#include "lqdg/control/loop_instances.hpp"

namespace lqdg {
namespace {

constexpr double kDeg = kPi / 180.0;

const LoopSetup<double>& setup() {
  static const LoopSetup<double> s = make_loop_setup<double>(default_rig_config());
  return s;
}

/// One whole step of an axis without saturation: update, then integrate.
double run(AxisController<double>& c, ControllerKind k, double setpoint, double angle,
           double rate) {
  const double u = c.update(k, setpoint, angle, rate);
  c.integrate(false, false);
  return u;
}

AxisController<double> axis(int a, ControllerKind k = ControllerKind::lqdg) {
  const auto& s = setup();
  const auto i = static_cast<std::size_t>(a);
  AxisController<double> c(s.gains[i], s.limits[i], s.dt, s.bumpless_tau_s, k);
  c.reset(0.0, k);
  return c;
}

TEST(Wrap, ShortWayRound) {
  EXPECT_NEAR(wrap_near(3.5), 3.5 - 2 * kPi, 1e-15);
  EXPECT_NEAR(wrap_near(-3.5), -3.5 + 2 * kPi, 1e-15);
  EXPECT_EQ(wrap_near(1.0), 1.0);
  EXPECT_NEAR(wrap_pi(7 * kPi + 0.25), -kPi + 0.25, 1e-12);
  EXPECT_NEAR(wrap_pi(-20.0), -20.0 + 6 * kPi, 1e-12);
  EXPECT_LE(std::abs(wrap_pi(1e6)), kPi);
}

TEST(Controller, SetupGainsAreTheDesignedOnes) {
  ASSERT_TRUE(setup().gains_ok) << setup().reason.c_str();
  const auto& g = setup().gains[0];
  // The game gain is larger than LQR's (R_eff < R for E = B: the game plays it safer).
  EXPECT_GT(g.lqdg[1], g.lqir[1]);
  // u = −k e: positive angle error and positive rate call for negative torque, and a positive
  // integral of (ref − angle) for positive torque.
  EXPECT_GT(g.lqdg[0], 0);
  EXPECT_GT(g.lqdg[1], 0);
  EXPECT_LT(g.lqdg[2], 0);
  // The integrator row is that of the exact ZOH of z' = ref − angle.
  const double dt = setup().dt;
  EXPECT_NEAR(g.i_rate, -dt * dt / 2, 1e-15);
  EXPECT_NEAR(g.i_angle, -dt, 1e-15);
}

TEST(Controller, ReferenceSlewsAtTheRateLimitWithFeedForward) {
  auto c = axis(0);
  const double rate_limit = setup().limits[0].rate_limit, dt = setup().dt;
  EXPECT_NEAR(rate_limit, 20 * kDeg, 1e-15);
  const double u0 = c.update(ControllerKind::lqdg, 10 * kDeg, 0.0, 0.0);
  EXPECT_NEAR(c.rate_reference(), rate_limit, 1e-12);
  // At rest on the old reference with the rate reference moving: the rate error drives u.
  EXPECT_NEAR(u0, setup().gains[0].lqdg[0] * rate_limit, 1e-12);
  c.integrate(false, false);
  EXPECT_NEAR(c.reference(), rate_limit * dt, 1e-15);
  for (int k = 0; k < 1000; ++k) run(c, ControllerKind::lqdg, 10 * kDeg, c.reference(), 0.0);
  EXPECT_NEAR(c.reference(), 10 * kDeg, 1e-15);  // arrived, and stays
  EXPECT_EQ(c.rate_reference(), 0.0);
}

TEST(Controller, SetpointIsClampedToTheAngleLimit) {
  auto c = axis(1);
  for (int k = 0; k < 3000; ++k) run(c, ControllerKind::lqdg, 90 * kDeg, c.reference(), 0.0);
  EXPECT_NEAR(c.reference(), 30 * kDeg, 1e-12);
  // A non-finite setpoint holds the reference.
  const double before = c.reference();
  run(c, ControllerKind::lqdg, std::nan(""), before, 0.0);
  EXPECT_EQ(c.reference(), before);
}

TEST(Controller, YawErrorIsWrappedTheShortWay) {
  auto c = axis(2);
  c.reset(-179 * kDeg, ControllerKind::lqdg);
  // Setpoint +179 deg is 2 deg away through ±180, not 358 deg the other way.
  c.update(ControllerKind::lqdg, 179 * kDeg, -179 * kDeg, 0.0);
  EXPECT_LT(c.rate_reference(), 0.0);
  EXPECT_NEAR(c.error_angle(), 0.0, 1e-15);
  c.integrate(false, false);
  EXPECT_NEAR(c.reference(), -179 * kDeg - 20 * kDeg * setup().dt, 1e-12);
  for (int k = 0; k < 200; ++k) run(c, ControllerKind::lqdg, 179 * kDeg, c.reference(), 0.0);
  EXPECT_NEAR(c.reference(), 179 * kDeg, 1e-12);  // crossed -180 and wrapped
  // Measured yaw just across the seam: a small error, not 2π.
  c.update(ControllerKind::lqdg, 179 * kDeg, -179.5 * kDeg, 0.0);
  EXPECT_NEAR(c.error_angle(), 1.5 * kDeg, 1e-12);
  // A setpoint given as 539 deg is 179 deg.
  auto d = axis(2);
  d.reset(179 * kDeg, ControllerKind::lqdg);
  d.update(ControllerKind::lqdg, 539 * kDeg, 179 * kDeg, 0.0);
  EXPECT_NEAR(d.rate_reference(), 0.0, 1e-9);
}

TEST(Controller, IntegratorStopsInTheSaturatedDirectionOnly) {
  auto c = axis(0);
  // Angle below the reference: z = ∫(ref − angle) grows, and with k_z < 0 so does the torque.
  run(c, ControllerKind::lqdg, 0.0, -5 * kDeg, 0.0);
  const double z1 = c.integrator();
  EXPECT_GT(z1, 0.0);
  // Positive torque saturated: z must not grow further ...
  c.update(ControllerKind::lqdg, 0.0, -5 * kDeg, 0.0);
  c.integrate(true, false);
  EXPECT_EQ(c.integrator(), z1);
  // ... but a negative saturation does not stop it growing (that unwinds).
  c.update(ControllerKind::lqdg, 0.0, -5 * kDeg, 0.0);
  c.integrate(false, true);
  EXPECT_GT(c.integrator(), z1);
  // And with the positive flag it may still shrink when the error reverses.
  const double z2 = c.integrator();
  c.update(ControllerKind::lqdg, 0.0, 5 * kDeg, 0.0);
  c.integrate(true, false);
  EXPECT_LT(c.integrator(), z2);
}

TEST(Controller, IntegratorIsBoundedInTorque) {
  auto c = axis(0);
  for (int k = 0; k < 100000; ++k) run(c, ControllerKind::lqdg, 0.0, -20 * kDeg, 0.0);
  const double kz = setup().gains[0].lqdg[2];
  EXPECT_NEAR(std::abs(kz * c.integrator()), setup().limits[0].integral_limit, 1e-12);
  EXPECT_NEAR(c.z_limit(ControllerKind::lqdg), 0.5 / std::abs(kz), 1e-12);
  EXPECT_EQ(c.z_limit(ControllerKind::lqr), 0.0);
}

/// Drives an axis into a state with errors and a charged integrator.
AxisController<double> charged(ControllerKind k) {
  auto c = axis(0, k);
  for (int i = 0; i < 100; ++i) run(c, k, 1 * kDeg, 0.9 * kDeg, 0.0);
  return c;
}

class Bumpless : public ::testing::TestWithParam<std::pair<ControllerKind, ControllerKind>> {};

TEST_P(Bumpless, TorqueDoesNotStepAtTheSwitch) {
  const auto [from, to] = GetParam();
  auto c = charged(from);
  auto twin = c;  // does not switch
  const double u_old = twin.update(from, 1 * kDeg, 0.95 * kDeg, -0.02);
  const double u_new = c.update(to, 1 * kDeg, 0.95 * kDeg, -0.02);
  EXPECT_EQ(c.active(), to);
  EXPECT_NEAR(u_new, u_old, 1e-12 * (1 + std::abs(u_old)));
  EXPECT_GT(std::abs(u_old), 0.02);  // a real torque was handed over
  if (integrates(from)) {
    EXPECT_NE(twin.integrator(), 0.0);  // and a charged integrator
  }
  if (integrates(to)) {
    EXPECT_LT(std::abs(c.integrator()), c.z_limit(to));  // within its bound: no offset needed
  }
  // The new law takes over: any offset decays with tau = 0.5 s.
  c.integrate(false, false);
  const double off0 = c.offset();
  for (int i = 0; i < 500; ++i) run(c, to, 1 * kDeg, 0.95 * kDeg, -0.02);
  EXPECT_NEAR(c.offset(), off0 * std::exp(-500 * setup().dt / 0.5), 1e-12 + 1e-9 * std::abs(off0));
  if (integrates(to) && integrates(from)) {
    // Between two integrating controllers the integrator absorbs it all: no offset.
    EXPECT_NEAR(off0, 0.0, 1e-12);
  }
  if (to == ControllerKind::lqr) {
    EXPECT_EQ(c.integrator(), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllPairs, Bumpless,
    ::testing::Values(std::pair{ControllerKind::lqdg, ControllerKind::lqir},
                      std::pair{ControllerKind::lqir, ControllerKind::lqdg},
                      std::pair{ControllerKind::lqdg, ControllerKind::lqr},
                      std::pair{ControllerKind::lqr, ControllerKind::lqdg},
                      std::pair{ControllerKind::lqir, ControllerKind::lqr},
                      std::pair{ControllerKind::lqr, ControllerKind::lqir}),
    [](const ::testing::TestParamInfo<Bumpless::ParamType>& p) {
      return std::string(to_string(p.param.first)) + "_to_" + to_string(p.param.second);
    });

TEST(Controller, BumplessWhenTheIntegratorBoundCannotTakeItAll) {
  // A large handed-over torque: the integrator saturates at its bound, the rest is offset.
  auto c = axis(0, ControllerKind::lqr);
  const double u_old = c.update(ControllerKind::lqr, 0.0, -25 * kDeg, -1.0);
  auto d = axis(0, ControllerKind::lqr);
  const double u_new = d.update(ControllerKind::lqdg, 0.0, -25 * kDeg, -1.0);
  EXPECT_NEAR(u_new, u_old, 1e-12 * std::abs(u_old));
  EXPECT_NEAR(std::abs(d.integrator()), d.z_limit(ControllerKind::lqdg), 1e-12);
  EXPECT_GT(std::abs(d.offset()), 0.1);
}

TEST(Controller, NoneCommandsZeroAndSwitchingBackIsSmooth) {
  auto c = charged(ControllerKind::lqdg);
  EXPECT_EQ(c.update(ControllerKind::none, 4 * kDeg, 1 * kDeg, 0.0), 0.0);
  c.integrate(false, false);
  EXPECT_EQ(c.integrator(), 0.0);
  // From none the hand-over starts at zero torque.
  EXPECT_NEAR(c.update(ControllerKind::lqdg, 4 * kDeg, 1 * kDeg, 0.0), 0.0, 1e-12);
}

TEST(Controller, FloatMatchesDouble) {
  const auto sf = make_loop_setup<float>(default_rig_config());
  ASSERT_TRUE(sf.gains_ok) << sf.reason.c_str();
  AxisController<float> f(sf.gains[0], sf.limits[0], sf.dt, sf.bumpless_tau_s, ControllerKind::lqdg);
  f.reset(0.0f, ControllerKind::lqdg);
  auto d = axis(0);
  for (int k = 0; k < 500; ++k) {
    const double angle = 0.02 * std::sin(k * 0.01), rate = 0.3 * std::cos(k * 0.013);
    const double ud = d.update(ControllerKind::lqdg, 5 * kDeg, angle, rate);
    const float uf = f.update(ControllerKind::lqdg, static_cast<float>(5 * kDeg),
                              static_cast<float>(angle), static_cast<float>(rate));
    ASSERT_NEAR(uf, ud, 1e-4 * (1 + std::abs(ud)));
    d.integrate(false, false);
    f.integrate(false, false);
  }
}

}  // namespace
}  // namespace lqdg
