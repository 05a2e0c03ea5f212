// The NMPC's optimal control problem as data (docs/control.md "NMPC"): the full coupled
// arm + pendulum model (the same CoupledModel the plant integrates), its multiple-shooting transcription with
// RK4, the costs, the constraints and the horizon. The solver (nmpc_solver.h) takes it by const reference;
// nothing in here knows about Ipopt.
//
// Decision variables, stage by stage (OCS2/acados order):
//   z = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N]      x_k in R^8 (state), u_k in R^2 (torque)
// with x_0 fixed to the estimate. u is the rigid-body joint torque tau_net the model sees; the controllers'
// friction compensation is added afterwards, as for the LQR.
//
// Interval 0 is first_interval s long, intervals 1..N-1 interval s (a short first interval resolves the torque
// the controller applies next, longer ones cover the pendulum's time scale with few nodes).
//
// Constraints:
//   dynamics     x_{k+1} - F_k(x_k, u_k) = 0,  F_k interval k of RK4 (rk4_steps steps), k = 0..N-1
//   workspace    reach_min <= |p(q_k)| <= reach_max, x_min <= p_x <= x_max, y_min <= p_y <= y_max, k = 1..N
//   bounds       joint angles and rates, torques, optionally |alpha|, |beta| <= tilt_bound
// Cost: sum_k |r(x_k, u_k)|^2 + 1/2 (x_N - x_ref)^T P (x_N - x_ref), with the stage residual
//   r = sqrt(w dt_k) * (alpha, beta | dalpha, dbeta | p - x0 | dp | dq | u)   (weights per second of horizon)
// and P the DARE solution of the coupled model linearised at the upright rest over the set point (with the
// stage cost's Hessian there as Q), so that the truncated horizon's tail is the LQR's cost-to-go.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "scara/model/coupled_model.h"
#include "scara/params/params.h"

namespace scara {

inline constexpr int kStageVars = kStateSize + kControlSize;  // 10: x_k, u_k
inline constexpr int kStageResiduals = 12;
inline constexpr int kPathConstraints = 3;  // |p|, p_x, p_y

using StageJacobian = Eigen::Matrix<double, kStateSize, kStageVars>;         // d F / d (x, u)
using ResidualJacobian = Eigen::Matrix<double, kStageResiduals, kStageVars>;  // d r / d (x, u)
using PathJacobian = Eigen::Matrix<double, kPathConstraints, 2>;              // d g / d q
using StateMatrix = Eigen::Matrix<double, kStateSize, kStateSize>;
using StageHessian = Eigen::Matrix<double, kStageVars, kStageVars>;

// The problem linearised at the upright rest over a set point (an equilibrium at zero torque: the arm moves
// in the horizontal plane): dx/dt = A dx + B du, and the Hessian of one regular interval's stage cost there.
struct EquilibriumLinearization {
  State<double> x_ref = State<double>::Zero();
  Eigen::MatrixXd A, B;  // 8 x 8, 8 x 2 (continuous time)
  Eigen::Matrix<double, kStageVars, kStageVars> H = Eigen::Matrix<double, kStageVars, kStageVars>::Zero();
};

// The terminal cost around the set point's equilibrium, and the LQR policy whose cost-to-go it is.
struct TerminalCost {
  State<double> x_ref = State<double>::Zero();  // upright at rest, the pivot at x0
  StateMatrix P = StateMatrix::Zero();          // 1/2 (x - x_ref)^T P (x - x_ref)
  // u = -K (x - x_ref), N m (torque held over each interval): the discrete LQR of the same Riccati solution.
  // The warm start extends a plan past its horizon with it (NmpcSolver).
  Eigen::Matrix<double, kControlSize, kStateSize> K = Eigen::Matrix<double, kControlSize, kStateSize>::Zero();
};

class OptimalControlProblem {
 public:
  // Throws scara::Error for inconsistent limits or weights.
  OptimalControlProblem(const ModelParams& nominal, const WorkspaceParams& workspace, const OcpParams& problem);

  int horizon() const { return params_.horizon; }
  // Length of interval k, s: k = 0 the first interval, k >= 1 the regular one (also past the horizon, k >= N,
  // where the warm start and the terminal cost continue the plan).
  double interval(int k) const { return k == 0 ? first_interval_ : params_.interval; }
  // Time of node k after node 0, s (k may pass N); horizon_time() = node_time(N).
  double node_time(int k) const { return k == 0 ? 0.0 : first_interval_ + (k - 1) * params_.interval; }
  double horizon_time() const { return node_time(horizon()); }
  // The interval that holds time t >= 0 s after node 0 (intervals continued past the horizon) and the time
  // into it, s.
  int IntervalAt(double t, double* into) const;
  const OcpParams& params() const { return params_; }
  const CoupledModel& model() const { return model_; }
  const WorkspaceParams& workspace() const { return workspace_; }

  // The workspace g(q) in [lower, upper] at every node k = 1..N, in one of three forms:
  //  - hard (workspace_penalty 0): constraint rows lower <= g <= upper;
  //  - slacks (workspace_penalty > 0, workspace_penalty_width 0): per node three slacks s_k >= 0 (after the
  //    trajectory in z) relax the rows, lower - s <= g <= upper + s, at the cost penalty * sum(s) (an exact
  //    L1 penalty: with the penalty above the constraints' multipliers, no slack is used unless the hard
  //    problem is infeasible);
  //  - smooth (workspace_penalty > 0, workspace_penalty_width w > 0): no rows and no slacks, the cost
  //    WorkspacePenalty instead, the L1 penalty smoothed over w. Twice differentiable, it has no kink where a
  //    slack leaves zero, the degenerate point that costs the interior point its long solves at the edge; it
  //    is not exact: where the hard problem's multiplier lambda exceeds penalty / 2 a plan passes the bound by
  //    about w log(lambda / (penalty - lambda)).
  bool workspace_slacks() const { return params_.workspace_penalty > 0 && params_.workspace_penalty_width == 0; }
  bool smooth_workspace() const { return params_.workspace_penalty > 0 && params_.workspace_penalty_width > 0; }
  int num_trajectory_variables() const { return kStageVars * horizon() + kStateSize; }
  int num_slacks() const { return workspace_slacks() ? kPathConstraints * horizon() : 0; }
  int num_variables() const { return num_trajectory_variables() + num_slacks(); }
  int state_index(int k) const { return kStageVars * k; }                // k = 0..N
  int control_index(int k) const { return kStageVars * k + kStateSize; }  // k = 0..N-1
  int slack_index(int k) const { return num_trajectory_variables() + kPathConstraints * (k - 1); }  // k = 1..N
  // Constraint rows: the dynamics defects, 8 per interval, then per node k = 1..N its path rows, g (hard) or
  // g - s <= upper and g + s >= lower (soft).
  int num_path_rows() const {
    return smooth_workspace() ? 0 : workspace_slacks() ? 2 * kPathConstraints : kPathConstraints;
  }
  int dynamics_row(int k) const { return kStateSize * k; }                                   // k = 0..N-1
  int path_row(int k) const { return dynamics_row(horizon()) + num_path_rows() * (k - 1); }  // k = 1..N
  int num_constraints() const { return (kStateSize + num_path_rows()) * horizon(); }

  // F_k(x, u) over interval k (k >= N: the regular interval), and [dF/dx, dF/du] when `jacobian` is not null
  // (exact: the chain rule through the RK4 stages, each stage's derivative from the model's terms in
  // StateAutoDiff and the mass-matrix solve in double; optimal_control_problem_test checks it against the
  // AutoDiff RK4 and finite differences).
  State<double> Step(int k, const State<double>& x, const Vec2<double>& u, StageJacobian* jacobian = nullptr) const;
  // The state `duration` s into interval k (0 <= duration <= interval(k)) under the constant torque u, by RK4
  // with the same step length as Step (the last step shortened): used to shift a plan in time and to follow it.
  State<double> Integrate(int k, const State<double>& x, const Vec2<double>& u, double duration) const;
  // The same with the regular interval's step length, for any duration >= 0 s: predictions over samples.
  State<double> Integrate(const State<double>& x, const Vec2<double>& u, double duration) const {
    return Integrate(horizon(), x, u, duration);
  }

  // The stage residual r(x, u) of interval k toward the pivot set point p0 (m), and dr/d(x, u) when
  // `jacobian` is not null.
  Eigen::Matrix<double, kStageResiduals, 1> StageResidual(int k, const State<double>& x, const Vec2<double>& u,
                                                          const Eigen::Vector2d& p0,
                                                          ResidualJacobian* jacobian = nullptr) const;
  // The linearisation at the rest over p0 (m); throws scara::Error when p0 is outside the reach.
  EquilibriumLinearization Linearize(const Eigen::Vector2d& p0, Elbow elbow) const;
  // The terminal cost for the set point p0 (m). Throws scara::Error when p0 is outside the reach.
  TerminalCost Terminal(const Eigen::Vector2d& p0, Elbow elbow) const;

  // The exact Hessian in (x, u) of  sigma |r(x, u)|^2 + nu^T F(x, u) + mu^T g(x)  (r the stage residual
  // toward p0, F one interval, g the node's path constraints), by SecondOrderAutoDiff: one stage's block of
  // the NLP's Lagrangian Hessian (nu = -lambda of the dynamics defect x_{k+1} - F(x_k, u_k)).
  StageHessian StageLagrangianHessian(int k, const State<double>& x, const Vec2<double>& u, const Eigen::Vector2d& p0,
                                      double sigma, const State<double>& nu, const Eigen::Vector3d& mu) const;
  // The Hessian in x of mu^T g(x) (the last node's path constraints; only the q block is not zero).
  StateMatrix PathHessian(const State<double>& x, const Eigen::Vector3d& mu) const;

  // g(q) = (|p|, p_x, p_y) and its bounds; dg/dq when `jacobian` is not null.
  Eigen::Vector3d PathConstraint(const State<double>& x, PathJacobian* jacobian = nullptr) const;
  Eigen::Vector3d path_lower() const;
  Eigen::Vector3d path_upper() const;
  // How far past its bounds g(x) is (m; 0 inside): the largest of g - upper, lower - g and 0.
  double WorkspaceExcess(const State<double>& x) const;
  // The smooth workspace's cost at one node: for each bound, with v its distance past it (m, > 0 outside)
  // and w the width, penalty * w * log(1 + exp(v / w)). When not null: its gradient in q, its Gauss-Newton
  // Hessian in q (penalty * sum phi''(v) dv/dq^T dv/dq, positive semi-definite), and its slopes in g, per
  // component of g (the multipliers mu of the rows it replaces: penalty * (phi'(g - upper) - phi'(lower -
  // g))); its exact Hessian in q is the Gauss-Newton one plus PathHessian(x, slopes). Nodes k = 1..N.
  double WorkspacePenalty(const State<double>& x, Eigen::Vector2d* gradient_q = nullptr,
                          Eigen::Matrix2d* gauss_newton_q = nullptr, Eigen::Vector3d* slopes_g = nullptr) const;

  // Bounds of a node's state and of the torques (+-inf where none).
  State<double> state_lower() const;
  State<double> state_upper() const;
  Vec2<double> control_lower() const { return -model_.params().arm.torque_limit; }
  Vec2<double> control_upper() const { return model_.params().arm.torque_limit; }

  // The objective of a whole trajectory z: the stage residuals' squares, the terminal cost and the
  // workspace's penalty (slacks or smooth; the solver's eval_f).
  double Objective(const Eigen::VectorXd& z, const Eigen::Vector2d& p0, const TerminalCost& terminal) const;

 private:
  CoupledModel model_;
  WorkspaceParams workspace_;
  OcpParams params_;
  double first_interval_;  // s, params_.first_interval_s()
};

}  // namespace scara
