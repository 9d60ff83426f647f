// Rotor mixer: the paper's mixing and its inverse, the limits, the roll-pitch-first
// desaturation policy, saturation flags, and the ESC command mapping.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "lqdg/config/defaults.hpp"
#include "lqdg/control/mixer.hpp"

namespace lqdg {
namespace {

constexpr double kRpm = 2.0 * 3.14159265358979323846 / 60.0;

MixerParams<double> params() { return MixerParams<double>::from_config(default_rig_config()); }

/// The paper's printed inverse (docs/references.md §4), written out independently of mixer.hpp.
std::array<double, 4> paper_inverse(const RigConfig& c, double ur, double up, double uy) {
  const double m2 = std::pow(c.rig.omega_mean_rpm * kRpm, 2);
  const double bd = c.rig.thrust_coeff * c.rig.arm_length, d = c.rig.drag_coeff;
  return {m2 + up / (2 * bd) + uy / (4 * d), m2 + ur / (2 * bd) - uy / (4 * d),
          m2 - up / (2 * bd) + uy / (4 * d), m2 - ur / (2 * bd) - uy / (4 * d)};
}

TEST(Mixer, ParamsFromConfig) {
  const RigConfig c = default_rig_config();
  const auto p = params();
  EXPECT_DOUBLE_EQ(p.omega_mean_sq, std::pow(3000.0 * kRpm, 2));
  EXPECT_DOUBLE_EQ(p.omega_min, 1000.0 * kRpm);
  EXPECT_DOUBLE_EQ(p.omega_max, 5000.0 * kRpm);
  EXPECT_DOUBLE_EQ(p.collective_lo, 0.75 * p.omega_mean_sq);
  EXPECT_DOUBLE_EQ(p.collective_hi, 1.25 * p.omega_mean_sq);
  EXPECT_DOUBLE_EQ(p.esc_full_scale, c.esc.full_scale_rpm * kRpm);
  // b Ω_mean² = 3.09 N per rotor (docs/references.md §2 Rig parameters).
  EXPECT_NEAR(p.thrust_coeff * p.omega_mean_sq, 3.09, 0.005);
}

TEST(Mixer, SmallTorquesFollowThePapersInverseExactly) {
  const RigConfig c = default_rig_config();
  const auto p = params();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int k = 0; k < 1000; ++k) {
    const std::array<double, 3> t{u(rng), u(rng), u(rng)};
    const auto out = allocate(p, t);
    const auto want = paper_inverse(c, t[0], t[1], t[2]);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(out.omega[static_cast<std::size_t>(i)] * out.omega[static_cast<std::size_t>(i)],
                  want[static_cast<std::size_t>(i)], 1e-9 * want[static_cast<std::size_t>(i)]);
    }
    EXPECT_EQ(out.saturation.bits, 0);
    EXPECT_DOUBLE_EQ(out.collective_sq, p.omega_mean_sq);  // no shift when not needed
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(out.torque[static_cast<std::size_t>(a)], t[static_cast<std::size_t>(a)], 1e-12);
      EXPECT_NEAR(out.unallocated[static_cast<std::size_t>(a)], 0.0, 1e-12);
    }
  }
}

TEST(Mixer, ForwardAndInverseAgree) {
  const auto p = params();
  const std::array<double, 3> t{0.2, -0.1, 0.05};
  const auto sq = mix_unlimited(p, t, p.omega_mean_sq);
  std::array<double, 4> w{};
  for (int i = 0; i < 4; ++i) w[static_cast<std::size_t>(i)] = std::sqrt(sq[static_cast<std::size_t>(i)]);
  const auto back = torques_from_speeds(p, w);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(back[static_cast<std::size_t>(a)], t[static_cast<std::size_t>(a)], 1e-12);
  // Signs of the layout: more rotor-2 speed is positive roll, more rotor-1 positive pitch,
  // more rotor 1 and 3 positive yaw.
  const auto r2 = torques_from_speeds(p, {300.0, 310.0, 300.0, 300.0});
  EXPECT_GT(r2[0], 0.0);
  EXPECT_EQ(r2[1], 0.0);
  EXPECT_LT(r2[2], 0.0);
  const auto r1 = torques_from_speeds(p, {310.0, 300.0, 300.0, 300.0});
  EXPECT_GT(r1[1], 0.0);
  EXPECT_GT(r1[2], 0.0);
}

/// Largest roll (or pitch) torque: 2 b d_cg times the pair's room around the best collective.
double roll_authority(const MixerParams<double>& p) {
  const double c = std::clamp((p.omega_min_sq + p.omega_max_sq) / 2, p.collective_lo, p.collective_hi);
  return 2 * p.thrust_coeff * p.arm_length * std::min(c - p.omega_min_sq, p.omega_max_sq - c);
}

TEST(Mixer, LimitsHoldForAnyDemand) {
  const auto p = params();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::uniform_int_distribution<int> pick(0, 9);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 20000; ++k) {
    std::array<double, 3> t{u(rng), u(rng), u(rng)};
    for (auto& v : t) {
      const int r = pick(rng);
      if (r == 0) v = nan;
      if (r == 1) v = (k % 2 ? inf : -inf);
      if (r == 2) v *= 1e6;
    }
    const auto out = allocate(p, t);
    for (double w : out.omega) {
      ASSERT_TRUE(std::isfinite(w));
      ASSERT_GE(w, p.omega_min * (1 - 1e-12));
      ASSERT_LE(w, p.omega_max * (1 + 1e-12));
    }
    ASSERT_GE(out.collective_sq, p.collective_lo);
    ASSERT_LE(out.collective_sq, p.collective_hi);
    for (int a = 0; a < 3; ++a) {
      const auto i = static_cast<std::size_t>(a);
      const double dem = std::isfinite(t[i]) ? t[i] : 0.0;
      // Never more than asked for, never the other way, and the difference reported.
      ASSERT_LE(std::abs(out.torque[i]), std::abs(dem) + 1e-9);
      ASSERT_GE(dem >= 0 ? out.torque[i] : -out.torque[i], -1e-9);
      ASSERT_NEAR(out.unallocated[i], dem - out.torque[i], 1e-9);
      if (!std::isfinite(t[i])) {
        ASSERT_TRUE(out.saturation.positive(a) && out.saturation.negative(a));
      } else if (std::abs(out.unallocated[i]) > 1e-9 * (1 + std::abs(dem))) {
        ASSERT_TRUE(dem > 0 ? out.saturation.positive(a) : out.saturation.negative(a))
            << "axis " << a << " demand " << dem << " got " << out.torque[i];
      }
    }
    // Roll and pitch keep priority: whatever yaw asks, they get min(|demand|, authority).
    for (int a = 0; a < 2; ++a) {
      const auto i = static_cast<std::size_t>(a);
      if (!std::isfinite(t[i])) continue;
      ASSERT_NEAR(std::abs(out.torque[i]), std::min(std::abs(t[i]), roll_authority(p)), 1e-9);
    }
  }
}

TEST(Mixer, YawGivesWayFirst) {
  const auto p = params();
  const auto out = allocate(p, {0.8, -0.5, 5.0});  // yaw far beyond what the rotors give
  EXPECT_NEAR(out.torque[0], 0.8, 1e-12);
  EXPECT_NEAR(out.torque[1], -0.5, 1e-12);
  EXPECT_GT(out.torque[2], 0.1);   // yaw gets what is left ...
  EXPECT_LT(out.torque[2], 5.0);   // ... not what it asked for
  EXPECT_FALSE(out.saturation.any(0));
  EXPECT_FALSE(out.saturation.any(1));
  EXPECT_TRUE(out.saturation.positive(2));
  EXPECT_FALSE(out.saturation.negative(2));
  EXPECT_NEAR(out.unallocated[2], 5.0 - out.torque[2], 1e-12);
  // What is left is really all there is: one rotor sits at a limit on each side.
  const double hi = *std::max_element(out.omega.begin(), out.omega.end());
  const double lo = *std::min_element(out.omega.begin(), out.omega.end());
  EXPECT_TRUE(std::abs(hi - p.omega_max) < 1e-9 || std::abs(lo - p.omega_min) < 1e-9);
  // Negative yaw: the negative flag.
  const auto neg = allocate(p, {0.0, 0.0, -5.0});
  EXPECT_TRUE(neg.saturation.negative(2));
  EXPECT_FALSE(neg.saturation.positive(2));
  EXPECT_LT(neg.torque[2], -0.1);
}

TEST(Mixer, ImpossibleRollSaturatesAtTheAuthorityAndLeavesPitchAlone) {
  const auto p = params();
  const double auth = roll_authority(p);
  EXPECT_GT(auth, 1.0);  // the shipped limits give more than 1 N m
  const auto out = allocate(p, {10.0, 0.3, 0.0});
  EXPECT_NEAR(out.torque[0], auth, 1e-9);
  EXPECT_NEAR(out.torque[1], 0.3, 1e-12);
  EXPECT_TRUE(out.saturation.positive(0));
  EXPECT_FALSE(out.saturation.any(1));
  const auto neg = allocate(p, {-10.0, 0.0, 0.0});
  EXPECT_NEAR(neg.torque[0], -auth, 1e-9);
  EXPECT_TRUE(neg.saturation.negative(0));
}

TEST(Mixer, CollectiveMovesOnlyWithinItsBandToFitYaw) {
  const auto p = params();
  // Pure yaw: at c = Ω_mean² the rotors going down hit idle first; moving c up fits more.
  const double d = p.drag_coeff;
  const double at_mean = 4 * d * (p.omega_mean_sq - p.omega_min_sq);  // yaw room at c = mean
  const auto out = allocate(p, {0.0, 0.0, at_mean * 1.1});
  EXPECT_NEAR(out.torque[2], at_mean * 1.1, 1e-9);  // fitted, by moving the collective
  EXPECT_GT(out.collective_sq, p.omega_mean_sq);
  EXPECT_LE(out.collective_sq, p.collective_hi);
  EXPECT_FALSE(out.saturation.any(2));

  // With no room to shift, the same demand saturates.
  RigConfig c = default_rig_config();
  c.mixer.collective_shift_max = 0.0;
  const auto fixed = MixerParams<double>::from_config(c);
  const auto f = allocate(fixed, {0.0, 0.0, at_mean * 1.1});
  EXPECT_DOUBLE_EQ(f.collective_sq, fixed.omega_mean_sq);
  EXPECT_NEAR(f.torque[2], at_mean, 1e-9);
  EXPECT_TRUE(f.saturation.positive(2));
}

TEST(Mixer, FloatAgreesWithDouble) {
  const auto pd = params();
  const auto pf = MixerParams<float>::from_config(default_rig_config());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 2000; ++k) {
    const std::array<double, 3> t{u(rng), u(rng), u(rng)};
    const auto od = allocate(pd, t);
    const auto of = allocate(pf, {static_cast<float>(t[0]), static_cast<float>(t[1]),
                                  static_cast<float>(t[2])});
    for (int i = 0; i < 4; ++i) {
      const auto r = static_cast<std::size_t>(i);
      ASSERT_LE(of.omega[r], pf.omega_max * 1.0001f);
      ASSERT_GE(of.omega[r], pf.omega_min * 0.9999f);
      ASSERT_NEAR(of.omega[r], od.omega[r], 0.05);  // rad/s
    }
  }
}

TEST(Esc, CommandMapping) {
  const auto p = params();
  EXPECT_EQ(esc_command(p, 0.0), 0);
  EXPECT_EQ(esc_command(p, -5.0), 0);
  EXPECT_EQ(esc_command(p, std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(esc_command(p, p.esc_full_scale), kEscRawMax);
  EXPECT_EQ(esc_command(p, 2 * p.esc_full_scale), kEscRawMax);
  EXPECT_EQ(esc_command(p, std::numeric_limits<double>::infinity()), 0);
  // Ω_mean = 3000 rpm of 6000 rpm full scale: 8191 / 2 = 4095.5 rounds to 4096.
  EXPECT_EQ(esc_command(p, std::sqrt(p.omega_mean_sq)), 4096);
  const double lsb = p.esc_full_scale / kEscRawMax;
  EXPECT_EQ(esc_command(p, 100 * lsb + 0.49 * lsb), 100);
  EXPECT_EQ(esc_command(p, 100 * lsb + 0.51 * lsb), 101);
  int previous = -1;
  for (int i = 0; i <= 1000; ++i) {
    const double w = p.esc_full_scale * i / 1000.0;
    const int c = esc_command(p, w);
    ASSERT_GE(c, previous);  // monotonic
    previous = c;
    ASSERT_NEAR(esc_speed(p, c), w, 0.5 * lsb + 1e-9);  // inverse within half an LSB
  }
  EXPECT_EQ(esc_speed(p, -3), 0.0);
  EXPECT_DOUBLE_EQ(esc_speed(p, 99999), p.esc_full_scale);
}

TEST(Mixer, UniformSpeedIsClamped) {
  const auto p = params();
  EXPECT_DOUBLE_EQ(uniform_speed(p, 0.0).omega[2], p.omega_min);
  EXPECT_DOUBLE_EQ(uniform_speed(p, 1e9).omega[0], p.omega_max);
  const auto m = uniform_speed(p, 300.0);
  EXPECT_EQ(m.omega, (std::array<double, 4>{300.0, 300.0, 300.0, 300.0}));
  EXPECT_EQ(torques_from_speeds(p, m.omega), (std::array<double, 3>{0.0, 0.0, 0.0}));
}

}  // namespace
}  // namespace lqdg
