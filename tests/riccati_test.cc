// The discrete-time LQR: the DARE solution's residual, the closed loop's poles, and the gain against an
// independently computed reference (the stable invariant subspace of the symplectic matrix, Vaughan's
// method), plus the zero-order-hold discretisation against a series.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "scara/common/error.h"
#include "scara/control/lqr_controller.h"
#include "scara/common/riccati.h"
#include "scara/model/pendulum.h"
#include "test_util.h"

namespace scara {
namespace {

// P from the eigenvectors of Z = [Phi + G Phi^-T Q, -G Phi^-T; -Phi^-T Q, Phi^-T], G = Gamma R^-1 Gamma^T:
// with the n eigenvectors [U1; U2] of eigenvalues inside the unit circle, P = U2 U1^-1.
Eigen::MatrixXd ReferenceDare(const DiscreteSystem& s, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  const int n = static_cast<int>(s.Phi.rows());
  const Eigen::MatrixXd G = s.Gamma * R.inverse() * s.Gamma.transpose();
  const Eigen::MatrixXd FiT = s.Phi.inverse().transpose();
  Eigen::MatrixXd Z(2 * n, 2 * n);
  Z << s.Phi + G * FiT * Q, -G * FiT, -FiT * Q, FiT;
  const Eigen::ComplexEigenSolver<Eigen::MatrixXd> es(Z);
  Eigen::MatrixXcd V(2 * n, n);
  int k = 0;
  for (int i = 0; i < 2 * n; ++i) {
    if (std::abs(es.eigenvalues()[i]) < 1.0) V.col(k++) = es.eigenvectors().col(i);
  }
  EXPECT_EQ(k, n);
  const Eigen::MatrixXcd P = V.bottomRows(n) * V.topRows(n).inverse();
  EXPECT_LT(P.imag().norm(), 1e-8 * P.norm());
  return P.real();
}

TEST(Riccati, DiscretisationMatchesTheSeries) {
  const PlanarLinearModel m = PlanarPendulumModel(testing::DefaultRobot().model.pendulum, 9.81);
  const double T = 0.002;
  const DiscreteSystem d = DiscretizeZeroOrderHold(m.A, m.B, T);
  Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(4, 4), gamma = Eigen::MatrixXd::Zero(4, 1);
  Eigen::MatrixXd term = Eigen::MatrixXd::Identity(4, 4);
  double fact = 1;
  for (int k = 1; k < 20; ++k) {
    gamma += term * m.B * T / (fact * k);  // sum A^(k-1) T^k / k! B
    term = term * m.A * T;
    fact *= k;
    phi += term / fact;
  }
  EXPECT_LT((d.Phi - phi).norm(), 1e-14);
  EXPECT_LT((d.Gamma - gamma).norm(), 1e-14);
}

TEST(Riccati, SolvesThePlanarPendulumLqr) {
  const RobotFile& robot = testing::DefaultRobot();
  const LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const DiscreteSystem& s = lqr.discrete_model();
  const Eigen::MatrixXd Q = robot.control.lqr.q.asDiagonal().toDenseMatrix();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, robot.control.lqr.r);
  const DiscreteLqr& sol = lqr.lqr();
  // Residual of the DARE, relative to P.
  EXPECT_LT(DareResidual(s, Q, R, sol.P).cwiseAbs().maxCoeff(), 1e-9 * sol.P.cwiseAbs().maxCoeff());
  // P symmetric positive definite.
  EXPECT_LT((sol.P - sol.P.transpose()).norm(), 1e-9 * sol.P.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sol.P).eigenvalues().minCoeff(), 0.0);
  // Closed-loop poles inside the unit circle (and the open loop has one outside: the inverted pendulum).
  EXPECT_LT((s.Phi - s.Gamma * sol.K).eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(s.Phi.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  // The same P and K from the symplectic eigenvector method.
  const Eigen::MatrixXd P_ref = ReferenceDare(s, Q, R);
  EXPECT_LT((sol.P - P_ref).norm(), 1e-7 * P_ref.norm());
  const Eigen::MatrixXd K_ref =
      (R + s.Gamma.transpose() * P_ref * s.Gamma).inverse() * s.Gamma.transpose() * P_ref * s.Phi;
  EXPECT_LT((sol.K - K_ref).norm(), 1e-7 * K_ref.norm());
  // Signs a control engineer expects with these conventions: lean toward +x -> accelerate toward +x.
  // u = K (X0 - X) = -K X: a positive angle must give a positive pivot acceleration, so K(0) < 0.
  EXPECT_LT(lqr.gain()[0], 0.0);
}

TEST(Riccati, RandomSystemsAgreeWithTheReference) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 2 + trial % 5, m = 1 + trial % 2;
    Eigen::MatrixXd A(n, n), B(n, m), Qh(n, n), Rh(m, m);
    for (int i = 0; i < A.size(); ++i) A.data()[i] = n01(rng);
    for (int i = 0; i < B.size(); ++i) B.data()[i] = n01(rng);
    for (int i = 0; i < Qh.size(); ++i) Qh.data()[i] = n01(rng);
    for (int i = 0; i < Rh.size(); ++i) Rh.data()[i] = n01(rng);
    const Eigen::MatrixXd Q = Qh * Qh.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd R = Rh * Rh.transpose() + 0.1 * Eigen::MatrixXd::Identity(m, m);
    const DiscreteSystem s = DiscretizeZeroOrderHold(A, B, 0.1);
    const DiscreteLqr sol = SolveDiscreteLqr(s, Q, R);
    const Eigen::MatrixXd P_ref = ReferenceDare(s, Q, R);
    EXPECT_LT((sol.P - P_ref).norm(), 1e-6 * P_ref.norm()) << "trial " << trial;
  }
}

TEST(Riccati, RejectsBadInput) {
  const DiscreteSystem s{Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Zero(2, 1)};
  // (I, 0) is not stabilisable with Q > 0... the iteration grows without bound.
  EXPECT_THROW(SolveDiscreteLqr({2.0 * Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Zero(2, 1)},
                                Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1)),
               Error);
  EXPECT_THROW(SolveDiscreteLqr(s, Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Identity(1, 1)), Error);
  EXPECT_THROW(SolveDiscreteLqr(s, Eigen::MatrixXd::Identity(2, 2), -Eigen::MatrixXd::Identity(1, 1)), Error);
}

}  // namespace
}  // namespace scara
