// Matrix types of the control core: fixed-size where the dimension is known at compile time,
// and *bounded* dynamic size (Eigen::Dynamic with a compile-time maximum) where it is not.
//
// Both kinds live entirely in static storage: an Eigen matrix with MaxRows/MaxCols set keeps
// its coefficients in a fixed array and never touches the heap, so one solver template serves
// the flight path (e.g. 3 states, 1 input, 1 disturbance, all fixed) and the design tools
// (dimensions read from JSON, up to kMaxStates x kMaxInputs x kMaxDisturbances) alike.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

namespace lqdg {

inline constexpr int kMaxStates = 12;        ///< largest state dimension the solvers accept
inline constexpr int kMaxInputs = 4;         ///< largest number of control inputs
inline constexpr int kMaxDisturbances = 4;   ///< largest number of disturbance channels

inline constexpr int Dyn = Eigen::Dynamic;

namespace detail {
/// Compile-time bound of a dimension: the dimension itself if fixed, else `max_if_dynamic`.
constexpr int bound(int n, int max_if_dynamic) { return n == Dyn ? max_if_dynamic : n; }
/// Sum of two dimensions (Dynamic if either is).
constexpr int add(int a, int b) { return (a == Dyn || b == Dyn) ? Dyn : a + b; }
/// Eigen's storage-order rule: a matrix that can only be one row must be row-major.
constexpr int order(int max_rows, int max_cols) {
  return (max_rows == 1 && max_cols != 1) ? Eigen::RowMajor : Eigen::ColMajor;
}
}  // namespace detail

/// R x C matrix whose dynamic dimensions are bounded by MaxR x MaxC (static storage).
template <typename S, int R, int C, int MaxR, int MaxC>
using BoundedMatrix = Eigen::Matrix<S, R, C, detail::order(MaxR, MaxC) | Eigen::AutoAlign, MaxR, MaxC>;

/// Work storage of the heavy decompositions (eigenvalues, rank-revealing QR, the Hamiltonian's
/// sign function). Every problem size is copied into these few bounded types, so a translation
/// unit instantiates Eigen's EigenSolver or QR once per scalar type, not once per (N, M, D):
/// that keeps compile times sane, and costs a copy of at most 12x12 numbers at design time.
template <typename S>
using WorkMatrix = BoundedMatrix<S, Dyn, Dyn, kMaxStates, 2 * kMaxStates>;
template <typename S>
using WorkSquare = BoundedMatrix<S, Dyn, Dyn, kMaxStates, kMaxStates>;
template <typename S>
using WorkCVector = BoundedMatrix<std::complex<S>, Dyn, 1, kMaxStates, 1>;

/// The matrix types of a problem with N states, M inputs and D disturbance channels (each a
/// fixed number or Dyn). D may be 0: a plain LQR problem is a game without a disturbance.
template <typename S, int N, int M, int D>
struct Dims {
  static constexpr int MaxN = detail::bound(N, kMaxStates);
  static constexpr int MaxM = detail::bound(M, kMaxInputs);
  static constexpr int MaxD = detail::bound(D, kMaxDisturbances);
  static constexpr int MD = detail::add(M, D);  ///< columns of B~ = [B E]
  static constexpr int MaxMD = MaxM + MaxD;

  using NN = BoundedMatrix<S, N, N, MaxN, MaxN>;
  using NM = BoundedMatrix<S, N, M, MaxN, MaxM>;
  using ND = BoundedMatrix<S, N, D, MaxN, MaxD>;
  using MM = BoundedMatrix<S, M, M, MaxM, MaxM>;
  using DD = BoundedMatrix<S, D, D, MaxD, MaxD>;
  using MN = BoundedMatrix<S, M, N, MaxM, MaxN>;
  using DN = BoundedMatrix<S, D, N, MaxD, MaxN>;
  using NMD = BoundedMatrix<S, N, MD, MaxN, MaxMD>;
  using MDMD = BoundedMatrix<S, MD, MD, MaxMD, MaxMD>;
  using MDN = BoundedMatrix<S, MD, N, MaxMD, MaxN>;
  using CVecN = BoundedMatrix<std::complex<S>, N, 1, MaxN, 1>;
};

/// dec⁻¹ b for a factorization `dec` (PartialPivLU, LLT, ...), one column of b at a time.
/// Eigen solves a right-hand side of several columns with its blocked triangular solver (TRSM,
/// with packing into aligned panels), which for the <= 12x12 systems of the design code costs
/// many times the arithmetic: in the rig-axis synthesis the doubling iteration's two 3x3 solves
/// per step were half of all instructions. A single column of a fixed-size system is solved by
/// unrolled substitution instead, a bounded-dynamic one by Eigen's vector solver; the
/// arithmetic is the same substitution, so the results agree to rounding.
template <typename Dec, typename Rhs>
typename Rhs::PlainObject solve_columns(const Dec& dec, const Eigen::MatrixBase<Rhs>& b) {
  typename Rhs::PlainObject x(b.rows(), b.cols());
  for (Eigen::Index j = 0; j < b.cols(); ++j) x.col(j) = dec.solve(b.col(j));
  return x;
}

/// True when every coefficient is finite (no NaN, no inf).
template <typename Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j))) return false;
  return true;
}

/// max_ij |m_ij - m_ji| / max(1, max |m_ij|): 0 for an exactly symmetric matrix.
template <typename Derived>
typename Derived::Scalar asymmetry(const Eigen::MatrixBase<Derived>& m) {
  using S = typename Derived::Scalar;
  const S scale = std::max(S(1), m.cwiseAbs().maxCoeff());
  return (m - m.transpose()).cwiseAbs().maxCoeff() / scale;
}

}  // namespace lqdg
