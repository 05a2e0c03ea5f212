// Discrete-time LQR: zero-order-hold discretisation and the discrete algebraic Riccati equation
//   P = Phi^T P Phi - Phi^T P Gamma (R + Gamma^T P Gamma)^-1 Gamma^T P Phi + Q,
// solved by the structure-preserving doubling algorithm (Chu, Fan, Lin 2005), which converges quadratically
// for stabilisable, detectable pairs. The gain K = (R + Gamma^T P Gamma)^-1 Gamma^T P Phi gives u = -K x.
#pragma once

#include <Eigen/Core>

namespace scara {

struct DiscreteSystem {
  Eigen::MatrixXd Phi;  // x_{k+1} = Phi x_k + Gamma u_k
  Eigen::MatrixXd Gamma;
};

// Exact zero-order-hold discretisation of dx/dt = A x + B u over `sample_period` (s).
DiscreteSystem DiscretizeZeroOrderHold(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                       double sample_period);

struct DiscreteLqr {
  Eigen::MatrixXd P;  // the stabilising solution of the DARE
  Eigen::MatrixXd K;  // u = -K x
  int iterations = 0;
  double residual = 0;  // max |DARE(P)| / max(1, |P|)
  Eigen::VectorXd closed_loop_pole_moduli;  // |eig(Phi - Gamma K)|, each < 1
};

// Throws scara::Error when the sizes do not fit, Q is not symmetric positive semidefinite, R is not positive
// definite, or the iteration does not converge (the pair is not stabilisable/detectable).
DiscreteLqr SolveDiscreteLqr(const DiscreteSystem& sys, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

// The DARE's left side minus its right side, for checks.
Eigen::MatrixXd DareResidual(const DiscreteSystem& sys, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                             const Eigen::MatrixXd& P);

}  // namespace scara
