// The plan's own local feedback (docs/control.md "Following a plan"): the time-varying LQR of the
// OptimalControlProblem's LQ approximation along a solution, so that between solves
//   u_k(x) = u_k* - K_k (x - x_k*)                         (x the state at node k's time, * the plan)
// (OCS2's scheme). The approximation, stage by stage:
//  - dynamics: the interval's exact Jacobian [A_k B_k] = dF/d(x, u) at (x_k*, u_k*);
//  - cost: the Gauss-Newton Hessian 2 J_r^T J_r of the stage residual (positive semidefinite, whatever
//    Hessian the solver used), the terminal cost's P at node N;
//  - constraints (ConstraintCurvature): the interior point's barrier curvature at its solution,
//    Sigma = z / (distance to the bound), the eliminated slack of Ipopt's KKT system. An active constraint
//    (z of order one, distance of order mu) weighs like an equality, an inactive one (z ~ mu / distance)
//    nothing; soft workspace rows combine with their slack's, and the smooth workspace's penalty enters
//    with its Gauss-Newton curvature, as the rows it stands for. With the torque limits only, a saturated
//    torque gets no feedback; with all of them the gains are the solution's sensitivity to the state with
//    the active set held (plan_feedback_test: within 1 % of re-solved differences, also with the workspace
//    limit active, where without the curvature they are 55 % off). As a feedback between solves that
//    sensitivity is too stiff near a workspace limit (it holds the state on the limit in both directions,
//    deadbeat-like; measured in docs/control.md), so the controller's default uses the torque limits only.
// Riccati, backward from S_N = P + Sigma_N:
//   Q_xx = H_xx + A^T S A,  Q_uu = H_uu + B^T S B,  Q_ux = H_ux + B^T S A,
//   K_k = Q_uu^-1 Q_ux,     S_k = Q_xx - Q_ux^T K_k.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "scara/ocp/optimal_control_problem.h"

namespace scara {

using ControlGain = Eigen::Matrix<double, kControlSize, kStateSize>;  // N m per state unit

// A primal-dual solution of the OCP's NLP in Ipopt's convention (NmpcSolution holds one): z the variables,
// z_lower/z_upper >= 0 the bound multipliers, lambda the constraint multipliers (L = f + lambda^T c, so
// lambda > 0 at an active upper bound, < 0 at an active lower one), rows as in the OCP's header.
struct PrimalDualPoint {
  const Eigen::VectorXd& z;
  const Eigen::VectorXd& z_lower;
  const Eigen::VectorXd& z_upper;
  const Eigen::VectorXd& lambda;
};

// Which constraints' barrier curvature enters: none (the LQR of the cost and the dynamics along the plan),
// the torque limits only, or all (with the bounds on the states and the workspace: the solution's own
// sensitivity, active set held).
enum class ConstraintCurvature { kNone, kTorqueLimits, kAll };

// K_0 .. K_{N-1} along the solution, toward the pivot set point p0 (m) with the terminal cost it was solved
// with. Throws scara::Error when the sizes do not fit the problem; the gains are not finite when the
// solution is not (the caller checks).
std::vector<ControlGain> PlanFeedbackGains(const OptimalControlProblem& ocp, const PrimalDualPoint& solution,
                                           const Eigen::Vector2d& p0, const TerminalCost& terminal,
                                           ConstraintCurvature curvature);

}  // namespace scara
