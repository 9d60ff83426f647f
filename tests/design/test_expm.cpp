// The matrix exponential and the exact zero-order-hold discretization
// (include/lqdg/design/expm.hpp) against closed forms and against SciPy's expm
// (tests/data/expm_reference.json from tools/python/make_expm_reference.py: every Padé degree
// and the scaling branch of both precisions, square matrices and ZOH blocks up to 12 states).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "lqdg/design/expm.hpp"
#include "lqdg/design/instances.hpp"
#include "support/riccati_reference.hpp"

namespace lqdg {
namespace {

TEST(MatrixExponential, ClosedForms) {
  for (double t : {1e-4, 0.002, 0.5, 3.0, 40.0}) {
    Eigen::Matrix2d n;
    n << 0, t, 0, 0;  // nilpotent: e^N = I + N
    Eigen::Matrix2d expected;
    expected << 1, t, 0, 1;
    EXPECT_LT((matrix_exponential(n) - expected).norm(), 1e-15 * (1 + t));
    Eigen::Matrix2d rot;
    rot << 0, -t, t, 0;  // rotation by t
    expected << std::cos(t), -std::sin(t), std::sin(t), std::cos(t);
    EXPECT_LT((matrix_exponential(rot) - expected).norm(), 1e-13 * (1 + t));
    Eigen::Matrix3d diag = Eigen::Vector3d(-t, 0.1 * t, 0.5 * t).asDiagonal();
    const Eigen::Matrix3d ed = Eigen::Vector3d(std::exp(-t), std::exp(0.1 * t), std::exp(0.5 * t))
                                   .asDiagonal();
    EXPECT_LT((matrix_exponential(diag) - ed).norm() / ed.norm(), 1e-14);
  }
}

TEST(MatrixExponential, ZohOfDoubleIntegratorIsExact) {
  const double dt = 0.002, inertia = 0.03066;
  typename Dims<double, 2, 1, 1>::NN a;
  a << 0, 0, 1, 0;
  typename Dims<double, 2, 1, 1>::NM b;
  b << 1 / inertia, 0;
  const auto d = discretize_zoh<double, 2, 1, 1>(a, b, b, dt);
  EXPECT_NEAR(d.A(1, 0), dt, 1e-18);
  EXPECT_NEAR(d.B(0, 0), dt / inertia, 1e-15);
  EXPECT_NEAR(d.B(1, 0), dt * dt / (2 * inertia), 1e-16);
  EXPECT_EQ(d.E, d.B);
}

const nlohmann::json& expm_json() {
  static const nlohmann::json j = test::test_data_json("expm_reference.json");
  return j;
}

template <typename S>
using Work = BoundedMatrix<S, Dyn, Dyn, kMaxStates, kMaxStates>;

double rel1(const test::DynMatrix& x, const test::DynMatrix& ref) {
  const double scale = ref.cwiseAbs().colwise().sum().maxCoeff();
  return (x - ref).cwiseAbs().colwise().sum().maxCoeff() / std::max(scale, 1e-300);
}

/// Every reference case in precision S: the largest relative 1-norm error, scaled by
/// 1 + ||M||_1 (squaring multiplies the rounding of the scaled problem by about ||M||).
template <typename S>
double worst_reference_error(const char* label, double tol) {
  using Dm = Dims<S, Dyn, Dyn, Dyn>;
  double worst = 0.0;
  int count = 0;
  for (const auto& c : expm_json().at("cases")) {
    const std::string name = c.at("name").get<std::string>();
    const double norm1 = c.at("norm1").get<double>();
    test::DynMatrix got, ref;
    if (c.at("kind") == "square") {
      const Work<S> m = test::to_matrix(c.at("M")).cast<S>();
      got = matrix_exponential(m).template cast<double>();
      ref = test::to_matrix(c.at("expm"));
    } else {
      const typename Dm::NN a = test::to_matrix(c.at("A")).cast<S>();
      const typename Dm::NM b = test::to_matrix(c.at("B")).cast<S>();
      const typename Dm::ND e = test::to_matrix(c.at("E")).cast<S>();
      const auto d = discretize_zoh<S, Dyn, Dyn, Dyn>(a, b, e, static_cast<S>(c.at("dt").get<double>()));
      const Eigen::Index n = a.rows(), m = b.cols(), k = e.cols();
      got.resize(n, n + m + k);
      got.leftCols(n) = d.A.template cast<double>();
      got.block(0, n, n, m) = d.B.template cast<double>();
      if (k > 0) got.rightCols(k) = d.E.template cast<double>();
      ref = test::to_matrix(c.at("top"));
    }
    const double err = rel1(got, ref) / (1.0 + norm1);
    EXPECT_LT(err, tol) << label << " " << name << " (||M||_1 = " << norm1 << ")";
    worst = std::max(worst, err);
    ++count;
  }
  EXPECT_GT(count, 200);
  std::printf("%s: %d cases, worst relative error / (1 + ||M||_1) = %.3g (tolerance %.3g)\n", label,
              count, worst, tol);
  return worst;
}

// Double: all but two cases agree to 2e-14. The two largest deviations (6.3e-14 and 7.8e-14,
// random 2x2 matrices of 1-norm 3.9 and 60) are SciPy's: against mpmath's expm at 50 digits
// SciPy is off by 3.1e-13 and 4.8e-12 relative there, the whole difference.
TEST(MatrixExponential, AgreesWithScipyInDouble) { worst_reference_error<double>("double", 1e-13); }

TEST(MatrixExponential, AgreesWithScipyInFloat) { worst_reference_error<float>("float", 1e-6); }

TEST(MatrixExponential, PadeDegreeAndScalingFollowHigham2005) {
  // Table 2.3 of Higham (2005) for double; for float the same bound at u = 2^-24.
  const double td[] = {1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                       2.097847961257068e0, 5.371920351148152e0};
  const int md[] = {3, 5, 7, 9, 13};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(detail::pade_choice(td[i] * (1 - 1e-12)).degree, md[i]);
    EXPECT_EQ(detail::pade_choice(td[i] * (1 - 1e-12)).squarings, 0);
    if (i < 4) {
      EXPECT_EQ(detail::pade_choice(td[i] * (1 + 1e-12)).degree, md[i + 1]);
    }
  }
  EXPECT_EQ(detail::pade_choice(0.0).degree, 3);
  EXPECT_EQ(detail::pade_choice(td[4] * (1 + 1e-12)).squarings, 1);
  EXPECT_EQ(detail::pade_choice(td[4] * 2).squarings, 1);
  EXPECT_EQ(detail::pade_choice(td[4] * 2 * (1 + 1e-12)).squarings, 2);
  EXPECT_EQ(detail::pade_choice(60.0).squarings, 4);  // 60 / 2^4 = 3.75 <= 5.37 < 7.5
  EXPECT_EQ(detail::pade_choice(1e300).degree, 13);
  const float tf[] = {4.258730016922831e-1f, 1.880152677804762e0f, 3.925724783138660e0f};
  const int mf[] = {3, 5, 7};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(detail::pade_choice(tf[i] * (1 - 1e-6f)).degree, mf[i]);
    if (i < 2) {
      EXPECT_EQ(detail::pade_choice(tf[i] * (1 + 1e-6f)).degree, mf[i + 1]);
    }
  }
  EXPECT_EQ(detail::pade_choice(tf[2] * (1 + 1e-6f)).degree, 7);  // float stops at m = 7
  EXPECT_EQ(detail::pade_choice(tf[2] * (1 + 1e-6f)).squarings, 1);
  // The rig's ZOH at 2 ms: ||M||_1 = dt / I_xx = 0.0705 for roll.
  EXPECT_EQ(detail::pade_choice(0.002 / 0.02839).degree, 5);
  EXPECT_EQ(detail::pade_choice(0.002f / 0.02839f).degree, 3);
}

TEST(MatrixExponential, NonFiniteInputGivesNaN) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  m(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(matrix_exponential(m).array().isNaN().all());
  m(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(matrix_exponential(m).array().isNaN().all());
}

TEST(MatrixExponential, FixedAndBoundedDynamicShapesAgree) {
  // The rig's 3-state game model as the firmware (fixed 3x5) and the tools (bounded-dynamic)
  // discretize it.
  using F = Dims<double, 3, 1, 1>;
  using D = Dims<double, Dyn, Dyn, Dyn>;
  F::NN a;
  a << 0, 0, 0, 1, 0, 0, 0, -1, 0;
  F::NM b;
  b << 1 / 0.02839, 0, 0;
  const auto f = discretize_zoh<double, 3, 1, 1>(a, b, b, 0.002);
  const D::NN ad = a;
  const D::NM bd = b;
  const D::ND ed = b;
  const auto d = discretize_zoh<double, Dyn, Dyn, Dyn>(ad, bd, ed, 0.002);
  EXPECT_LT((f.A - d.A).cwiseAbs().maxCoeff(), 1e-16);
  EXPECT_LT((f.B - d.B).cwiseAbs().maxCoeff(), 1e-16);
  EXPECT_LT((f.E - d.E).cwiseAbs().maxCoeff(), 1e-16);
  // Exact: Ad = [[1,0,0],[dt,1,0],[-dt^2/2,-dt,1]], Bd = b0 [dt, dt^2/2, -dt^3/6].
  const double dt = 0.002, b0 = 1 / 0.02839;
  EXPECT_NEAR(f.A(2, 0), -dt * dt / 2, 1e-19);
  EXPECT_NEAR(f.B(0, 0), b0 * dt, 1e-16);
  EXPECT_NEAR(f.B(1, 0), b0 * dt * dt / 2, 1e-18);
  EXPECT_NEAR(f.B(2, 0), -b0 * dt * dt * dt / 6, 1e-21);
}

}  // namespace
}  // namespace lqdg
