// Riccati solvers for LQR and the zero-sum LQ differential game (LQIR-DG), discrete and
// continuous time, with every existence condition checked rather than assumed.
//
// Problem (discrete):  x+ = A x + B u + E d,  J = Σ x'Qx + u'Ru − d'R_d d,  min_u max_d J.
// With B~ = [B E] and R~ = diag(R, −R_d) the game is one Riccati equation (see
// docs/design-math.md §4 and docs/references.md §7 The discrete game):
//   P = Q + A'PA − A'PB~ (R~ + B~'PB~)^-1 B~'PA,   [K; −K_d] = (R~ + B~'PB~)^-1 B~'PA,
//   u = −K x, worst-case disturbance d = K_d x.
// A plain LQR problem is the same thing with no disturbance channel (D = 0).
//
// Continuous time:  A'P + PA − P (B R^-1 B' − E R_d^-1 E') P + Q = 0,
//   K = R^-1 B'P, K_d = R_d^-1 E'P.
//
// Numerical methods:
//  * discrete: the structure-preserving doubling algorithm (SDA) of E. K.-W. Chu, H.-Y. Fan,
//    W.-W. Lin, C.-S. Wang, "Structure-preserving algorithms for periodic discrete-time
//    algebraic Riccati equations", Int. J. Control 77(8) (2004) 767–788 (the same iteration
//    WPILib's DARE uses; its continuous-time sibling is Chu, Fan, Lin, Linear Algebra Appl.
//    396 (2005) 55–80). With G = B R^-1 B' − E R_d^-1 E' (indefinite for a game) and H = Q:
//        W_k = I + G_k H_k,
//        A_{k+1} = A_k W_k^-1 A_k,  G_{k+1} = G_k + A_k W_k^-1 G_k A_k',
//        H_{k+1} = H_k + A_k' H_k W_k^-1 A_k,     H_k -> P (quadratically).
//    It converges to the stabilizing solution, the one for which (I + G P)^-1 A =
//    A − B K + E K_d is Schur.
//  * continuous: the matrix sign function of the Hamiltonian Z = [[A, −G], [−Q, −A']] by
//    Newton's iteration with determinant scaling (J. D. Roberts, "Linear model reduction and
//    solution of the algebraic Riccati equation by use of the sign function", Int. J. Control
//    32 (1980); R. Byers, "Solving the algebraic Riccati equation with the matrix sign
//    function", Linear Algebra Appl. 85 (1987) 267–279). The stable invariant subspace
//    [I; P] is the null space of sign(Z) + I, which gives P by least squares.
//
// Checks (each failure is its own Status with a message saying what to change):
//  input shapes/symmetry/definiteness → convergence → closed loop A − BK + EK_d stable and
//  controller-alone loop A − BK stable → saddle point (discrete: R_d − E'PE > 0; continuous:
//  P ⪰ 0) → residual → detectability. Whenever convergence or stability fails, the cause is
//  diagnosed in the order stabilizability of (A, B), detectability of (Q, A), and (for a game)
//  the saddle point, so the reported status is the most fundamental one. For a game, a failed
//  iteration or an unstable loop of a stabilizable, detectable problem therefore reads
//  no_saddle_point: R_d is then below its admissible bound (lqdg-design gamma).
// The structural tests (structure.hpp) run on every call for the conditions that the solution
// itself cannot prove: detectability is skipped only when Q is positive definite, and
// stabilizability is proven by the stabilizing gain that passed the closed-loop check.
//
// Everything here works on fixed-size and bounded-dynamic Eigen matrices (linalg.hpp) and
// allocates nothing; it runs at start-up on the target or in the design tools.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include "lqdg/design/expm.hpp"
#include "lqdg/design/linalg.hpp"
#include "lqdg/design/status.hpp"
#include "lqdg/design/structure.hpp"

namespace lqdg {

/// One Riccati design problem. D = 0 (or E with no columns) is plain LQR.
template <typename S, int N, int M, int D>
struct RiccatiProblem {
  using Dm = Dims<S, N, M, D>;
  typename Dm::NN A;
  typename Dm::NM B;
  typename Dm::ND E;
  typename Dm::NN Q;
  typename Dm::MM R;
  typename Dm::DD Rd;

  [[nodiscard]] bool is_game() const { return E.cols() > 0; }
};

template <typename S, int N, int M>
using LqrProblem = RiccatiProblem<S, N, M, 0>;

template <typename S>
struct SolveOptions {
  int max_iterations = 100;
  /// Convergence: relative change of the iterate (SDA: P; sign function: Z) per step.
  S tolerance = S(100) * std::numeric_limits<S>::epsilon();
  /// Accepted relative Riccati residual ||Res||_F / max(1, ||P||_F).
  S residual_tolerance = std::sqrt(std::numeric_limits<S>::epsilon());
};

template <typename S, int N, int M, int D>
struct RiccatiSolution {
  using Dm = Dims<S, N, M, D>;
  Status status = Status::ok;
  Message message;
  typename Dm::NN P;
  typename Dm::MN K;   ///< u = −K x
  typename Dm::DN Kd;  ///< worst-case disturbance d = K_d x (empty for LQR)
  /// The game's closed loop A − BK + EK_d (A − BK for LQR), and A − BK: the controller alone
  /// against a disturbance-free plant. Set once the gains are formed (has_loops).
  typename Dm::NN closed_loop;
  typename Dm::NN controller_loop;
  bool has_loops = false;
  /// Discrete game: λ_min(R_d − E'PE) (> 0 ⇔ saddle point). Continuous game: λ_min(P) (≥ 0).
  /// NaN for LQR.
  S saddle_margin = std::numeric_limits<S>::quiet_NaN();
  S residual = std::numeric_limits<S>::quiet_NaN();  ///< relative Riccati residual
  int iterations = 0;

  [[nodiscard]] bool ok() const { return status == Status::ok; }

  /// Eigenvalues of closed_loop and of controller_loop, computed when asked for: the solver
  /// decides stability without them (detail::schur_stable), so a synthesis that only needs the
  /// gains does not pay for two eigenvalue problems. NaN when the solve stopped before the
  /// gains were formed.
  [[nodiscard]] typename Dm::CVecN closed_loop_eigenvalues() const {
    return loop_eigenvalues(closed_loop);
  }
  [[nodiscard]] typename Dm::CVecN controller_eigenvalues() const {
    return loop_eigenvalues(controller_loop);
  }

 private:
  typename Dm::CVecN loop_eigenvalues(const typename Dm::NN& loop) const {
    const Eigen::Index n = P.rows();
    const S nan = std::numeric_limits<S>::quiet_NaN();
    typename Dm::CVecN out = Dm::CVecN::Constant(n, std::complex<S>(nan, nan));
    if (!has_loops) return out;
    WorkCVector<S> ev;
    if (detail::eigenvalues<S>(WorkSquare<S>(loop), ev)) out = ev;
    return out;
  }
};

namespace detail {

template <typename S>
S frobenius_rel_change(S diff, S ref) {
  return diff / std::max(ref, std::numeric_limits<S>::min());
}

/// Shape, finiteness, symmetry and definiteness of the inputs.
template <typename S, int N, int M, int D>
Status validate_problem(const RiccatiProblem<S, N, M, D>& p, Message& msg) {
  const Eigen::Index n = p.A.rows(), m = p.B.cols(), d = p.E.cols();
  if (n < 1 || n > kMaxStates || p.A.cols() != n) {
    msg.set("A must be square with 1..%d rows; got %ldx%ld", kMaxStates, long(p.A.rows()),
            long(p.A.cols()));
    return Status::invalid_input;
  }
  if (m < 1 || m > kMaxInputs || p.B.rows() != n) {
    msg.set("B must be %ldxM with 1 <= M <= %d; got %ldx%ld", long(n), kMaxInputs,
            long(p.B.rows()), long(p.B.cols()));
    return Status::invalid_input;
  }
  if (d > kMaxDisturbances || (d > 0 && p.E.rows() != n)) {
    msg.set("E must be %ldxD with D <= %d; got %ldx%ld", long(n), kMaxDisturbances,
            long(p.E.rows()), long(p.E.cols()));
    return Status::invalid_input;
  }
  if (p.Q.rows() != n || p.Q.cols() != n) {
    msg.set("Q must be %ldx%ld; got %ldx%ld", long(n), long(n), long(p.Q.rows()),
            long(p.Q.cols()));
    return Status::invalid_input;
  }
  if (p.R.rows() != m || p.R.cols() != m) {
    msg.set("R must be %ldx%ld; got %ldx%ld", long(m), long(m), long(p.R.rows()),
            long(p.R.cols()));
    return Status::invalid_input;
  }
  if (d > 0 && (p.Rd.rows() != d || p.Rd.cols() != d)) {
    msg.set("Rd must be %ldx%ld; got %ldx%ld", long(d), long(d), long(p.Rd.rows()),
            long(p.Rd.cols()));
    return Status::invalid_input;
  }
  if (!all_finite(p.A) || !all_finite(p.B) || !all_finite(p.Q) || !all_finite(p.R) ||
      (d > 0 && (!all_finite(p.E) || !all_finite(p.Rd)))) {
    msg.set("the problem contains NaN or infinite entries");
    return Status::invalid_input;
  }
  const S sym_tol = S(1e3) * std::numeric_limits<S>::epsilon();
  if (asymmetry(p.Q) > sym_tol) {
    msg.set("Q must be symmetric (max |Q_ij - Q_ji| relative = %g)", double(asymmetry(p.Q)));
    return Status::invalid_input;
  }
  if (asymmetry(p.R) > sym_tol) {
    msg.set("R must be symmetric");
    return Status::invalid_input;
  }
  if (d > 0 && asymmetry(p.Rd) > sym_tol) {
    msg.set("Rd must be symmetric");
    return Status::invalid_input;
  }
  const S qmin = min_symmetric_eigenvalue<S>(WorkSquare<S>(p.Q));
  if (qmin < -sym_tol * std::max(S(1), p.Q.cwiseAbs().maxCoeff())) {
    msg.set("Q must be positive semidefinite (smallest eigenvalue %g)", double(qmin));
    return Status::invalid_input;
  }
  const S rmin = min_symmetric_eigenvalue<S>(WorkSquare<S>(p.R));
  if (!(rmin > S(0))) {
    msg.set("R must be positive definite (smallest eigenvalue %g): every input needs a cost",
            double(rmin));
    return Status::invalid_input;
  }
  if constexpr (D != 0) {
    if (d == 0) return Status::ok;
    const S rdmin = min_symmetric_eigenvalue<S>(WorkSquare<S>(p.Rd));
    if (!(rdmin > S(0))) {
      msg.set("Rd must be positive definite (smallest eigenvalue %g)", double(rdmin));
      return Status::invalid_input;
    }
  }
  return Status::ok;
}

/// G = B R^-1 B' − E R_d^-1 E'.
template <typename S, int N, int M, int D>
typename Dims<S, N, M, D>::NN coupling_matrix(const RiccatiProblem<S, N, M, D>& p) {
  using Dm = Dims<S, N, M, D>;
  typename Dm::NN g = p.B * solve_columns(Eigen::LLT<typename Dm::MM>(p.R), p.B.transpose());
  if constexpr (D != 0) {
    if (p.is_game())
      g -= p.E * solve_columns(Eigen::LLT<typename Dm::DD>(p.Rd), p.E.transpose());
  }
  return (g + g.transpose()) * S(0.5);
}

/// Detectability of (Q, A); on failure `msg` names the unweighted unstable mode.
template <typename S, int N, int M, int D>
bool detectable(const RiccatiProblem<S, N, M, D>& p, TimeDomain time, Message& msg) {
  const auto de = check_detectable(p.Q, p.A, time);
  if (!de.ok)
    msg.set("(Q, A) is not detectable: the unstable mode %s = %.6g%+.6gi is not weighted by Q. "
            "Give that state (or one that sees it) a positive weight",
            time == TimeDomain::discrete ? "z" : "s", double(de.worst_mode.real()),
            double(de.worst_mode.imag()));
  return de.ok;
}

/// When the solve failed, find the most fundamental reason.
template <typename S, int N, int M, int D>
Status diagnose_failure(const RiccatiProblem<S, N, M, D>& p, TimeDomain time, Status fallback,
                        Message& msg) {
  const auto st = check_stabilizable(p.A, p.B, time);
  if (!st.ok) {
    msg.set("(A, B) is not stabilizable: the mode %s = %.6g%+.6gi of A cannot be moved by B "
            "(reachable subspace has dimension %d of %ld). Change the model or the state "
            "augmentation; no weight choice can fix this",
            time == TimeDomain::discrete ? "z" : "s", double(st.worst_mode.real()),
            double(st.worst_mode.imag()), st.reachable_dim, long(p.A.rows()));
    return Status::not_stabilizable;
  }
  if (!detectable(p, time, msg)) return Status::not_detectable;
  if (p.is_game()) {
    msg.set("the game has no saddle point: R_d is below the admissible bound for this model, "
            "Q and R%s. Increase R_d (lqdg-design gamma prints the smallest admissible scale) "
            "%s",
            time == TimeDomain::discrete ? " and step" : "",
            time == TimeDomain::discrete ? "or shorten the loop period" : "or reduce E");
    return Status::no_saddle_point;
  }
  return fallback;
}

/// Fills K, K_d, the checks and the status of a candidate P.
template <typename S, int N, int M, int D>
void finish_solution(const RiccatiProblem<S, N, M, D>& p, TimeDomain time,
                     const SolveOptions<S>& opt, RiccatiSolution<S, N, M, D>& sol) {
  using Dm = Dims<S, N, M, D>;
  const Eigen::Index n = p.A.rows(), m = p.B.cols(), d = p.E.cols();
  typename Dm::NN& P = sol.P;
  P = (P + P.transpose()).eval() * S(0.5);
  sol.Kd.setZero(d, n);
  if (!all_finite(P)) {
    sol.status = diagnose_failure(p, time, Status::not_converged, sol.message);
    if (sol.status == Status::not_converged)
      sol.message.set("the Riccati iteration diverged (non-finite P) after %d iterations",
                      sol.iterations);
    return;
  }
  typename Dm::NN res;
  if (time == TimeDomain::discrete) {
    typename Dm::NMD bt(n, m + d);
    bt.leftCols(m) = p.B;
    typename Dm::MDMD rt = Dm::MDMD::Zero(m + d, m + d);
    rt.topLeftCorner(m, m) = p.R;
    if constexpr (D != 0) {
      bt.rightCols(d) = p.E;
      rt.bottomRightCorner(d, d) = -p.Rd;
    }
    const typename Dm::MDN btpa = bt.transpose() * P * p.A;
    const typename Dm::MDMD lhs = rt + bt.transpose() * P * bt;
    const Eigen::PartialPivLU<typename Dm::MDMD> lu(lhs);
    const typename Dm::MDN gains = solve_columns(lu, btpa);
    sol.K = gains.topRows(m);
    if constexpr (D != 0) sol.Kd = -gains.bottomRows(d);
    res = p.Q + p.A.transpose() * P * p.A - btpa.transpose() * gains - P;
  } else {
    sol.K = Eigen::LLT<typename Dm::MM>(p.R).solve(p.B.transpose() * P);
    if constexpr (D != 0) {
      if (d > 0) sol.Kd = Eigen::LLT<typename Dm::DD>(p.Rd).solve(p.E.transpose() * P);
    }
    const typename Dm::NN g = coupling_matrix(p);
    res = p.A.transpose() * P + P * p.A - P * g * P + p.Q;
  }
  sol.residual = res.norm() / std::max(S(1), P.norm());
  if (!all_finite(sol.K) || !all_finite(sol.Kd)) {
    sol.status = diagnose_failure(p, time, Status::not_converged, sol.message);
    if (sol.status == Status::not_converged)
      sol.message.set("the gain equation is singular (R~ + B~'PB~ not invertible)");
    return;
  }

  // Saddle point of the game.
  if constexpr (D != 0) {
    if (p.is_game() && time == TimeDomain::discrete) {
      const typename Dm::DD sm = p.Rd - p.E.transpose() * P * p.E;
      sol.saddle_margin = min_symmetric_eigenvalue<S>(WorkSquare<S>(sm));
    } else if (p.is_game()) {
      sol.saddle_margin = min_symmetric_eigenvalue<S>(WorkSquare<S>(P)) / std::max(S(1), P.norm());
    }
  }

  // Closed loops.
  const typename Dm::NN acl_u = p.A - p.B * sol.K;
  typename Dm::NN acl = acl_u;
  if constexpr (D != 0) {
    if (d > 0) acl += p.E * sol.Kd;
  }
  sol.closed_loop = acl;
  sol.controller_loop = acl_u;
  sol.has_loops = true;
  // Stable with a margin: an uncontrollable integrator can come out of the iteration as
  // |z| = 1 - 4e-16 (the paper's 4-state pitch model), which is no stabilizing gain.
  // Discrete time: every |z| < 1 − √ε, decided by Jury's test on the characteristic polynomial
  // for up to 3 states (detail::schur_stable; the same decisions as the spectral radius except
  // within rounding of the threshold), on the eigenvalues above that. Continuous time: every
  // Re s < −√ε, on the eigenvalues.
  const S stab_margin = stability_margin<S>();
  const auto is_stable = [&](const typename Dm::NN& loop) {
    return time == TimeDomain::discrete ? schur_stable(loop, stab_margin)
                                        : stability_measure(loop, time) < -stab_margin;
  };
  const bool stable = is_stable(acl);
  const bool stable_u = is_stable(acl_u);

  // The order of the verdicts: the most fundamental cause first.
  const S eps = std::numeric_limits<S>::epsilon();
  if (!stable || !stable_u) {
    sol.status = diagnose_failure(p, time, Status::unstable_closed_loop, sol.message);
    if (sol.status == Status::unstable_closed_loop)
      sol.message.set("the computed gain does not stabilize the %s (%s = %.6g)",
                      stable ? "plant without disturbance (A - BK)" : "closed loop A - BK + EKd",
                      time == TimeDomain::discrete ? "spectral radius" : "max real part",
                      double(stability_measure(stable ? acl_u : acl, time)));
    return;
  }
  if (p.is_game()) {
    const bool saddle = time == TimeDomain::discrete
                            ? sol.saddle_margin > S(100) * eps * p.Rd.norm()
                            : sol.saddle_margin > -std::sqrt(eps);
    if (!saddle) {
      sol.status = Status::no_saddle_point;
      if (time == TimeDomain::discrete)
        sol.message.set("no saddle point: R_d - E'PE is not positive definite (smallest "
                        "eigenvalue %g). Increase R_d (lqdg-design gamma prints the smallest "
                        "admissible scale) or shorten the loop period",
                        double(sol.saddle_margin));
      else
        sol.message.set("no saddle point: the stabilizing game solution P is indefinite "
                        "(smallest eigenvalue %g relative). Increase R_d (lqdg-design gamma)",
                        double(sol.saddle_margin));
      return;
    }
  }
  if (!(sol.residual <= opt.residual_tolerance)) {
    sol.status = Status::residual_too_large;
    sol.message.set("the Riccati residual %g exceeds %g: the problem is too ill-conditioned "
                    "(rescale states/inputs, or move closed-loop poles away from the stability "
                    "boundary)",
                    double(sol.residual), double(opt.residual_tolerance));
    return;
  }
  // Detectability is not implied by a stabilizing solution; check it unless Q > 0 proves it.
  if (Eigen::LLT<typename Dm::NN>(p.Q).info() != Eigen::Success) {
    if (!detectable(p, time, sol.message)) {
      sol.status = Status::not_detectable;
      return;
    }
  }
  sol.status = Status::ok;
  sol.message.set("ok");
}

}  // namespace detail

/// Discrete-time LQR / LQ game by the structure-preserving doubling algorithm.
template <typename S, int N, int M, int D>
RiccatiSolution<S, N, M, D> solve_discrete(const RiccatiProblem<S, N, M, D>& p,
                                           const SolveOptions<S>& opt = {}) {
  using Dm = Dims<S, N, M, D>;
  using NN = typename Dm::NN;
  RiccatiSolution<S, N, M, D> sol;
  sol.status = detail::validate_problem(p, sol.message);
  if (sol.status != Status::ok) return sol;
  const Eigen::Index n = p.A.rows();

  NN a = p.A;
  NN g = detail::coupling_matrix(p);
  NN h = p.Q;
  const NN eye = NN::Identity(n, n);
  S last_change = std::numeric_limits<S>::infinity();
  bool converged = false;
  for (int k = 0; k < opt.max_iterations && !converged; ++k) {
    sol.iterations = k + 1;
    const Eigen::PartialPivLU<NN> w(eye + g * h);
    const NN v1 = solve_columns(w, a);  // W^-1 A
    const NN v2 = solve_columns(w, g);  // W^-1 G
    NN h_next = h + a.transpose() * h * v1;
    NN g_next = g + a * v2 * a.transpose();
    a = (a * v1).eval();
    h_next = (h_next + h_next.transpose()).eval() * S(0.5);
    g = (g_next + g_next.transpose()) * S(0.5);
    const S change = detail::frobenius_rel_change((h_next - h).norm(), h_next.norm());
    h = h_next;
    if (!std::isfinite(change)) break;
    // Converged, or stalled at rounding level after having nearly converged.
    converged = change <= opt.tolerance ||
                (change < std::sqrt(opt.tolerance) && change >= last_change);
    last_change = change;
  }
  sol.P = h;
  if (!converged) {
    sol.status = detail::diagnose_failure(p, TimeDomain::discrete, Status::not_converged,
                                          sol.message);
    if (sol.status == Status::not_converged)
      sol.message.set("the doubling iteration did not converge in %d iterations (last relative "
                      "change %g); a closed-loop pole is on or very near the unit circle",
                      sol.iterations, double(last_change));
    return sol;
  }
  detail::finish_solution(p, TimeDomain::discrete, opt, sol);
  return sol;
}

namespace detail {

/// The stabilizing solution of A'P + PA − PGP + Q = 0 from sign(Z), Z = [[A, −G], [−Q, −A']],
/// in the shared work storage. Returns the iteration count, or −(count) when it failed.
template <typename S>
int care_by_sign_function(const WorkSquare<S>& a, const WorkSquare<S>& g, const WorkSquare<S>& q,
                          const SolveOptions<S>& opt, WorkSquare<S>& p_out) {
  using ZZ = BoundedMatrix<S, Dyn, Dyn, 2 * kMaxStates, 2 * kMaxStates>;
  using ZN = BoundedMatrix<S, Dyn, Dyn, 2 * kMaxStates, kMaxStates>;
  const Eigen::Index n = a.rows();
  ZZ z(2 * n, 2 * n);
  z.topLeftCorner(n, n) = a;
  z.topRightCorner(n, n) = -g;
  z.bottomLeftCorner(n, n) = -q;
  z.bottomRightCorner(n, n) = -a.transpose();
  bool converged = false;
  S change = std::numeric_limits<S>::infinity();
  S last_change = change;
  int k = 0;
  while (k < opt.max_iterations && !converged) {
    ++k;
    const Eigen::PartialPivLU<ZZ> lu(z);
    const auto pivots = lu.matrixLU().diagonal().cwiseAbs();
    if (!(pivots.minCoeff() > S(0))) break;  // singular: an eigenvalue on the imaginary axis
    // Determinant scaling c = |det Z|^(-1/2n) (Byers 1987), only while far from converged;
    // log|det Z| is summed from the LU pivots so that it cannot overflow.
    S c = S(1);
    if (change > S(1e-2)) c = std::exp(-pivots.array().log().sum() / S(2 * n));
    if (!std::isfinite(c)) break;
    const ZZ zn = (c * z + lu.inverse() / c) * S(0.5);
    change = frobenius_rel_change((zn - z).template lpNorm<1>(), zn.template lpNorm<1>());
    z = zn;
    if (!std::isfinite(change)) break;
    converged = change <= opt.tolerance ||
                (change < std::sqrt(opt.tolerance) && change >= last_change);
    last_change = change;
  }
  if (!converged) return -k;
  // (sign(Z) + I) [I; P] = 0  ⇔  [W12; W22 + I] P = −[W11 + I; W21].
  ZN lhs(2 * n, n), rhs(2 * n, n);
  lhs.topRows(n) = z.topRightCorner(n, n);
  lhs.bottomRows(n) = z.bottomRightCorner(n, n) + WorkSquare<S>::Identity(n, n);
  rhs.topRows(n) = -(z.topLeftCorner(n, n) + WorkSquare<S>::Identity(n, n));
  rhs.bottomRows(n) = -z.bottomLeftCorner(n, n);
  p_out = Eigen::ColPivHouseholderQR<ZN>(lhs).solve(rhs);
  return k;
}

}  // namespace detail

/// Continuous-time LQR / LQ game by the matrix sign function of the Hamiltonian.
template <typename S, int N, int M, int D>
RiccatiSolution<S, N, M, D> solve_continuous(const RiccatiProblem<S, N, M, D>& p,
                                             const SolveOptions<S>& opt = {}) {
  RiccatiSolution<S, N, M, D> sol;
  sol.status = detail::validate_problem(p, sol.message);
  if (sol.status != Status::ok) return sol;
  const Eigen::Index n = p.A.rows();
  WorkSquare<S> pw;
  const int k = detail::care_by_sign_function<S>(
      WorkSquare<S>(p.A), WorkSquare<S>(detail::coupling_matrix(p)), WorkSquare<S>(p.Q), opt, pw);
  sol.iterations = k < 0 ? -k : k;
  if (k < 0) {
    sol.P.setZero(n, n);
    sol.status = detail::diagnose_failure(p, TimeDomain::continuous, Status::not_converged,
                                          sol.message);
    if (sol.status == Status::not_converged)
      sol.message.set("the sign-function iteration did not converge in %d iterations: the "
                      "Hamiltonian has eigenvalues on or near the imaginary axis",
                      sol.iterations);
    return sol;
  }
  sol.P = pw;
  detail::finish_solution(p, TimeDomain::continuous, opt, sol);
  return sol;
}

/// Solve in the given time domain.
template <typename S, int N, int M, int D>
RiccatiSolution<S, N, M, D> solve(const RiccatiProblem<S, N, M, D>& p, TimeDomain time,
                                  const SolveOptions<S>& opt = {}) {
  return time == TimeDomain::discrete ? solve_discrete(p, opt) : solve_continuous(p, opt);
}

/// The continuous problem held by a zero-order hold over dt: A, B, E discretized exactly,
/// the weights Q, R, R_d applied per sample unchanged. Returns false (and leaves `out`
/// untouched) when dt is not a positive finite number or the model is not finite.
template <typename S, int N, int M, int D>
bool discretize_problem(const RiccatiProblem<S, N, M, D>& cont, S dt,
                        RiccatiProblem<S, N, M, D>& out) {
  if (!(dt > S(0)) || !std::isfinite(dt)) return false;
  if (!all_finite(cont.A) || !all_finite(cont.B) || !all_finite(cont.E)) return false;
  if (cont.B.rows() != cont.A.rows() || cont.A.rows() != cont.A.cols() ||
      (cont.E.cols() > 0 && cont.E.rows() != cont.A.rows()))
    return false;
  const auto dm = discretize_zoh<S, N, M, D>(cont.A, cont.B, cont.E, dt);
  out = cont;
  out.A = dm.A;
  out.B = dm.B;
  out.E = dm.E;
  return true;
}

template <typename S>
struct ScaleResult {
  Status status = Status::ok;
  Message message;
  S s_min = std::numeric_limits<S>::quiet_NaN();  ///< smallest admissible scale of R_d
  int solves = 0;
};

/// The smallest scalar s such that the game with s·R_d has a saddle point (γ² in H∞ terms,
/// relative to R_d), by bracketing and bisection in log scale to `rel_tol` relative.
/// Admissibility is monotone in s: a larger R_d makes the disturbance dearer.
template <typename S, int N, int M, int D>
ScaleResult<S> min_disturbance_scale(const RiccatiProblem<S, N, M, D>& p, TimeDomain time,
                                     S rel_tol = S(1e-4), const SolveOptions<S>& opt = {}) {
  ScaleResult<S> out;
  if (!p.is_game()) {
    out.status = Status::invalid_input;
    out.message.set("the problem has no disturbance channel (E empty): not a game");
    return out;
  }
  RiccatiProblem<S, N, M, D> q = p;
  const auto admissible = [&](S s, Status* why = nullptr, Message* msg = nullptr) {
    q.Rd = p.Rd * s;
    const auto sol = solve(q, time, opt);
    ++out.solves;
    if (why) *why = sol.status;
    if (msg) *msg = sol.message;
    return sol.ok();
  };
  // The problem must be solvable for a large enough R_d at all.
  S hi = S(1);
  Status why = Status::ok;
  int guard = 0;
  while (!admissible(hi, &why, &out.message)) {
    if (why != Status::no_saddle_point || ++guard > 60) {
      out.status = why == Status::no_saddle_point ? Status::not_converged : why;
      return out;
    }
    hi *= S(16);
  }
  S lo = hi / S(16);
  guard = 0;
  while (admissible(lo)) {
    hi = lo;
    lo /= S(16);
    if (++guard > 60) {  // admissible for every R_d: disturbance cannot hurt (E'PE ≈ 0)
      out.s_min = S(0);
      out.message.set("the game has a saddle point for every R_d > 0");
      return out;
    }
  }
  // The iteration cap ends the search when rel_tol is below what doubles can resolve.
  rel_tol = std::max(rel_tol, S(4) * std::numeric_limits<S>::epsilon());
  for (int it = 0; it < 200 && (hi - lo) > rel_tol * hi; ++it) {
    const S mid = std::sqrt(lo * hi);
    if (admissible(mid)) hi = mid; else lo = mid;
  }
  out.s_min = hi;
  out.message.set("ok");
  return out;
}

}  // namespace lqdg
