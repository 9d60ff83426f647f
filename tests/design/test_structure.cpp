// The structural existence checks (include/lqdg/design/structure.hpp) as the solvers report
// them: an unstable mode out of reach of B is not stabilizable, an unweighted one is not
// detectable, and a stable unreachable mode or a tiny weight is fine. The paper's 4-state
// augmentation, refused for the same reason: test_axis_design.cpp.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include <Eigen/Eigenvalues>

#include "lqdg/config/defaults.hpp"
#include "lqdg/design/instances.hpp"

namespace lqdg {
namespace {

// ---------------------------------------------------------------------------------------------
// Refusals: each ill-posed problem gets its own status and never a gain.

TEST(Refusal, UnstableModeOutOfReachOfBIsNotStabilizable) {
  LqrProblem<double, 3, 1> p;
  p.A << 1.2, 0, 0, 0, 0.5, 1, 0, 0, 0.3;  // mode 1.2 decoupled from the input
  p.B << 0, 0, 1;
  p.Q.setIdentity();
  p.R << 1;
  const auto s = solve_discrete(p);
  EXPECT_EQ(s.status, Status::not_stabilizable) << s.message.c_str();
  // A stable unreachable mode is fine.
  p.A(0, 0) = 0.9;
  EXPECT_TRUE(solve_discrete(p).ok());
}

TEST(Refusal, UnweightedUnstableModeIsNotDetectable) {
  LqrProblem<double, 2, 1> p;
  p.A << 1.1, 0, 0, 0.5;
  p.B << 1, 1;
  p.Q << 0, 0, 0, 1;  // the unstable state is not weighted
  p.R << 1;
  const auto s = solve_discrete(p);
  EXPECT_EQ(s.status, Status::not_detectable) << s.message.c_str();
  LqrProblem<double, 2, 1> c = p;
  c.A << 0.3, 0, 0, -1;
  EXPECT_EQ(solve_continuous(c).status, Status::not_detectable);
  p.Q << 1e-6, 0, 0, 1;  // a tiny weight makes it detectable
  EXPECT_TRUE(solve_discrete(p).ok());
}


// ---------------------------------------------------------------------------------------------
// Closed-loop stability without eigenvalues (detail::schur_stable, Jury's test): the same
// decisions as the eigenvalue test it replaced, stability_measure(m) < 1 − margin.

/// The old decision: the spectral radius from Eigen's EigenSolver against 1 − margin.
template <typename S, int N>
bool eigen_stable(const Eigen::Matrix<S, N, N>& m, S margin) {
  return stability_measure(m, TimeDomain::discrete) < S(1) - margin;
}

TEST(JuryTest, SecondOrderIsTheStabilityTriangle) {
  // z^2 + a1 z + a0 has both roots in |z| < 1 iff |a0| < 1 and |a1| < 1 + a0
  // (Åström & Wittenmark, Computer-Controlled Systems, §3.2): a grid over and around it.
  int inside = 0;
  for (int i = -60; i <= 60; ++i) {
    for (int j = -60; j <= 60; ++j) {
      // Offsets that keep every grid point off the triangle's edges (no rounding ties).
      const double a1 = i / 20.0 + 1.23e-3, a0 = j / 40.0 + 0.71e-3;
      const bool triangle = std::abs(a0) < 1 && std::abs(a1) < 1 + a0;
      EXPECT_EQ(detail::jury_stable<double>({a0, a1, 1, 0}, 2), triangle) << a1 << " " << a0;
      inside += triangle;
    }
  }
  EXPECT_GT(inside, 1000);
}

TEST(JuryTest, KnownPolynomials) {
  const auto cubic = [](double r1, double r2, double r3) {  // (z - r1)(z - r2)(z - r3)
    return std::array<double, 4>{-r1 * r2 * r3, r1 * r2 + r1 * r3 + r2 * r3, -(r1 + r2 + r3), 1};
  };
  EXPECT_TRUE(detail::jury_stable(cubic(0.5, -0.9, 0.99), 3));
  EXPECT_FALSE(detail::jury_stable(cubic(0.5, -0.9, 1.01), 3));
  EXPECT_FALSE(detail::jury_stable(cubic(0.5, -1.0, 0.2), 3));   // on the circle: refused
  EXPECT_FALSE(detail::jury_stable(cubic(1.0, 1.0, 1.0), 3));    // the open-loop integrators
  EXPECT_FALSE(detail::jury_stable(cubic(0.1, 2.0, 0.5), 3));    // reciprocal-free, one outside
  EXPECT_FALSE(detail::jury_stable(cubic(0.5, 2.0, -3.0), 3));
  EXPECT_TRUE(detail::jury_stable(cubic(0.0, 0.0, 0.0), 3));     // dead-beat
  // z^3 - 0.5 z^2 + 0.81 z - 0.405 = (z - 0.5)(z^2 + 0.81): |z| = 0.9 pair.
  EXPECT_TRUE(detail::jury_stable<double>({-0.405, 0.81, -0.5, 1}, 3));
  EXPECT_FALSE(detail::jury_stable<double>({-0.5 * 1.0201, 1.0201, -0.5, 1}, 3));  // |z| = 1.01
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(detail::jury_stable<double>({nan, 0, 0, 1}, 3));
  EXPECT_FALSE(detail::jury_stable<double>({0, nan, 0, 1}, 3));
  EXPECT_FALSE(detail::jury_stable<double>({0, 0, std::numeric_limits<double>::infinity(), 1}, 3));
}

TEST(JuryTest, NonFiniteLoopIsRefused) {
  Eigen::Matrix3d m = 0.5 * Eigen::Matrix3d::Identity();
  EXPECT_TRUE(detail::schur_stable(m, 1.5e-8));
  m(0, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(detail::schur_stable(m, 1.5e-8));
  m(0, 2) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(detail::schur_stable(m, 1.5e-8));
}

/// A random n x n real matrix with prescribed eigenvalues: T diag-blocks T^-1, the blocks being
/// real eigenvalues or 2x2 rotation-scalings r [[cos, -sin], [sin, cos]] (a pair r e^{±iφ}),
/// T random with condition number up to about 10^cond_decades. The first eigenvalue (or pair)
/// has modulus `lead`, the others a random modulus below lead. defective: a Jordan block
/// (lead, lead) instead of two separate eigenvalues (n >= 2).
template <typename S, int N>
Eigen::Matrix<S, N, N> with_spectrum(std::mt19937_64& rng, double lead, int kind,
                                     double cond_decades) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Matrix<double, N, N> j = Eigen::Matrix<double, N, N>::Zero();
  int i = 0;
  const double sign = u(rng) < 0.5 ? -1.0 : 1.0;
  if constexpr (N >= 2) {
    if (kind == 1) {  // a complex pair on the lead modulus
      const double phi = 0.05 + 3.0 * u(rng);
      j(0, 0) = lead * std::cos(phi);
      j(0, 1) = -lead * std::sin(phi);
      j(1, 0) = lead * std::sin(phi);
      j(1, 1) = lead * std::cos(phi);
      i = 2;
    } else if (kind == 2) {  // defective: Jordan block at ±lead
      j(0, 0) = j(1, 1) = sign * lead;
      j(0, 1) = 1.0;
      i = 2;
    }
  }
  if (i == 0) {
    j(0, 0) = sign * lead;
    i = 1;
  }
  for (; i < N; ++i) j(i, i) = (2 * u(rng) - 1) * lead * 0.999;
  // T = U diag(10^(c_k)) V with random orthogonal U, V: condition 10^cond_decades at most.
  Eigen::Matrix<double, N, N> g1, g2;
  std::normal_distribution<double> g(0.0, 1.0);
  for (int a = 0; a < N; ++a)
    for (int b = 0; b < N; ++b) {
      g1(a, b) = g(rng);
      g2(a, b) = g(rng);
    }
  const Eigen::Matrix<double, N, N> uo = Eigen::HouseholderQR<Eigen::Matrix<double, N, N>>(g1).householderQ();
  const Eigen::Matrix<double, N, N> vo = Eigen::HouseholderQR<Eigen::Matrix<double, N, N>>(g2).householderQ();
  Eigen::Matrix<double, N, 1> sv;
  for (int a = 0; a < N; ++a) sv(a) = std::pow(10.0, cond_decades * u(rng));
  const Eigen::Matrix<double, N, N> t = uo * sv.asDiagonal() * vo;
  return (t * j * t.inverse()).template cast<S>();
}

/// Random loops whose spectral radius sits at (1 − margin)(1 + δ) for δ from ±1e-1 down to 0,
/// decided by Jury's test (schur_stable), by the eigenvalue test it replaced, and by the
/// eigenvalues in long double (the truth, for these purposes). Per kind of spectrum (real,
/// complex pair, defective): the largest |δ| at which the two tests disagree, and how many
/// decisions of each are wrong against the truth.
struct Band {
  std::array<double, 3> disagree{0, 0, 0};
  std::array<int, 3> jury_wrong{0, 0, 0}, eig_wrong{0, 0, 0};
};

template <typename S, int N>
Band disagreement_band(int per_delta, double cond_decades) {
  const S margin = detail::stability_margin<S>();
  const double thr = 1.0 - double(margin);
  std::mt19937_64 rng(20261224u + static_cast<unsigned>(N));
  Band out;
  std::array<int, 3> count{0, 0, 0};
  for (int kind = 0; kind < 3; ++kind) {
    if (N == 1 && kind > 0) continue;
    for (double mag = 1e-1; mag >= 1e-17; mag /= 10) {
      for (const double delta : {mag, -mag, 0.0}) {
        for (int k = 0; k < per_delta; ++k) {
          const Eigen::Matrix<S, N, N> m =
              with_spectrum<S, N>(rng, thr * (1 + delta), kind, cond_decades);
          const bool jury = detail::schur_stable(m, margin);
          const bool eig = eigen_stable<S, N>(m, margin);
          using L = Eigen::Matrix<long double, N, N>;
          const Eigen::EigenSolver<L> es(L(m.template cast<long double>()), false);
          const bool truth = es.eigenvalues().cwiseAbs().maxCoeff() <
                             static_cast<long double>(S(1) - margin);
          const auto ki = static_cast<std::size_t>(kind);
          out.jury_wrong[ki] += jury != truth;
          out.eig_wrong[ki] += eig != truth;
          if (jury != eig) {
            out.disagree[ki] = std::max(out.disagree[ki], std::abs(delta));
            ++count[ki];
          }
        }
      }
    }
  }
  std::printf("n = %d %s cond <= 1e%g (real/pair/defective): disagreements %d/%d/%d, largest "
              "|delta| %.0e/%.0e/%.0e; wrong vs long double: Jury %d/%d/%d, eigenvalues "
              "%d/%d/%d\n",
              N, sizeof(S) == 4 ? "float" : "double", cond_decades, count[0], count[1],
              count[2], out.disagree[0], out.disagree[1], out.disagree[2], out.jury_wrong[0],
              out.jury_wrong[1], out.jury_wrong[2], out.eig_wrong[0], out.eig_wrong[1],
              out.eig_wrong[2]);
  return out;
}

TEST(JuryTest, SameDecisionsAsTheEigenvaluesNearTheThreshold) {
  // Double: the same decisions on every case, down to δ = 0 (inside ±1e-6 of the threshold the
  // eigenvalues decide). Float (tested in double): the same for simple eigenvalues; a
  // defective one within 1e-3 of the threshold can be decided differently, where the float
  // eigenvalue solver is itself that far off (the new decision is wrong no more often).
  for (const double cond : {0.0, 1.0, 2.0}) {
    for (const Band& b : {disagreement_band<double, 1>(60, cond),
                          disagreement_band<double, 2>(60, cond),
                          disagreement_band<double, 3>(60, cond)}) {
      for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_EQ(b.disagree[k], 0.0);
        EXPECT_LE(b.jury_wrong[k], b.eig_wrong[k]);
      }
    }
    for (const Band& b :
         {disagreement_band<float, 2>(60, cond), disagreement_band<float, 3>(60, cond)}) {
      EXPECT_EQ(b.disagree[0], 0.0);
      EXPECT_EQ(b.disagree[1], 0.0);
      EXPECT_LE(b.disagree[2], 1e-3);
      for (std::size_t k = 0; k < 3; ++k) EXPECT_LE(b.jury_wrong[k], b.eig_wrong[k]);
    }
  }
}

TEST(JuryTest, SameDecisionsOnRandomMatrices) {
  // Plain random matrices of every scale, most far from the threshold in either direction:
  // the same decision on every one.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  int stable = 0, total = 0;
  for (int k = 0; k < 20000; ++k) {
    const double scale = std::pow(10.0, -2.0 + 3.0 * (k % 100) / 100.0);
    Eigen::Matrix3d m;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) m(a, b) = scale * g(rng);
    const double rho = stability_measure(m, TimeDomain::discrete);
    const double margin = detail::stability_margin<double>();
    EXPECT_EQ(detail::schur_stable(m, margin), rho < 1 - margin) << m << "\nrho = " << rho;
    stable += rho < 1 - margin;
    ++total;
  }
  EXPECT_GT(stable, 2000);
  EXPECT_GT(total - stable, 2000);
}

TEST(JuryTest, BoundaryCasesTheSolversMeet) {
  const double margin = detail::stability_margin<double>();
  // The open loop of the 3-state axis model at 2 ms: a triple eigenvalue at z = 1.
  Eigen::Matrix3d ad;
  ad << 1, 0, 0, 0.002, 1, 0, -2e-6, -0.002, 1;
  EXPECT_FALSE(detail::schur_stable(ad, margin));
  // An uncontrollable integrator left by the iteration at |z| = 1 - 4e-16 (riccati.hpp):
  // refused, as by the eigenvalues.
  Eigen::Matrix3d m = Eigen::Vector3d(1 - 4e-16, 0.3, -0.5).asDiagonal();
  EXPECT_FALSE(detail::schur_stable(m, margin));
  EXPECT_FALSE((eigen_stable<double, 3>(m, margin)));
  // Just inside and just outside the margin, real and complex.
  for (const double d : {1e-10, -1e-10}) {
    const double r = (1 - margin) * (1 + d);
    m = Eigen::Vector3d(r, 0.3, -0.5).asDiagonal();
    EXPECT_EQ(detail::schur_stable(m, margin), d < 0);
    m << r * std::cos(0.7), -r * std::sin(0.7), 0, r * std::sin(0.7), r * std::cos(0.7), 0, 0, 0, 0.2;
    EXPECT_EQ(detail::schur_stable(m, margin), d < 0);
    m = Eigen::Vector3d(-r, 0.3, -0.5).asDiagonal();
    EXPECT_EQ(detail::schur_stable(m, margin), d < 0);
  }
  // Larger matrices take the eigenvalues: a 4x4 with |z| = 1 and one inside.
  Eigen::Matrix4d m4 = Eigen::Vector4d(1.0, 0.3, -0.5, 0.1).asDiagonal();
  EXPECT_FALSE(detail::schur_stable(m4, margin));
  m4(0, 0) = 0.99;
  EXPECT_TRUE(detail::schur_stable(m4, margin));
}

TEST(JuryTest, RigDesignsDecideAsBefore) {
  // Every closed loop of the shipped configuration's designs, double and float: stable by
  // both tests, and the eigenvalues the solution gives on demand are those of its loops.
  const auto cfg = default_rig_config();
  const auto dd = design_rig<double>(cfg);
  const auto df = design_rig<float>(cfg);
  for (std::size_t a = 0; a < kAxisCount; ++a) {
    ASSERT_TRUE(dd.lqdg[a].ok() && dd.lqir[a].ok() && dd.lqr[a].ok());
    ASSERT_TRUE(df.lqdg[a].ok() && df.lqir[a].ok() && df.lqr[a].ok());
    const double md = detail::stability_margin<double>();
    const float mf = detail::stability_margin<float>();
    EXPECT_TRUE((eigen_stable<double, 3>(dd.lqdg[a].closed_loop, md)));
    EXPECT_TRUE((eigen_stable<double, 3>(dd.lqdg[a].controller_loop, md)));
    EXPECT_TRUE((eigen_stable<double, 2>(dd.lqr[a].closed_loop, md)));
    EXPECT_TRUE((eigen_stable<float, 3>(df.lqdg[a].closed_loop, mf)));
    EXPECT_TRUE((eigen_stable<float, 3>(df.lqdg[a].controller_loop, mf)));
    std::printf("axis %zu spectral radius: game %.9f, A - BK %.9f, LQR %.9f (float game %.7f)\n", a,
                stability_measure(dd.lqdg[a].closed_loop, TimeDomain::discrete),
                stability_measure(dd.lqdg[a].controller_loop, TimeDomain::discrete),
                stability_measure(dd.lqr[a].closed_loop, TimeDomain::discrete),
                double(stability_measure(df.lqdg[a].closed_loop, TimeDomain::discrete)));
    // closed_loop_eigenvalues() are eigenvalues of closed_loop: det(A_cl − zI) = 0.
    const auto ev = dd.lqdg[a].closed_loop_eigenvalues();
    const Eigen::Matrix3cd acl = dd.lqdg[a].closed_loop.cast<std::complex<double>>();
    for (Eigen::Index i = 0; i < 3; ++i)
      EXPECT_LT(std::abs((acl - ev(i) * Eigen::Matrix3cd::Identity()).determinant()), 1e-12);
    EXPECT_LT(std::abs(ev(0) * ev(1) * ev(2) - acl.determinant()), 1e-12);
  }
  // A solve that stopped before its gains were formed has no loops: NaN eigenvalues.
  LqrProblem<double, 2, 1> bad;
  bad.A.setZero();
  bad.B.setZero();
  bad.Q.setIdentity();
  bad.R << -1;  // not positive definite: refused before the iteration
  const auto s = solve_discrete(bad);
  EXPECT_EQ(s.status, Status::invalid_input);
  EXPECT_TRUE(std::isnan(s.closed_loop_eigenvalues()(0).real()));
}

}  // namespace
}  // namespace lqdg
