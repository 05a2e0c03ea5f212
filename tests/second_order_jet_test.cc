// SecondOrderJet against closed-form derivatives: value, gradient and Hessian of products, quotients and the
// functions the model uses, composed; and through an Eigen expression (squaredNorm), which builds scalars
// from plain numbers.
#include "scara/model/second_order_jet.h"

#include <cmath>

#include <gtest/gtest.h>

namespace scara {
namespace {

using J3 = SecondOrderJet<3>;

// f(x, y, z) = sin(x) y / z + atan2(y, x) + sqrt(z) exp(x) - tan(y) cos(z) + 2 x - 3, with its derivatives.
template <typename T>
T F(const T& x, const T& y, const T& z) {
  using std::atan2, std::cos, std::exp, std::sin, std::sqrt, std::tan;
  return sin(x) * y / z + atan2(y, x) + sqrt(z) * exp(x) - tan(y) * cos(z) + 2.0 * x - 3.0;
}

TEST(SecondOrderJet, MatchesClosedFormDerivatives) {
  const double x = 0.7, y = -0.4, z = 1.3;
  const J3 f = F(J3(x, 0), J3(y, 1), J3(z, 2));
  EXPECT_NEAR(f.a, F(x, y, z), 1e-14);
  const double r2 = x * x + y * y, sec2 = 1 + std::tan(y) * std::tan(y);
  // Gradient.
  const double fx = std::cos(x) * y / z - y / r2 + std::sqrt(z) * std::exp(x) + 2;
  const double fy = std::sin(x) / z + x / r2 - sec2 * std::cos(z);
  const double fz = -std::sin(x) * y / (z * z) + 0.5 / std::sqrt(z) * std::exp(x) + std::tan(y) * std::sin(z);
  EXPECT_NEAR(f.g[0], fx, 1e-13);
  EXPECT_NEAR(f.g[1], fy, 1e-13);
  EXPECT_NEAR(f.g[2], fz, 1e-13);
  // Hessian.
  const double fxx = -std::sin(x) * y / z + 2 * x * y / (r2 * r2) + std::sqrt(z) * std::exp(x);
  const double fyy = -2 * x * y / (r2 * r2) - 2 * std::tan(y) * sec2 * std::cos(z);
  const double fzz =
      2 * std::sin(x) * y / (z * z * z) - 0.25 * std::pow(z, -1.5) * std::exp(x) + std::tan(y) * std::cos(z);
  const double fxy = std::cos(x) / z + (y * y - x * x) / (r2 * r2);
  const double fxz = -std::cos(x) * y / (z * z) + 0.5 / std::sqrt(z) * std::exp(x);
  const double fyz = -std::sin(x) / (z * z) + sec2 * std::sin(z);
  EXPECT_NEAR(f.hessian(0, 0), fxx, 1e-12);
  EXPECT_NEAR(f.hessian(1, 1), fyy, 1e-12);
  EXPECT_NEAR(f.hessian(2, 2), fzz, 1e-12);
  EXPECT_NEAR(f.hessian(0, 1), fxy, 1e-12);
  EXPECT_NEAR(f.hessian(1, 0), fxy, 1e-12);
  EXPECT_NEAR(f.hessian(0, 2), fxz, 1e-12);
  EXPECT_NEAR(f.hessian(1, 2), fyz, 1e-12);
  const Eigen::Matrix3d H = f.Hessian();
  EXPECT_EQ(H, H.transpose());
}

TEST(SecondOrderJet, WorksInEigenExpressions) {
  Eigen::Matrix<J3, 3, 1> v(J3(1.0, 0), J3(2.0, 1), J3(-0.5, 2));
  const J3 n = (J3(0.5) * v).squaredNorm();  // 0.25 (x^2 + y^2 + z^2)
  EXPECT_NEAR(n.a, 0.25 * 5.25, 1e-15);
  EXPECT_NEAR(n.g[1], 0.5 * 2.0, 1e-15);
  const Eigen::Matrix3d H = n.Hessian();
  EXPECT_LT((H - 0.5 * Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_TRUE(isfinite(n));
  EXPECT_FALSE(isfinite(sqrt(J3(-1.0, 0))));
}

}  // namespace
}  // namespace scara
