// The matrix exponential and the exact zero-order-hold discretization
// (include/lqdg/design/expm.hpp) against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "lqdg/design/expm.hpp"
#include "lqdg/design/instances.hpp"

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

}  // namespace
}  // namespace lqdg
