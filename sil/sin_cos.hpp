// sin and cos for the simulator's hot paths: the plant's roll and pitch at every RK4 substep,
// the AHRS model's half angles, Box–Muller's angle. A pair from the polynomials below costs
// about 30 instructions, libm's sincos about 180 (callgrind, glibc 2.36), and the rig's roll
// and pitch stay well inside ±45°, where the polynomials serve. The results are as accurate
// as libm's to an ulp, not bit-equal to them: docs/sil.md, "Speed".
#pragma once

#include <cmath>

namespace lqdg::sil {

/// sin x and cos x. For |x| <= kSinCosPolyMax (π/4) from their Taylor polynomials, sin to
/// x¹⁷ and cos to x¹⁸ in Horner form: the first terms left out, x¹⁹/19! and x²⁰/20!, are
/// below 1e-19 there, a thousandth of an ulp, so what is left is the evaluation's rounding
/// (within 1.5 ulp of the true values; tests/sil/test_sin_cos.cpp against long double). Beyond,
/// or for NaN and ±inf, libm's sin and cos.
inline constexpr double kSinCosPolyMax = 0.7853981633974483;
inline void sin_cos(double x, double& s, double& c) {
  if (!(std::abs(x) <= kSinCosPolyMax)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  const double x2 = x * x;
  // sin x = x + x³·P(x²),  cos x = 1 − x²·(1/2 − x²·Q(x²)): the leading term added last
  const double p =
      -1.0 / 6.0 +
      x2 * (1.0 / 120.0 +
            x2 * (-1.0 / 5040.0 +
                  x2 * (1.0 / 362880.0 +
                        x2 * (-1.0 / 39916800.0 +
                              x2 * (1.0 / 6227020800.0 +
                                    x2 * (-1.0 / 1307674368000.0 +
                                          x2 * (1.0 / 355687428096000.0)))))));
  const double q =
      1.0 / 24.0 +
      x2 * (-1.0 / 720.0 +
            x2 * (1.0 / 40320.0 +
                  x2 * (-1.0 / 3628800.0 +
                        x2 * (1.0 / 479001600.0 +
                              x2 * (-1.0 / 87178291200.0 +
                                    x2 * (1.0 / 20922789888000.0 +
                                          x2 * (-1.0 / 6402373705728000.0)))))));
  s = x + x * x2 * p;
  c = 1.0 - x2 * (0.5 - x2 * q);
}

/// sin and cos of 2π·u for u in [0, 1) (Box–Muller's angle): the nearest quarter turn q/4 is
/// taken off exactly (u − q/4 is a multiple of u's ulp below 1/8 in magnitude, so the
/// subtraction is exact), the rest, 2π(u − q/4) in [−π/4, π/4], goes to the polynomials, and
/// the quarter turns are swaps and signs. One rounding in the reduced angle instead of
/// libm's sin(fl(2π·u)), whose argument is already off by up to 4e-16 near 2π.
inline void sin_cos_turn(double u, double& s, double& c) {
  // round(4u) half up: 4u is exact, and 4u + 0.5 rounds only at or above 4 (then q = 4)
  const int q = static_cast<int>(4.0 * u + 0.5);
  const double d = u - 0.25 * static_cast<double>(q);  // exact (Sterbenz for q >= 1)
  double sr = 0.0, cr = 0.0;
  sin_cos(6.283185307179586 * d, sr, cr);
  switch (q & 3) {
    case 0:
      s = sr;
      c = cr;
      break;
    case 1:
      s = cr;
      c = -sr;
      break;
    case 2:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
}

}  // namespace lqdg::sil
