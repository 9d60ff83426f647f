// Matrix exponential and exact zero-order-hold discretization, in static storage.
#pragma once

#include <Eigen/LU>

#include "lqdg/design/linalg.hpp"

namespace lqdg {

/// e^M by scaling and squaring with the diagonal (6,6) Padé approximant:
/// Golub & Van Loan, "Matrix Computations", 3rd ed., Algorithm 11.3.1 (after Moler & Van Loan,
/// "Nineteen dubious ways to compute the exponential of a matrix", SIAM Review 20, 1978).
/// M is scaled by 2^-j so that ||M/2^j||_inf <= 1/2, where the q = 6 approximant's relative
/// error bound is 2^(3-2q) (q!)^2 / ((2q)! (2q+1)!) ≈ 3.4e-16, then squared back j times.
/// Works for fixed and bounded-dynamic square matrices; allocates nothing.
template <typename Mat>
Mat matrix_exponential(const Mat& m) {
  using S = typename Mat::Scalar;
  const Eigen::Index n = m.rows();
  const S norm = n > 0 ? m.cwiseAbs().rowwise().sum().maxCoeff() : S(0);
  int j = 0;
  if (norm > S(0.5)) j = std::max(0, 1 + static_cast<int>(std::floor(std::log2(norm / S(0.5)))));
  const Mat a = m * std::ldexp(S(1), -j);
  constexpr int q = 6;
  Mat x = a;
  S c = S(0.5);
  Mat num = Mat::Identity(n, n) + c * a;
  Mat den = Mat::Identity(n, n) - c * a;
  bool positive = true;
  for (int k = 2; k <= q; ++k) {
    c = c * S(q - k + 1) / S(k * (2 * q - k + 1));
    x = a * x;
    num += c * x;
    if (positive) den += c * x; else den -= c * x;
    positive = !positive;
  }
  Mat f = Eigen::PartialPivLU<Mat>(den).solve(num);
  for (int k = 0; k < j; ++k) f = f * f;
  return f;
}

/// x' = A x + B u + E d held constant over one step dt  ->  x+ = Ad x + Bd u + Ed d, exactly:
/// exp([[A, B, E], [0, 0, 0]] dt) = [[Ad, Bd, Ed], [0, I, 0], [0, 0, I]] (Van Loan's block trick).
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
  using Big = BoundedMatrix<S, T, T, MaxT, MaxT>;
  const Eigen::Index n = a.rows(), m = b.cols(), d = e.cols(), t = n + m + d;
  Big big = Big::Zero(t, t);
  big.topLeftCorner(n, n) = a * dt;
  big.block(0, n, n, m) = b * dt;
  if constexpr (D != 0) {
    if (d > 0) big.block(0, n + m, n, d) = e * dt;
  }
  const Big phi = matrix_exponential(big);
  DiscreteModel<S, N, M, D> out;
  out.A = phi.topLeftCorner(n, n);
  out.B = phi.block(0, n, n, m);
  out.E.setZero(n, d);
  if constexpr (D != 0) {
    if (d > 0) out.E = phi.block(0, n + m, n, d);
  }
  return out;
}

}  // namespace lqdg
