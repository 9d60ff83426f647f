// Matrix exponential and exact zero-order-hold discretization, in static storage.
#pragma once

#include <Eigen/LU>

#include <array>
#include <cmath>
#include <limits>

#include "lqdg/design/linalg.hpp"

namespace lqdg {

namespace detail {

/// The degrees m of the diagonal [m/m] Padé approximants of e^x that the scaling-and-squaring
/// method uses, and θ_m: the largest ‖M‖₁ for which the approximant's backward error is at most
/// the unit roundoff. N. J. Higham, "The scaling and squaring method for the matrix exponential
/// revisited", SIAM J. Matrix Anal. Appl. 26(4) (2005) 1179–1193, Table 2.3 (double), and for
/// float the same bound at u = 2^-24, where m = 7 is the last degree worth its cost (the values
/// MATLAB's expm uses for single; recomputed from the backward-error series with mpmath for
/// this code: they agree to 9 digits, the double ones to 15). The rig's ZOH at 2 ms has
/// ‖M‖₁ ≈ 0.07: m = 5 in double, m = 3 in float, no squaring.
template <typename S>
struct PadeDegrees {  // double (a wider type would get double's accuracy, not its own)
  static constexpr int count = 5;
  static constexpr std::array<int, 5> degree{3, 5, 7, 9, 13};
  static constexpr std::array<double, 5> theta{1.495585217958292e-2, 2.539398330063230e-1,
                                               9.504178996162932e-1, 2.097847961257068e0,
                                               5.371920351148152e0};
};
template <>
struct PadeDegrees<float> {
  static constexpr int count = 3;
  static constexpr std::array<int, 3> degree{3, 5, 7};
  static constexpr std::array<double, 3> theta{4.258730016922831e-1, 1.880152677804762e0,
                                               3.925724783138660e0};
};

/// The degree m of the Padé approximant and the number s of squarings for ‖M‖₁ = norm1
/// (finite, ≥ 0): Higham (2005), Algorithm 2.3 — the smallest m with norm1 ≤ θ_m, else the
/// largest m and the smallest s with norm1 / 2^s ≤ θ_m.
struct PadeChoice {
  int degree = 3;
  int squarings = 0;
};
template <typename S>
PadeChoice pade_choice(S norm1) {
  using Deg = PadeDegrees<S>;
  const double norm = double(norm1);
  PadeChoice out;
  out.degree = Deg::degree[Deg::count - 1];
  for (std::size_t i = 0; i < std::size_t(Deg::count); ++i) {
    if (norm <= Deg::theta[i]) {
      out.degree = Deg::degree[i];
      return out;
    }
  }
  const double theta_max = Deg::theta[Deg::count - 1];
  int s = std::max(0, static_cast<int>(std::ceil(std::log2(norm / theta_max))));
  while (std::ldexp(norm, -s) > theta_max) ++s;  // log2's rounding, either way
  while (s > 0 && std::ldexp(norm, -(s - 1)) <= theta_max) --s;
  out.squarings = s;
  return out;
}

/// Coefficients b_0..b_m of the [m/m] Padé numerator p_m(x) = Σ b_j x^j (q_m(x) = p_m(−x)),
/// scaled as in Higham (2005) so that b_m = 1.
template <typename S>
const S* pade_coefficients(int m) {
  static constexpr S b3[] = {120, 60, 12, 1};
  static constexpr S b5[] = {30240, 15120, 3360, 420, 30, 1};
  static constexpr S b7[] = {17297280, 8648640, 1995840, 277200, 25200, 1512, 56, 1};
  static constexpr S b9[] = {S(17643225600.0), S(8821612800.0), S(2075673600.0),
                             S(302702400.0),   S(30270240.0),   S(2162160.0),
                             S(110880.0),      S(3960.0),       S(90.0),
                             S(1.0)};
  static constexpr S b13[] = {S(64764752532480000.0), S(32382376266240000.0),
                              S(7771770303897600.0),  S(1187353796428800.0),
                              S(129060195264000.0),   S(10559470521600.0),
                              S(670442572800.0),      S(33522128640.0),
                              S(1323241920.0),        S(40840800.0),
                              S(960960.0),            S(16380.0),
                              S(182.0),               S(1.0)};
  switch (m) {
    case 3: return b3;
    case 5: return b5;
    case 7: return b7;
    case 9: return b9;
    default: return b13;
  }
}

/// e^M for the block upper triangular M = [[F, G], [0, 0]] (F n×n, G n×k, k ≥ 0; k = 0 is a
/// plain square matrix), given and returned as its top n rows: T = [F, G] → [e^F, Γ G] with
/// Γ = ∫₀¹ e^{Fτ} dτ. The bottom rows of e^M are [0, I] and are not stored.
///
/// Scaling and squaring with the [m/m] Padé approximant, m and the scaling 2^-s chosen from
/// ‖M‖₁ = ‖T‖₁ as in Higham (2005), Algorithm 2.3: the smallest m ∈ {3, 5, 7, 9, 13} with
/// ‖M‖₁ ≤ θ_m, else m = 13 and the smallest s with ‖M/2^s‖₁ ≤ θ_13. p_m and q_m are evaluated
/// from even powers (U odd, V even part; q_m = V − U, p_m = V + U, r_m = q_m⁻¹ p_m).
///
/// Every polynomial in M is again [[X₁, X₂], [0, c I]], so only the top n rows are ever
/// formed: a product costs n·n·(n+k) instead of (n+k)³, and the solve is the n×n LU of
/// q_m's top-left block (X₁₂ = D₁₁⁻¹ (N₁₂ − D₁₂) = D₁₁⁻¹ · 2U₂). Allocates nothing.
template <typename Top>
Top exp_block_top(const Top& top) {
  using S = typename Top::Scalar;
  constexpr int NR = Top::RowsAtCompileTime;
  using Sq = BoundedMatrix<S, NR, NR, Top::MaxRowsAtCompileTime, Top::MaxRowsAtCompileTime>;
  const Eigen::Index n = top.rows(), t = top.cols(), k = t - n;
  Top out(n, t);
  if (n == 0) return out;
  const S norm = top.cwiseAbs().colwise().sum().maxCoeff();  // ‖M‖₁ (M's bottom rows are 0)
  if (!std::isfinite(norm)) {
    out.setConstant(std::numeric_limits<S>::quiet_NaN());
    return out;
  }
  const PadeChoice choice = pade_choice<S>(norm);
  const int m = choice.degree, s = choice.squarings;
  const Top a = s > 0 ? (top * std::ldexp(S(1), -s)).eval() : top;
  const S* b = pade_coefficients<S>(m);
  const auto left = [n](const Top& x) { return x.template leftCols<NR>(n); };

  // Even powers A², A⁴, ... (top rows): [X₁, X₂]·A^j has top rows X₁·top(A^j).
  Top a2 = left(a) * a;
  Top u(n, t), v(n, t);  // top rows of U − b_1 A ... built below; V without its b_0 I
  if (m <= 9) {
    Top w = b[3] * a2;  // U = A (b_1 I + w),  w = Σ_{j≥1} b_{2j+1} A^{2j}
    v = b[2] * a2;      // V = b_0 I + Σ_{j≥1} b_{2j} A^{2j}
    Top p = a2;
    for (int j = 2; 2 * j <= m - 1; ++j) {
      p = (left(a2) * p).eval();  // A^{2j}
      w += b[2 * j + 1] * p;
      v += b[2 * j] * p;
    }
    u = left(a) * w;
  } else {  // m = 13: U = A [A⁶(b13 A⁶ + b11 A⁴ + b9 A²) + b7 A⁶ + b5 A⁴ + b3 A²  + b1 I],
            //         V =    A⁶(b12 A⁶ + b10 A⁴ + b8 A²) + b6 A⁶ + b4 A⁴ + b2 A² + b0 I
    const Top a4 = left(a2) * a2;
    const Top a6 = left(a4) * a2;
    const Top wu = b[13] * a6 + b[11] * a4 + b[9] * a2;
    const Top wv = b[12] * a6 + b[10] * a4 + b[8] * a2;
    const Top w = left(a6) * wu + b[7] * a6 + b[5] * a4 + b[3] * a2;
    v = left(a6) * wv + b[6] * a6 + b[4] * a4 + b[2] * a2;
    u = left(a) * w;
  }
  u += b[1] * a;
  // q_m = V − U and p_m = V + U, both [[·, ·], [0, b_0 I]].
  Sq d = v.template leftCols<NR>(n) - u.template leftCols<NR>(n);
  Top rhs = v + u;
  for (Eigen::Index i = 0; i < n; ++i) {
    d(i, i) += b[0];
    rhs(i, i) += b[0];
  }
  if (k > 0) rhs.rightCols(k) = S(2) * u.rightCols(k);
  out = solve_columns(Eigen::PartialPivLU<Sq>(d), rhs);
  // Squaring: [[X₁, X₂], [0, I]]² = [[X₁², X₁X₂ + X₂], [0, I]].
  for (int i = 0; i < s; ++i) {
    Top sq = left(out) * out;
    if (k > 0) sq.rightCols(k) += out.rightCols(k);
    out = sq;
  }
  return out;
}

}  // namespace detail

/// e^M of a square matrix (fixed or bounded-dynamic size) by scaling and squaring with the
/// degree and scaling of Higham (2005), see detail::exp_block_top. Allocates nothing.
template <typename Mat>
Mat matrix_exponential(const Mat& m) {
  return detail::exp_block_top(m);
}

/// x' = A x + B u + E d held constant over one step dt  ->  x+ = Ad x + Bd u + Ed d, exactly:
/// exp([[A, B, E], [0, 0, 0]] dt) = [[Ad, Bd, Ed], [0, I, 0], [0, 0, I]] (Van Loan's block trick),
/// computed from its top n rows only (detail::exp_block_top).
template <typename S, int N, int M, int D>
struct DiscreteModel {
  typename Dims<S, N, M, D>::NN A;
  typename Dims<S, N, M, D>::NM B;
  typename Dims<S, N, M, D>::ND E;
};

template <typename S, int N, int M, int D>
DiscreteModel<S, N, M, D> discretize_zoh(const typename Dims<S, N, M, D>::NN& a,
                                         const typename Dims<S, N, M, D>::NM& b,
                                         const typename Dims<S, N, M, D>::ND& e, S dt) {
  using Dm = Dims<S, N, M, D>;
  constexpr int T = detail::add(N, Dm::MD);
  constexpr int MaxT = Dm::MaxN + Dm::MaxMD;
  using Top = BoundedMatrix<S, N, T, Dm::MaxN, MaxT>;
  const Eigen::Index n = a.rows(), m = b.cols(), d = e.cols(), t = n + m + d;
  Top top(n, t);
  top.leftCols(n) = a * dt;
  top.block(0, n, n, m) = b * dt;
  if constexpr (D != 0) {
    if (d > 0) top.block(0, n + m, n, d) = e * dt;
  }
  const Top phi = detail::exp_block_top(top);
  DiscreteModel<S, N, M, D> out;
  out.A = phi.leftCols(n);
  out.B = phi.block(0, n, n, m);
  out.E.setZero(n, d);
  if constexpr (D != 0) {
    if (d > 0) out.E = phi.block(0, n + m, n, d);
  }
  return out;
}

}  // namespace lqdg
