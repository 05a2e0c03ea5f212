// Arm dynamics (eq. 12): M(q) symmetric positive definite with the reflected rotor inertia on its diagonal,
// and V(q, dq) equal to the Christoffel terms of M (so that the Lagrangian structure holds), both checked
// against finite differences of M.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "scara/model/arm_dynamics.h"
#include "test_util.h"

namespace scara {
namespace {

const ArmParams& Arm() { return testing::DefaultRobot().model.arm; }

TEST(ArmDynamics, MassMatrixIsSymmetricPositiveDefinite) {
  std::mt19937 rng(1);
  for (int i = 0; i < 500; ++i) {
    const Vec2<double> q = testing::RandomState(rng).head<2>();
    const Mat2<double> M = ArmMassMatrix<double>(Arm(), q);
    EXPECT_EQ(M(0, 1), M(1, 0));
    const Eigen::SelfAdjointEigenSolver<Mat2<double>> es(M);
    EXPECT_GT(es.eigenvalues().minCoeff(), 1e-3);
  }
}

TEST(ArmDynamics, ReflectedRotorInertiaIsOnTheDiagonal) {
  const Vec2<double> q(0.2, 1.0);
  const Mat2<double> with = ArmMassMatrix<double>(Arm(), q, RotorInertia::kIncluded);
  const Mat2<double> without = ArmMassMatrix<double>(Arm(), q, RotorInertia::kExcluded);
  const Eigen::Vector2d r = Arm().ReflectedRotorInertia();
  EXPECT_NEAR(with(0, 0) - without(0, 0), r[0], 1e-15);
  EXPECT_NEAR(with(1, 1) - without(1, 1), r[1], 1e-15);
  EXPECT_EQ(with(0, 1), without(0, 1));
}

TEST(ArmDynamics, KnownValuesForAStretchedArm) {
  // q2 = 0: the arm is one rigid body; M11 is its inertia about joint 1 (parallel-axis theorem) plus rotor 1.
  const ArmParams& a = Arm();
  const double l1 = a.link[0].length;
  const double I = a.link[0].inertia + a.link[0].mass * a.link[0].com * a.link[0].com + a.link[1].inertia +
                   a.link[1].mass * std::pow(l1 + a.link[1].com, 2);
  const Mat2<double> M = ArmMassMatrix<double>(a, Vec2<double>(0.7, 0.0), RotorInertia::kExcluded);
  EXPECT_NEAR(M(0, 0), I, 1e-12);
}

TEST(ArmDynamics, CoriolisTermsAreTheChristoffelSymbolsOfM) {
  const ArmParams& a = Arm();
  std::mt19937 rng(2);
  const double h = 1e-6;
  for (int i = 0; i < 200; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
    // dM/dq_k by central differences.
    Mat2<double> dM[2];
    for (int k = 0; k < 2; ++k) {
      const Vec2<double> e = h * Vec2<double>::Unit(k);
      dM[k] = (ArmMassMatrix<double>(a, q + e) - ArmMassMatrix<double>(a, q - e)) / (2 * h);
    }
    // V_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) dq_j dq_k
    Vec2<double> V = Vec2<double>::Zero();
    for (int ii = 0; ii < 2; ++ii)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) V[ii] += (dM[k](ii, j) - 0.5 * dM[ii](j, k)) * dq[j] * dq[k];
    EXPECT_LT((ArmCoriolis<double>(a, q, dq) - V).norm(), 1e-7 * (1 + V.norm()));
    // Power balance: dq^T (1/2 Mdot - C) dq = 0, i.e. dq . V = 1/2 dq^T Mdot dq.
    const Mat2<double> Mdot = dM[0] * dq[0] + dM[1] * dq[1];
    EXPECT_NEAR(dq.dot(ArmCoriolis<double>(a, q, dq)), 0.5 * dq.dot(Mdot * dq), 1e-7);
  }
}

}  // namespace
}  // namespace scara
