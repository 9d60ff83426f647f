// Structural existence checks for Riccati problems: stabilizability of (A, B) and
// detectability of (Q, A), decided on the uncontrollable part of A.
//
// Method: the controllable subspace is grown as an orthonormal Krylov basis,
// V_{k+1} = orth([V_k, A V_k]) with V_0 = orth(B), each step a column-pivoted Householder QR
// with a rank decision (the orthogonal "staircase" idea of P. Van Dooren, "The generalized
// eigenstructure problem in linear system theory", IEEE TAC 26 (1981), and C. C. Paige,
// "Properties of numerical algorithms related to computing controllability", IEEE TAC 26
// (1981)). With W an orthonormal basis of the complement, the uncontrollable dynamics are
// A_u = W' A W; the pair is stabilizable iff every eigenvalue of A_u is stable. Unlike a PBH
// rank test at computed eigenvalues this stays reliable for repeated, defective eigenvalues
// such as the stacked integrators of the paper's 4-state augmentation (four at z = 1).
// Detectability of (Q, A) is stabilizability of (A', Q): range(Q) = range(C') for Q = C'C.
#pragma once

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <array>
#include <type_traits>

#include "lqdg/design/linalg.hpp"
#include "lqdg/design/status.hpp"

namespace lqdg {

enum class TimeDomain : unsigned char { discrete, continuous };

/// Result of a structural test: `ok`, the dimension of the reachable subspace, and the worst
/// uncontrollable eigenvalue (largest modulus in discrete time, largest real part otherwise).
template <typename S>
struct StructureCheck {
  bool ok = true;
  int reachable_dim = 0;
  std::complex<S> worst_mode{0, 0};
};

namespace detail {

/// Eigenvalues of a square matrix (at most kMaxStates), in the shared work storage.
template <typename S>
bool eigenvalues(const WorkSquare<S>& m, WorkCVector<S>& out) {
  Eigen::EigenSolver<WorkSquare<S>> es(m, /*computeEigenvectors=*/false);
  out = es.eigenvalues();
  return es.info() == Eigen::Success;
}

/// Smallest eigenvalue of a symmetric matrix (at most kMaxStates).
template <typename S>
S min_symmetric_eigenvalue(const WorkSquare<S>& m) {
  if (m.rows() == 0) return std::numeric_limits<S>::infinity();
  return Eigen::SelfAdjointEigenSolver<WorkSquare<S>>(m, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .minCoeff();
}

template <typename S>
StructureCheck<S> stabilizable_work(const WorkSquare<S>& a, const WorkMatrix<S>& b,
                                    TimeDomain time) {
  using Qr = Eigen::ColPivHouseholderQR<WorkMatrix<S>>;
  StructureCheck<S> out;
  const Eigen::Index n = a.rows();
  if (n == 0) return out;
  const S eps = std::numeric_limits<S>::epsilon();
  const S norm_a = std::max(S(1), a.cwiseAbs().rowwise().sum().maxCoeff());
  const S rank_tol = std::pow(eps, S(0.75)) * norm_a;

  // V_0 = orth(B). Columns of B are scaled to unit norm first so that the rank decision does
  // not depend on the units of the inputs (a weak actuator is still an actuator).
  WorkMatrix<S> k(n, b.cols());
  for (Eigen::Index j = 0; j < b.cols(); ++j) {
    const S cn = b.col(j).norm();
    k.col(j) = cn > S(0) ? (b.col(j) / cn).eval() : b.col(j).eval();
  }
  // Orthonormal basis of range(K): the first r columns of Q of K P = Q R, r = #|R_ii| > tol.
  WorkSquare<S> u = WorkSquare<S>::Identity(n, n);
  const auto orth = [&](const WorkMatrix<S>& km) {
    Qr qr(km);
    Eigen::Index rank = 0;
    const Eigen::Index diag = std::min(km.rows(), km.cols());
    while (rank < diag && std::abs(qr.matrixQR()(rank, rank)) > rank_tol) ++rank;
    u = qr.householderQ();
    return rank;
  };
  Eigen::Index r = b.cols() > 0 ? orth(k) : 0;
  while (r > 0 && r < n) {
    WorkMatrix<S> grow(n, 2 * r);
    grow.leftCols(r) = u.leftCols(r);
    grow.rightCols(r) = a * u.leftCols(r);
    const Eigen::Index r2 = orth(grow);
    if (r2 <= r) break;
    r = r2;
  }
  out.reachable_dim = static_cast<int>(r);
  if (r >= n) return out;

  const Eigen::Index nu = n - r;
  const WorkSquare<S> au = u.rightCols(nu).transpose() * a * u.rightCols(nu);
  WorkCVector<S> ev;
  eigenvalues(au, ev);
  const S stab_tol = std::sqrt(eps);
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    const std::complex<S> z = ev(i);
    const bool unstable = time == TimeDomain::discrete ? std::abs(z) >= S(1) - stab_tol
                                                       : z.real() >= -stab_tol * norm_a;
    const bool worse = time == TimeDomain::discrete ? std::abs(z) > std::abs(out.worst_mode)
                                                    : z.real() > out.worst_mode.real();
    if (i == 0 || worse) out.worst_mode = z;
    if (unstable) out.ok = false;
  }
  return out;
}

}  // namespace detail

/// Stabilizability of (A, B): every mode of A that B cannot move is stable
/// (|z| < 1 - tol in discrete time, Re s < -tol |A| in continuous time).
template <typename MatA, typename MatB>
StructureCheck<typename MatA::Scalar> check_stabilizable(const MatA& a, const MatB& b,
                                                         TimeDomain time) {
  using S = typename MatA::Scalar;
  return detail::stabilizable_work<S>(WorkSquare<S>(a), WorkMatrix<S>(b), time);
}

/// Detectability of (Q, A) for a symmetric positive semidefinite Q.
template <typename MatA, typename MatQ>
StructureCheck<typename MatA::Scalar> check_detectable(const MatQ& q, const MatA& a,
                                                       TimeDomain time) {
  using S = typename MatA::Scalar;
  return detail::stabilizable_work<S>(WorkSquare<S>(a.transpose()), WorkMatrix<S>(q), time);
}

/// Stability measure of a closed loop, with its eigenvalues:
/// discrete: max |z| (stable iff < 1); continuous: max Re s (stable iff < 0).
template <typename Mat, typename CVec>
typename Mat::Scalar stability_measure(const Mat& acl, TimeDomain time, CVec& eigenvalues) {
  using S = typename Mat::Scalar;
  WorkCVector<S> ev;
  const bool ok = detail::eigenvalues<S>(WorkSquare<S>(acl), ev);
  eigenvalues = ev;
  S worst = time == TimeDomain::discrete ? S(0) : -std::numeric_limits<S>::infinity();
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    const std::complex<S> z = ev(i);
    worst = std::max(worst, time == TimeDomain::discrete ? std::abs(z) : z.real());
  }
  if (!ok) worst = std::numeric_limits<S>::infinity();
  return worst;
}

/// The same measure without keeping the eigenvalues.
template <typename Mat>
typename Mat::Scalar stability_measure(const Mat& acl, TimeDomain time) {
  WorkCVector<typename Mat::Scalar> ev;
  return stability_measure(acl, time, ev);
}

namespace detail {

/// The margin the solvers demand of a closed loop: discrete time every |z| < 1 − √ε,
/// continuous time every Re s < −√ε (riccati.hpp, finish_solution).
template <typename S>
S stability_margin() {
  return std::sqrt(std::numeric_limits<S>::epsilon());
}

/// Jury's stability test of a monic real polynomial z^n + a[n−1] z^(n−1) + ... + a[0],
/// n <= 3, in the closed form of its table's conditions: true iff every root lies strictly
/// inside the unit circle.
///   n = 1:  |a0| < 1
///   n = 2:  |a0| < 1,  p(1) = 1 + a1 + a0 > 0,  p(−1) = 1 − a1 + a0 > 0
///           (the stability triangle)
///   n = 3:  p(1) = 1 + a2 + a1 + a0 > 0,  −p(−1) = 1 − a2 + a1 − a0 > 0,  |a0| < 1,
///           1 − a0² > |a1 − a0 a2|  (the first reduction of the table, |b0| > |b2|)
/// E. I. Jury, "Theory and Application of the z-Transform Method", Wiley 1964; K. J. Åström
/// and B. Wittenmark, "Computer-Controlled Systems", 3rd ed., Prentice Hall 1997, §3.2
/// (Jury's stability criterion, with the second-order stability triangle). Written out
/// rather than as the table's recursion because each condition is then a sum of a few terms:
/// the recursion multiplies a small leading coefficient into the next row, and near a double
/// root on the circle it lost five more digits than these (the near-threshold experiment of
/// tests/design/test_structure.cpp, run on it before it was replaced).
/// Every comparison is strict and a NaN fails it, so a non-finite polynomial is refused.
template <typename W>
bool jury_stable(const std::array<W, 4>& a, int n) {
  if (!(std::abs(a[0]) < W(1))) return false;
  if (n == 1) return true;
  if (n == 2) return W(1) + a[1] + a[0] > W(0) && W(1) - a[1] + a[0] > W(0);
  return W(1) + a[2] + a[1] + a[0] > W(0) && W(1) - a[2] + a[1] - a[0] > W(0) &&
         W(1) - a[0] * a[0] > std::abs(a[1] - a[0] * a[2]);
}

/// The characteristic polynomial det(zI − m) = z^n + a[n−1] z^(n−1) + ... + a[0] of a square
/// matrix with n <= 3 (trace, principal 2×2 minors, determinant), in the working type W.
template <typename W, typename Derived>
std::array<W, 4> characteristic_polynomial(const Eigen::MatrixBase<Derived>& mat) {
  const Eigen::Index n = mat.rows();
  const auto m = [&mat](Eigen::Index i, Eigen::Index j) { return W(mat(i, j)); };
  std::array<W, 4> a{};
  a[static_cast<std::size_t>(n)] = W(1);
  if (n == 1) {
    a[0] = -m(0, 0);
  } else if (n == 2) {
    a[1] = -(m(0, 0) + m(1, 1));
    a[0] = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
  } else if (n == 3) {
    a[2] = -(m(0, 0) + m(1, 1) + m(2, 2));
    a[1] = (m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0)) + (m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0)) +
           (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1));
    a[0] = -(m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
             m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
             m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0)));
  }
  return a;
}

/// Whether every root of the monic degree-n polynomial a lies in |z| < radius: Jury's test on
/// p(radius·w)/radius^n, whose coefficients are a[k] / radius^(n−k).
template <typename W>
bool roots_inside(std::array<W, 4> a, int n, W radius) {
  const W rho = W(1) / radius;
  W scale = rho;
  for (int k = n - 1; k >= 0; --k) {
    a[static_cast<std::size_t>(k)] *= scale;
    scale *= rho;
  }
  return jury_stable(a, n);
}

/// The relative half-width of the band around the threshold in which schur_stable hands the
/// decision to the eigenvalues (see there): wide against the rounding of both methods.
template <typename S>
double jury_band() {
  return sizeof(S) < sizeof(double) ? 1e-4 : 1e-6;
}

/// Whether every eigenvalue z of the square matrix m has |z| < 1 − margin: the discrete-time
/// closed-loop test of the solvers (riccati.hpp, finish_solution), which used to compute the
/// eigenvalues and compare the spectral radius (stability_measure) with 1 − margin.
///
/// For n <= 3 the characteristic polynomial is formed and Jury's test asks whether its roots
/// lie inside the circle of radius r(1 − η), r = 1 − margin, η = jury_band<S>(): if so, the
/// loop is stable; if they do not all lie inside r(1 + η), it is not. Only a spectral radius
/// within r(1 ± η) — a closed-loop time constant of more than 1/η loop periods — falls back to
/// the eigenvalues and the old comparison. The decisions are therefore the old ones whenever
/// both the eigenvalue solver and the polynomial are accurate to better than η, which is
/// rounding-level for simple eigenvalues and about ε^(1/2) for a defective one (1e-8 in double),
/// far inside η = 1e-6. Float matrices are tested in double (their products are then nearly
/// exact), where the eigenvalue solver's own rounding is the larger (up to 1e-5 for simple, 1e-3
/// for defective eigenvalues), hence η = 1e-4. Larger matrices take the eigenvalues (the
/// closed-form coefficients are only good for small n). tests/design/test_structure.cpp
/// measures both methods against long-double eigenvalues near the threshold, and
/// docs/design-math.md ("Closed-loop stability without eigenvalues") gives the figures.
template <typename Derived>
bool schur_stable(const Eigen::MatrixBase<Derived>& m, typename Derived::Scalar margin) {
  using S = typename Derived::Scalar;
  using W = std::conditional_t<(sizeof(S) < sizeof(double)), double, S>;
  const Eigen::Index n = m.rows();
  const auto by_eigenvalues = [&] {
    return stability_measure(m.derived(), TimeDomain::discrete) < S(1) - margin;
  };
  if (n == 0) return true;
  if (n > 3) return by_eigenvalues();
  const std::array<W, 4> a = characteristic_polynomial<W>(m);
  const int deg = static_cast<int>(n);
  const W r = W(1) - W(margin), eta = W(jury_band<S>());
  if (roots_inside(a, deg, r * (W(1) - eta))) return true;
  if (!roots_inside(a, deg, r * (W(1) + eta))) return false;
  return by_eigenvalues();
}

}  // namespace detail

}  // namespace lqdg
