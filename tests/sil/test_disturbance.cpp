// The disturbance torque profiles (sil/disturbance.hpp): step, impulse and sine against their
// closed forms and exact means, and the band-limited random disturbance's rms, correlation,
// determinism per seed and independence of how often it is sampled.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <vector>

#include "sil/disturbance.hpp"

namespace lqdg::sil {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(PlantDisturbance, StepImpulseAndSine) {
  DisturbanceSpec spec;
  ASSERT_TRUE(spec.add(StepDisturbance{Axis::pitch, 0.1, 1.0, 2.0}));
  ASSERT_TRUE(spec.add(StepDisturbance{Axis::pitch, -0.03, 1.5}));  // forever
  ASSERT_TRUE(spec.add(ImpulseDisturbance{Axis::roll, 0.004, 0.5013, 0.0007}));
  ASSERT_TRUE(spec.add(ImpulseDisturbance{Axis::roll, 0.01, 2.0, 0.01}));
  ASSERT_TRUE(spec.add(ImpulseDisturbance{Axis::roll, 0.002, 3.0011, 0.0}));  // Dirac
  ASSERT_TRUE(spec.add(SineDisturbance{Axis::yaw, 0.02, 2.0, 0.3, 1.0, kForever}));
  Disturbance d(spec);
  EXPECT_EQ(d.at(0.999)[1], 0.0);
  EXPECT_DOUBLE_EQ(d.at(1.0)[1], 0.1);
  EXPECT_DOUBLE_EQ(d.at(1.7)[1], 0.1 - 0.03);
  EXPECT_DOUBLE_EQ(d.at(3.1)[1], -0.03);
  // Mean over a period straddling the step's start: the overlapping fraction.
  EXPECT_NEAR(d.mean(0.999, 1.001)[1], 0.05, 1e-12);
  // Impulses: at() shows area/width inside the pulse; mean() over 2 ms periods delivers the
  // full area whatever the width (0.7 ms, 10 ms, Dirac) and the alignment.
  EXPECT_DOUBLE_EQ(d.at(2.005)[0], 0.01 / 0.01);
  EXPECT_NEAR(d.at(0.5015)[0], 0.004 / 0.0007, 1e-9);
  double area = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.002 * k;
    area += d.mean(t, t + 0.002)[0] * 0.002;
  }
  EXPECT_NEAR(area, 0.004 + 0.01 + 0.002, 1e-12);
  // The sine's means are its exact integrals: against Simpson's rule on at() (error ~1e-16
  // at 200 panels), and zero over one whole period (0.5 s at 2 Hz) from t0.
  for (const double a : {1.0, 1.0137, 2.3}) {
    const double b = a + 0.0173;
    const int panels = 200;
    double simpson = 0.0;
    for (int i = 0; i <= panels; ++i) {
      const double w = (i == 0 || i == panels) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
      simpson += w * d.at(a + (b - a) * i / panels)[2];
    }
    simpson *= (b - a) / (3.0 * panels);
    EXPECT_NEAR(d.mean(a, b)[2] * (b - a), simpson, 1e-13) << a;
  }
  double sine_area = 0.0;
  for (int j = 0; j < 250; ++j) {
    const double t = 1.0 + 0.002 * j;
    sine_area += d.mean(t, t + 0.002)[2] * 0.002;
  }
  EXPECT_NEAR(sine_area, 0.0, 1e-14);
  // Before t0 nothing: a window ending at t0 sees no sine.
  EXPECT_EQ(d.mean(0.9, 1.0)[2], 0.0);
  for (const double t : {1.0, 1.1, 1.37, 5.0}) {
    EXPECT_NEAR(d.at(t)[2], 0.02 * std::sin(2 * kPi * 2.0 * (t - 1.0) + 0.3), 1e-15);
  }
  // Over a short interval the mean is the midpoint value to O(h²).
  const double t = 1.234, h = 1e-4;
  EXPECT_NEAR(d.mean(t - h / 2, t + h / 2)[2], d.at(t)[2], 0.02 * std::pow(2 * kPi * 2 * h, 2));
  // Full lists are refused.
  DisturbanceSpec full;
  for (std::size_t i = 0; i < DisturbanceSpec::kMaxPerKind; ++i) {
    EXPECT_TRUE(full.add(StepDisturbance{}));
  }
  EXPECT_FALSE(full.add(StepDisturbance{}));
}

struct SeriesStats {
  double rms = 0.0, lag1 = 0.0;
};
SeriesStats stats(const std::vector<double>& x) {
  double s2 = 0.0, s11 = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    s2 += x[i] * x[i];
    if (i > 0) s11 += x[i] * x[i - 1];
  }
  return {std::sqrt(s2 / static_cast<double>(x.size())), s11 / s2};
}

std::vector<double> random_series(const RandomDisturbance& r, std::size_t n) {
  DisturbanceSpec spec;
  spec.add(r);
  Disturbance d(spec);
  std::vector<double> out(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = r.t0_s + r.sample_period_s * static_cast<double>(k);
    out[k] = d.at(t)[static_cast<std::size_t>(r.axis)];
  }
  return out;
}

TEST(PlantDisturbance, RandomIsDeterministicBandLimitedWithTheRequestedRms) {
  const double ts = 0.002, fc = 5.0;
  const double a = std::exp(-2 * kPi * fc * ts);
  for (const int order : {1, 2}) {
    RandomDisturbance r{Axis::yaw, 0.03, fc, order, 42, ts, 0.5, kForever};
    const std::size_t n = 200'000;  // 400 s
    const auto x = random_series(r, n);
    const auto again = random_series(r, n);
    EXPECT_EQ(x, again) << "deterministic per seed";
    const SeriesStats st = stats(x);
    EXPECT_NEAR(st.rms, 0.03, 0.03 * 0.05) << "order " << order;
    // Lag-one correlation of the discretized filter: a (first order); for two equal poles,
    // (a Py + (1 − a) Pxy)/Py with Pxy/Py = a (1 + a)/(1 + a²).
    const double want_lag1 = order == 1 ? a : a + (1 - a) * a * (1 + a) / (1 + a * a);
    EXPECT_NEAR(st.lag1, want_lag1, 0.01) << "order " << order;
    std::printf("random order %d: rms %.5f (want 0.03), lag-1 corr %.4f (want %.4f)\n", order,
                st.rms, st.lag1, want_lag1);
    // Another seed: a different, uncorrelated sequence.
    r.seed = 43;
    const auto y = random_series(r, n);
    double cross = 0.0, sx = 0.0, sy = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      cross += x[k] * y[k];
      sx += x[k] * x[k];
      sy += y[k] * y[k];
    }
    EXPECT_NE(x, y);
    EXPECT_LT(std::abs(cross / std::sqrt(sx * sy)), 0.05);
  }
}

TEST(PlantDisturbance, RandomDoesNotDependOnHowOftenItIsSampled) {
  const RandomDisturbance r{Axis::roll, 0.05, 10.0, 2, 7, 0.002, 0.0, kForever};
  const auto once = random_series(r, 1000);
  DisturbanceSpec spec;
  spec.add(r);
  Disturbance d(spec);
  // Four samples per period (every substep), and mean() over each period.
  for (std::size_t k = 0; k < 1000; ++k) {
    const double t = 0.002 * static_cast<double>(k);
    for (int j = 0; j < 4; ++j) EXPECT_EQ(d.at(t + 0.0005 * j)[0], once[k]) << k;
    EXPECT_DOUBLE_EQ(d.mean(t, t + 0.002)[0], once[k]);
  }
  // Going back in time regenerates the same values.
  EXPECT_EQ(d.at(0.0104)[0], once[5]);
  // Before t0 and after the duration: zero.
  const RandomDisturbance late{Axis::roll, 0.05, 10.0, 1, 7, 0.002, 1.0, 0.5};
  DisturbanceSpec s2;
  s2.add(late);
  Disturbance d2(s2);
  EXPECT_EQ(d2.at(0.999)[0], 0.0);
  EXPECT_NE(d2.at(1.0)[0], 0.0);
  EXPECT_EQ(d2.at(1.5)[0], 0.0);
}

}  // namespace
}  // namespace lqdg::sil
