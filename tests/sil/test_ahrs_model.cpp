// The AHRS sensor model (sil/ahrs_model.hpp): latency, measurement rate, noise, gyro bias,
// timestamps, the specific force and the float16 rounding of what it sends.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <span>

#include "lqdg/dronecan/ahrs.hpp"
#include "lqdg/dronecan/bits.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "sil/ahrs_model.hpp"
#include "sil/plant.hpp"

namespace lqdg::sil {
namespace {

constexpr double kPi = 3.14159265358979323846;

PlantState moving_state(double t) {
  PlantState s;
  s.euler = {0.2 * std::sin(3 * t), 0.1 * std::cos(2 * t), 0.5 * t};
  s.rate = {0.6 * std::cos(3 * t), -0.2 * std::sin(2 * t), 0.5};
  return s;
}

TEST(PlantAhrs, LatencyRateAndTimestamps) {
  for (const double latency : {0.001, 0.0035}) {
    AhrsModelParams ap;
    ap.latency_s = latency;
    AhrsModel ahrs(ap);
    std::uint64_t last_ts = 0;
    int count = 0;
    dronecan::AhrsSolution m;
    for (int k = 0; k <= 2000; ++k) {  // 1 s in 0.5 ms substeps
      const double t = 0.0005 * k;
      ahrs.sample(t, moving_state(t));
      while (ahrs.pop(t, m)) {
        ++count;
        EXPECT_GT(m.timestamp_usec, last_ts);
        EXPECT_NE(m.timestamp_usec, 0U);
        last_ts = m.timestamp_usec;
        // Measured on the 2 ms grid, delivered exactly `latency` later.
        const double t_meas = static_cast<double>(m.timestamp_usec) * 1e-6 - ap.clock_offset_s;
        const double k_meas = t_meas / 0.002;
        EXPECT_NEAR(k_meas, std::round(k_meas), 1e-6);
        EXPECT_NEAR(t - t_meas, latency, 1e-9);
        // The content is the state at the measurement time (no noise configured).
        const PlantState truth = moving_state(t_meas);
        EXPECT_NEAR(m.angular_velocity[0], truth.rate[0], 1e-6);
        const auto e = dronecan::euler_zyx_from_quaternion(
            m.orientation_xyzw[0], m.orientation_xyzw[1], m.orientation_xyzw[2],
            m.orientation_xyzw[3], 1e-3F);
        EXPECT_NEAR(e[0], truth.euler[0], 1e-6);
        EXPECT_NEAR(e[1], truth.euler[1], 1e-6);
        EXPECT_NEAR(std::remainder(static_cast<double>(e[2]) - truth.euler[2], 2 * kPi), 0.0, 1e-6);
      }
    }
    // Measurements at 0, 2, ..., 1000 ms (501); those after 1 s − latency not delivered yet.
    const int undelivered = static_cast<int>(std::ceil(latency / 0.002 - 1e-9));
    EXPECT_EQ(count, 501 - undelivered) << latency;
    EXPECT_EQ(ahrs.pending(), static_cast<std::size_t>(undelivered));
    EXPECT_EQ(ahrs.dropped(), 0U);
  }
  // The first message: measured at t = 0, stamped with the 1 s clock offset, not before 1 ms.
  AhrsModel ahrs;
  dronecan::AhrsSolution m;
  EXPECT_TRUE(ahrs.sample(0.0, PlantState{}));
  EXPECT_FALSE(ahrs.sample(0.0005, PlantState{}));
  EXPECT_FALSE(ahrs.pop(0.0009999, m));
  EXPECT_TRUE(ahrs.pop(0.001, m));
  EXPECT_EQ(m.timestamp_usec, 1'000'000U);
  EXPECT_FALSE(ahrs.pop(0.001, m));
}

TEST(PlantAhrs, RateWithUnalignedCalls) {
  // Called every 0.3 ms (not a divisor of 2 ms): still one measurement per grid point.
  for (const double rate : {500.0, 200.0, 1000.0}) {
    AhrsModelParams ap;
    ap.rate_hz = rate;
    AhrsModel ahrs(ap);
    int taken = 0;
    for (int k = 0; k < 10000; ++k) taken += ahrs.sample(0.0003 * k, PlantState{}) ? 1 : 0;  // 3 s
    // Grid points in [0, 2.9997]: floor(2.9997 rate) + 1.
    EXPECT_EQ(taken, static_cast<int>(std::floor(2.9997 * rate)) + 1) << rate;
  }
}

TEST(PlantAhrs, NoiseBiasAndUnitQuaternion) {
  AhrsModelParams ap;
  ap.angle_noise_rad = {0.01, 0.02, 0.005};
  ap.rate_noise_rad_s = {0.003, 0.001, 0.002};
  ap.gyro_bias_rad_s = {0.01, -0.02, 0.004};
  ap.latency_s = 0.0;
  ap.seed = 99;
  AhrsModel ahrs(ap);
  const PlantState level{};  // at level, a small body rotation n reads as Euler angles ≈ n
  const int n = 20000;
  std::array<double, 3> sa{}, saa{}, sr{}, srr{};
  double worst_norm = 0.0;
  dronecan::AhrsSolution m;
  for (int k = 0; k < n; ++k) {
    const double t = 0.002 * k;
    ASSERT_TRUE(ahrs.sample(t, level));
    ASSERT_TRUE(ahrs.pop(t, m));
    const auto& q = m.orientation_xyzw;
    const auto q0 = static_cast<double>(q[0]), q1 = static_cast<double>(q[1]),
               q2 = static_cast<double>(q[2]), q3 = static_cast<double>(q[3]);
    const double norm = std::sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3);
    worst_norm = std::max(worst_norm, std::abs(norm - 1.0));
    const auto e = dronecan::euler_zyx_from_quaternion(q0, q1, q2, q3, 1e-3);
    for (std::size_t i = 0; i < 3; ++i) {
      sa[i] += e[i];
      saa[i] += e[i] * e[i];
      const auto w = static_cast<double>(m.angular_velocity[i]);
      sr[i] += w;
      srr[i] += w * w;
    }
  }
  EXPECT_LT(worst_norm, 1e-6);
  const double nn = n;
  for (std::size_t i = 0; i < 3; ++i) {
    const double angle_mean = sa[i] / nn, rate_mean = sr[i] / nn;
    const double angle_std = std::sqrt(saa[i] / nn - angle_mean * angle_mean);
    const double rate_std = std::sqrt(srr[i] / nn - rate_mean * rate_mean);
    // std of a sample std ≈ σ/√(2n) = 0.5 %; allow 3 %.
    EXPECT_NEAR(angle_std, ap.angle_noise_rad[i], 0.03 * ap.angle_noise_rad[i]) << i;
    EXPECT_NEAR(rate_std, ap.rate_noise_rad_s[i], 0.03 * ap.rate_noise_rad_s[i]) << i;
    EXPECT_NEAR(angle_mean, 0.0, 4 * ap.angle_noise_rad[i] / std::sqrt(nn)) << i;
    // The bias shows in the rates: mean = bias within 4 standard errors.
    EXPECT_NEAR(rate_mean, ap.gyro_bias_rad_s[i], 4 * ap.rate_noise_rad_s[i] / std::sqrt(nn)) << i;
    std::printf("axis %zu: angle std %.5f (want %.5f), rate std %.5f (want %.5f), rate mean "
                "%.5f (bias %.5f)\n",
                i, angle_std, ap.angle_noise_rad[i], rate_std, ap.rate_noise_rad_s[i], rate_mean,
                ap.gyro_bias_rad_s[i]);
  }
  // Deterministic per seed, different between seeds.
  AhrsModel a1(ap), a2(ap);
  ap.seed = 100;
  AhrsModel a3(ap);
  dronecan::AhrsSolution m1, m2, m3;
  a1.sample(0.0, level);
  a2.sample(0.0, level);
  a3.sample(0.0, level);
  a1.pop(0.0, m1);
  a2.pop(0.0, m2);
  a3.pop(0.0, m3);
  EXPECT_EQ(m1.orientation_xyzw, m2.orientation_xyzw);
  EXPECT_EQ(m1.angular_velocity, m2.angular_velocity);
  EXPECT_NE(m1.angular_velocity, m3.angular_velocity);
}

TEST(PlantAhrs, ErrorRotationQuaternionAgainstLongDouble) {
  // quaternion_from_rotation_vector takes sin(a/2)/a and cos(a/2) from their series below
  // 0.01 rad (where the sensor noise lives) and from libm above: both within 2 ulp of the
  // closed form in long double, on either side of the switch and across the range.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  double worst = 0.0;
  for (const double angle : {0.0, 1e-9, 1e-4, 2e-3, 0.0099999, 0.01, 0.0100001, 0.3, 3.0}) {
    for (int k = 0; k < 200; ++k) {
      Vec3 dir{unit(rng), unit(rng), unit(rng)};
      const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
      const Vec3 v{angle * dir[0] / len, angle * dir[1] / len, angle * dir[2] / len};
      const Vec4 q = quaternion_from_rotation_vector(v);
      const auto wide = [](double x) { return static_cast<long double>(x); };
      const long double a =
          std::sqrt(wide(v[0]) * wide(v[0]) + wide(v[1]) * wide(v[1]) + wide(v[2]) * wide(v[2]));
      const long double kk = a > 0 ? std::sin(a / 2) / a : 0.5L;
      for (std::size_t i = 0; i < 3; ++i) {
        worst = std::max(worst, static_cast<double>(std::abs(wide(q[i]) - kk * wide(v[i]))));
      }
      worst = std::max(worst, static_cast<double>(std::abs(wide(q[3]) - std::cos(a / 2))));
    }
  }
  std::printf("error rotation quaternion: worst error %.3g\n", worst);
  EXPECT_LE(worst, 2.0 * std::numeric_limits<double>::epsilon());
}

TEST(PlantAhrs, GravityAndFloat16Rounding) {
  AhrsModelParams ap;
  ap.latency_s = 0.0;
  AhrsModel ahrs(ap);
  PlantState s;
  s.euler = {0.3, -0.2, 1.0};
  s.rate = {0.123456, -1.5, 2.25};
  dronecan::AhrsSolution m;
  ahrs.sample(0.0, s);
  ASSERT_TRUE(ahrs.pop(0.0, m));
  // Specific force at rest: Rᵀ (0, 0, −g) = −g (−sinθ, sinφ cosθ, cosφ cosθ).
  const double g = ap.gravity_m_s2;
  EXPECT_NEAR(m.linear_acceleration[0], g * std::sin(-0.2), 1e-5);
  EXPECT_NEAR(m.linear_acceleration[1], -g * std::sin(0.3) * std::cos(-0.2), 1e-5);
  EXPECT_NEAR(m.linear_acceleration[2], -g * std::cos(0.3) * std::cos(-0.2), 1e-5);
  EXPECT_EQ(m.orientation_covariance.len, 0U);
  const dronecan::AhrsSolution r = rounded_to_f16(m);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r.angular_velocity[i],
              dronecan::float_from_f16(dronecan::f16_saturated(m.angular_velocity[i])));
    EXPECT_NEAR(r.angular_velocity[i], m.angular_velocity[i],
                1e-3F * std::abs(m.angular_velocity[i]));
  }
  EXPECT_NE(r.angular_velocity[0], m.angular_velocity[0]);  // 0.123456 is not a float16
  EXPECT_EQ(r.angular_velocity[2], 2.25F);                   // 2.25 is
  // A serialized and decoded message equals the rounded one.
  std::array<std::uint8_t, 128> buf{};
  const auto len = dronecan::serialize(m, buf);
  ASSERT_TRUE(len.has_value());
  dronecan::AhrsSolution back;
  ASSERT_EQ(dronecan::deserialize(std::span<const std::uint8_t>(buf.data(), *len), back),
            dronecan::DecodeStatus::ok);
  EXPECT_EQ(back.orientation_xyzw, r.orientation_xyzw);
  EXPECT_EQ(back.angular_velocity, r.angular_velocity);
  EXPECT_EQ(back.timestamp_usec, m.timestamp_usec);
}

}  // namespace
}  // namespace lqdg::sil
