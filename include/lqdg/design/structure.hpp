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

/// Jury's stability test (the Schur–Cohn reduction) of a real polynomial
/// a[n] z^n + ... + a[1] z + a[0] with a[n] > 0, n <= 3: true iff every root lies strictly
/// inside the unit circle.
///
/// E. I. Jury, "Theory and Application of the z-Transform Method", Wiley 1964; in the form of
/// K. J. Åström and B. Wittenmark, "Computer-Controlled Systems", 3rd ed. (1997), §3.2
/// (Jury's stability criterion): each row of Jury's table is the previous one minus the
/// reflection α = a[0]/a[n] times the previous one reversed, and with a[n] > 0 every root is
/// inside the unit circle iff the leading coefficient stays positive in every row, i.e.
/// |a[0]| < a[n] at every reduction. Here the rows are kept unnormalized (multiplied by
/// a[n] > 0), so a reduction is q[j] = a[n] a[j+1] − a[0] a[n−1−j] with no division, and the
/// leading coefficient of the next row is a[n]² − a[0]². Every comparison is strict and a NaN
/// fails it, so a non-finite polynomial is refused.
template <typename S>
bool jury_stable(std::array<S, 4> a, int n) {
  for (int deg = n; deg >= 1; --deg) {
    const S lead = a[static_cast<std::size_t>(deg)], a0 = a[0];
    if (!(std::abs(a0) < lead)) return false;
    std::array<S, 4> q{};
    for (int j = 0; j < deg; ++j)
      q[static_cast<std::size_t>(j)] = lead * a[static_cast<std::size_t>(j + 1)] -
                                       a0 * a[static_cast<std::size_t>(deg - 1 - j)];
    a = q;  // q[deg − 1] = lead² − a0² > 0
  }
  return true;
}

/// Whether every eigenvalue z of the square matrix m has |z| < 1 − margin: the discrete-time
/// closed-loop test of the solvers, made without computing eigenvalues for n <= 3.
///
/// For n <= 3 the characteristic polynomial det(zI − m) is formed from the trace, the
/// principal 2×2 minors and the determinant, its roots are scaled by ρ = 1/(1 − margin)
/// (p(z) → p(z/ρ)·ρ^n, i.e. a[k] ← a[k] ρ^(n−k)), and Jury's test asks whether they are inside
/// the unit circle. Larger matrices fall back to the eigenvalues (the closed-form
/// coefficients, and the polynomial's conditioning, are only good for small n).
///
/// Agreement with the eigenvalue test it replaces (stability_measure(m) < 1 − margin): both
/// are exact in exact arithmetic; in floating point they can differ only when the spectral
/// radius is within the rounding of the eigenvalues themselves of the threshold 1 − margin
/// (about ε·cond for a simple eigenvalue, ε^(1/k) for a k-fold defective one), where neither
/// decision is better founded than the other. tests/design/test_structure.cpp measures that
/// band (docs/design-math.md, "Closed-loop stability without eigenvalues").
template <typename Derived>
bool schur_stable(const Eigen::MatrixBase<Derived>& m, typename Derived::Scalar margin) {
  using S = typename Derived::Scalar;
  const Eigen::Index n = m.rows();
  if (n == 0) return true;
  if (n <= 3) {
    std::array<S, 4> a{};
    a[static_cast<std::size_t>(n)] = S(1);
    if (n == 1) {
      a[0] = -m(0, 0);
    } else if (n == 2) {
      a[1] = -(m(0, 0) + m(1, 1));
      a[0] = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
    } else {
      a[2] = -(m(0, 0) + m(1, 1) + m(2, 2));
      a[1] = (m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0)) + (m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0)) +
             (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1));
      a[0] = -(m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
               m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
               m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0)));
    }
    const S rho = S(1) / (S(1) - margin);
    S scale = rho;
    for (Eigen::Index k = n - 1; k >= 0; --k) {
      a[static_cast<std::size_t>(k)] *= scale;
      scale *= rho;
    }
    return jury_stable(a, static_cast<int>(n));
  }
  if constexpr (Derived::RowsAtCompileTime == Eigen::Dynamic ||
                Derived::RowsAtCompileTime > 3) {
    return stability_measure(WorkSquare<S>(m), TimeDomain::discrete) < S(1) - margin;
  }
  return false;  // not reached: a fixed size <= 3 took the branch above
}

}  // namespace detail

}  // namespace lqdg
