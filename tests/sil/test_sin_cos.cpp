// The simulator's sine and cosine (sil/sin_cos.hpp): polynomials inside ±π/4, libm outside,
// and the quarter-turn reduction of Box–Muller's angle, against long double (80-bit on x86,
// 128-bit on aarch64).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "sil/sin_cos.hpp"

namespace {

using namespace lqdg::sil;

/// |got − want| in ulps of want (as a double).
double ulps(double got, long double want) {
  const double w = static_cast<double>(want);
  const double ulp =
      std::nextafter(std::abs(w), std::numeric_limits<double>::infinity()) - std::abs(w);
  return static_cast<double>(std::abs(static_cast<long double>(got) - want)) / ulp;
}

TEST(SinCos, PolynomialsAreWithinOneAndAHalfUlpInsideTheirRangeAndLibmOutside) {
  // sin_cos: Taylor polynomials for |x| <= π/4, in ulps of each result against long double,
  // over the range, near 0 and at its ends; beyond it, libm's bits exactly.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> in(-kSinCosPolyMax, kSinCosPolyMax);
  double worst_s = 0.0, worst_c = 0.0;
  for (int k = 0; k < 40000; ++k) {
    double x = in(rng);
    if (k % 4 == 1) x *= 1e-3;
    if (k % 4 == 2) x *= 1e-9;
    if (k == 0) x = kSinCosPolyMax;
    if (k == 1) x = -kSinCosPolyMax;
    double s = 0.0, c = 0.0;
    sin_cos(x, s, c);
    const auto lx = static_cast<long double>(x);
    worst_s = std::max(worst_s, ulps(s, std::sin(lx)));
    worst_c = std::max(worst_c, ulps(c, std::cos(lx)));
  }
  std::printf("polynomial sin/cos: worst %.3g ulp (sin), %.3g ulp (cos)\n", worst_s, worst_c);
  EXPECT_LE(worst_s, 1.5);
  EXPECT_LE(worst_c, 1.5);
  EXPECT_GT(worst_s + worst_c, 0.0);  // not exact everywhere: it is not long double's sin

  for (const double x : {std::nextafter(kSinCosPolyMax, 1.0), -1.0, 2.5, -40.0, 1e6,
                         std::numeric_limits<double>::infinity()}) {
    double s = 0.0, c = 0.0;
    sin_cos(x, s, c);
    if (std::isnan(std::sin(x))) {
      EXPECT_TRUE(std::isnan(s) && std::isnan(c)) << x;
    } else {
      EXPECT_EQ(s, std::sin(x)) << x;
      EXPECT_EQ(c, std::cos(x)) << x;
    }
  }
  double s = 0.0, c = 0.0;
  sin_cos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  sin_cos(0.0, s, c);
  EXPECT_TRUE(s == 0.0 && c == 1.0);
}

TEST(SinCos, QuarterTurnsReduceExactlyForBoxMuller) {
  // sin_cos_turn(u) = sin and cos of 2π·u for the 53-bit uniforms of NormalSource, against
  // long double's sin and cos of 2π·u formed in long double: the absolute error (what a
  // Box–Muller sample sees) within 2 ulp of 1, over [0, 1) and on both sides of every
  // eighth of a turn, where the reduction switches quarter.
  std::mt19937_64 rng(13);
  const long double two_pi = 6.283185307179586476925286766559L;
  double worst = 0.0;
  const auto check = [&](double u) {
    double s = 0.0, c = 0.0;
    sin_cos_turn(u, s, c);
    const long double a = two_pi * static_cast<long double>(u);
    const double es = static_cast<double>(std::abs(static_cast<long double>(s) - std::sin(a)));
    const double ec = static_cast<double>(std::abs(static_cast<long double>(c) - std::cos(a)));
    worst = std::max({worst, es, ec});
    EXPECT_LE(std::abs(s * s + c * c - 1.0), 4.0 * std::numeric_limits<double>::epsilon()) << u;
  };
  for (int k = 0; k < 40000; ++k) check(static_cast<double>(rng() >> 11U) * 0x1.0p-53);
  for (const double edge : {0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875}) {
    check(edge);
    if (edge > 0.0) check(std::nextafter(edge, 0.0));
    check(std::nextafter(edge, 1.0));
  }
  check(std::nextafter(1.0, 0.0));
  std::printf("quarter-turn sin/cos: worst absolute error %.3g\n", worst);
  EXPECT_LE(worst, 2.0 * std::numeric_limits<double>::epsilon());
  // the exact values at the quarter turns
  double s = 1.0, c = 0.0;
  sin_cos_turn(0.25, s, c);
  EXPECT_EQ(s, 1.0);
  EXPECT_EQ(c, 0.0);
  sin_cos_turn(0.5, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, -1.0);
  sin_cos_turn(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
}

}  // namespace
