#include "scara/ocp/plan_feedback.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "scara/common/error.h"

namespace scara {
namespace {

// The smallest distance to a bound the barrier curvature divides by: a solution within the tolerance may sit
// on (or a hair past) its bound, where the interior point's own slack is of order mu.
constexpr double kMinDistance = 1e-9;

// z / distance, the curvature of the barrier -mu log(distance) at the solution (z distance = mu).
double Barrier(double multiplier, double distance) {
  return std::max(multiplier, 0.0) / std::max(distance, kMinDistance);
}

// The curvature of the bounds lo <= v <= hi with multipliers zl, zu (per entry; infinite bounds have none).
template <int Size>
Eigen::Matrix<double, Size, 1> BoundCurvature(const Eigen::Matrix<double, Size, 1>& v,
                                              const Eigen::Matrix<double, Size, 1>& lo,
                                              const Eigen::Matrix<double, Size, 1>& hi,
                                              const Eigen::Matrix<double, Size, 1>& zl,
                                              const Eigen::Matrix<double, Size, 1>& zu) {
  Eigen::Matrix<double, Size, 1> sigma = Eigen::Matrix<double, Size, 1>::Zero();
  for (int i = 0; i < Size; ++i) {
    if (std::isfinite(lo[i])) sigma[i] += Barrier(zl[i], v[i] - lo[i]);
    if (std::isfinite(hi[i])) sigma[i] += Barrier(zu[i], hi[i] - v[i]);
  }
  return sigma;
}

}  // namespace

std::vector<ControlGain> PlanFeedbackGains(const OptimalControlProblem& ocp, const PrimalDualPoint& sol,
                                           const Eigen::Vector2d& p0, const TerminalCost& terminal,
                                           ConstraintCurvature curvature) {
  const int N = ocp.horizon();
  const int n = ocp.num_variables();
  const int m = ocp.num_constraints();
  SCARA_THROW_UNLESS(
      sol.z.size() == n && sol.z_lower.size() == n && sol.z_upper.size() == n && sol.lambda.size() == m,
      "PlanFeedbackGains: expected " << n << " variables and multipliers and " << m
                                     << " constraint multipliers, got " << sol.z.size() << ", "
                                     << sol.z_lower.size() << ", " << sol.z_upper.size() << ", "
                                     << sol.lambda.size());
  const State<double> xlo = ocp.state_lower(), xhi = ocp.state_upper();
  const Vec2<double> ulo = ocp.control_lower(), uhi = ocp.control_upper();
  const Eigen::Vector3d glo = ocp.path_lower(), ghi = ocp.path_upper();

  // Node k's state curvature from its bounds and path constraints (k = 1..N; x_0 is fixed).
  auto node_curvature = [&](int k) {
    const int ix = ocp.state_index(k);
    const State<double> x = sol.z.segment<kStateSize>(ix);
    StateMatrix C = StateMatrix::Zero();
    C.diagonal() = BoundCurvature<kStateSize>(x, xlo, xhi, sol.z_lower.segment<kStateSize>(ix),
                                              sol.z_upper.segment<kStateSize>(ix));
    if (ocp.smooth_workspace()) {  // the penalty in place of the rows: its Gauss-Newton curvature
      Eigen::Matrix2d H;
      ocp.WorkspacePenalty(x, nullptr, &H);
      C.topLeftCorner<2, 2>() += H;
      return C;
    }
    PathJacobian dg;
    const Eigen::Vector3d g = ocp.PathConstraint(x, &dg);
    const int row = ocp.path_row(k);
    Eigen::Vector3d sigma;
    for (int i = 0; i < kPathConstraints; ++i) {
      const double l1 = sol.lambda[row + i];
      if (!ocp.workspace_slacks()) {  // lo <= g <= hi: lambda > 0 at the upper bound, < 0 at the lower
        sigma[i] = Barrier(l1, ghi[i] - g[i]) + Barrier(-l1, g[i] - glo[i]);
        continue;
      }
      // g - s <= hi (lambda_1 >= 0), g + s >= lo (lambda_2 <= 0), s >= 0: eliminating the slack's step ds
      // from 1/2 S1 (dg - ds)^2 + 1/2 S2 (dg + ds)^2 + 1/2 Ss ds^2 leaves 1/2 sigma dg^2.
      const double s = sol.z[ocp.slack_index(k) + i];
      const double s1 = Barrier(l1, ghi[i] - (g[i] - s));
      const double s2 = Barrier(-sol.lambda[row + kPathConstraints + i], (g[i] + s) - glo[i]);
      const double ss = Barrier(sol.z_lower[ocp.slack_index(k) + i], s);
      const double total = s1 + s2 + ss;
      sigma[i] = total > 0 ? s1 + s2 - (s1 - s2) * (s1 - s2) / total : 0.0;
    }
    C.topLeftCorner<2, 2>() += dg.transpose() * sigma.asDiagonal() * dg;
    return C;
  };

  std::vector<ControlGain> K(N);
  const bool states = curvature == ConstraintCurvature::kAll;
  const bool torques = curvature != ConstraintCurvature::kNone;
  StateMatrix S = terminal.P;
  if (states) S += node_curvature(N);
  for (int k = N - 1; k >= 0; --k) {
    const State<double> x = sol.z.segment<kStateSize>(ocp.state_index(k));
    const int iu = ocp.control_index(k);
    const Vec2<double> u = sol.z.segment<kControlSize>(iu);
    StageJacobian AB;
    ocp.Step(k, x, u, &AB);
    ResidualJacobian Jr;
    ocp.StageResidual(k, x, u, p0, &Jr);
    StageHessian H = 2.0 * Jr.transpose() * Jr;
    if (states && k >= 1) H.topLeftCorner<kStateSize, kStateSize>() += node_curvature(k);
    if (torques)
      H.bottomRightCorner<kControlSize, kControlSize>().diagonal() += BoundCurvature<kControlSize>(
          u, ulo, uhi, sol.z_lower.segment<kControlSize>(iu), sol.z_upper.segment<kControlSize>(iu));
    const auto A = AB.leftCols<kStateSize>();
    const auto B = AB.rightCols<kControlSize>();
    const StateMatrix Qxx = H.topLeftCorner<kStateSize, kStateSize>() + A.transpose() * S * A;
    const Eigen::Matrix2d Quu = H.bottomRightCorner<kControlSize, kControlSize>() + B.transpose() * S * B;
    const ControlGain Qux = H.bottomLeftCorner<kControlSize, kStateSize>() + B.transpose() * S * A;
    K[k] = Quu.ldlt().solve(Qux);
    S = Qxx - Qux.transpose() * K[k];
    S = 0.5 * (S + S.transpose()).eval();
  }
  return K;
}

}  // namespace scara
