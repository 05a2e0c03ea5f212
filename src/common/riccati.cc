#include "scara/common/riccati.h"

#include <cmath>

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

#include "scara/common/error.h"

namespace scara {

DiscreteSystem DiscretizeZeroOrderHold(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double T) {
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  SCARA_THROW_UNLESS(A.cols() == n && B.rows() == n, "DiscretizeZeroOrderHold: A must be n x n and B n x m");
  SCARA_THROW_UNLESS(std::isfinite(T) && T > 0, "DiscretizeZeroOrderHold: the sample period must be > 0 s");
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = A * T;
  aug.topRightCorner(n, m) = B * T;
  const Eigen::MatrixXd e = aug.exp();
  return {e.topLeftCorner(n, n), e.topRightCorner(n, m)};
}

Eigen::MatrixXd DareResidual(const DiscreteSystem& s, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                             const Eigen::MatrixXd& P) {
  const Eigen::MatrixXd& F = s.Phi;
  const Eigen::MatrixXd& G = s.Gamma;
  const Eigen::MatrixXd S = R + G.transpose() * P * G;
  return F.transpose() * P * F - F.transpose() * P * G * S.ldlt().solve(G.transpose() * P * F) + Q - P;
}

DiscreteLqr SolveDiscreteLqr(const DiscreteSystem& sys, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  const Eigen::Index n = sys.Phi.rows(), m = sys.Gamma.cols();
  SCARA_THROW_UNLESS(
      sys.Phi.cols() == n && sys.Gamma.rows() == n && Q.rows() == n && Q.cols() == n && R.rows() == m &&
          R.cols() == m,
      "SolveDiscreteLqr: expected Phi n x n, Gamma n x m, Q n x n, R m x m with n = " << n << ", m = " << m);
  SCARA_THROW_UNLESS(Q.allFinite() && R.allFinite() && sys.Phi.allFinite() && sys.Gamma.allFinite(),
                     "SolveDiscreteLqr: the matrices must be finite");
  SCARA_THROW_UNLESS((Q - Q.transpose()).norm() <= 1e-12 * (1 + Q.norm()),
                     "SolveDiscreteLqr: Q must be symmetric");
  SCARA_THROW_UNLESS(
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Q).eigenvalues().minCoeff() >= -1e-12 * Q.norm(),
      "SolveDiscreteLqr: Q must be positive semidefinite");
  SCARA_THROW_UNLESS(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(R).eigenvalues().minCoeff() > 0,
                     "SolveDiscreteLqr: R must be positive definite");
  // Structure-preserving doubling: A_0 = Phi, G_0 = Gamma R^-1 Gamma^T, H_0 = Q;
  //   W = I + G_k H_k;  A_{k+1} = A_k W^-1 A_k;  G_{k+1} = G_k + A_k W^-1 G_k A_k^T;
  //   H_{k+1} = H_k + A_k^T H_k W^-1 A_k;  H_k -> P.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd A = sys.Phi;
  Eigen::MatrixXd G = sys.Gamma * R.ldlt().solve(sys.Gamma.transpose());
  Eigen::MatrixXd H = Q;
  DiscreteLqr out;
  for (int k = 0; k < 100; ++k) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + G * H);
    const Eigen::MatrixXd WiA = W.solve(A);
    const Eigen::MatrixXd WiG = W.solve(G);
    const Eigen::MatrixXd H_next = H + A.transpose() * H * WiA;
    G = G + A * WiG * A.transpose();
    A = A * WiA;
    const double change = (H_next - H).norm() / std::max(1.0, H_next.norm());
    H = 0.5 * (H_next + H_next.transpose());
    G = 0.5 * (G + G.transpose()).eval();
    out.iterations = k + 1;
    SCARA_THROW_UNLESS(H.allFinite(),
                       "SolveDiscreteLqr: the Riccati iteration diverged (is (Phi, Gamma) "
                       "stabilisable and (Phi, Q) detectable?)");
    if (change < 1e-15) break;
  }
  out.P = H;
  const Eigen::MatrixXd S = R + sys.Gamma.transpose() * H * sys.Gamma;
  out.K = S.ldlt().solve(sys.Gamma.transpose() * H * sys.Phi);
  out.residual = DareResidual(sys, Q, R, H).cwiseAbs().maxCoeff() / std::max(1.0, H.cwiseAbs().maxCoeff());
  SCARA_THROW_UNLESS(out.residual < 1e-8,
                     "SolveDiscreteLqr: no stabilising solution found (relative residual "
                         << out.residual << " after " << out.iterations << " doublings)");
  out.closed_loop_pole_moduli = (sys.Phi - sys.Gamma * out.K).eigenvalues().cwiseAbs();
  SCARA_THROW_UNLESS(out.closed_loop_pole_moduli.maxCoeff() < 1.0,
                     "SolveDiscreteLqr: the closed loop is not stable (largest pole modulus "
                         << out.closed_loop_pole_moduli.maxCoeff() << ")");
  return out;
}

}  // namespace scara
