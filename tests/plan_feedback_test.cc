// The plan's own feedback gains (plan_feedback.h) with every constraint's curvature are the solution's
// sensitivity to the state: at the upright rest every gain is the terminal cost's LQR; from a tilt K_0
// matches -du_0/dx_0 by central differences of re-solved problems (Gauss-Newton against the exact
// sensitivity: within 2 %, measured 0.8 %); with the workspace limit active, hard or soft with its slack in
// use, the barrier curvature of the constraint is what makes them match (without it the gains are those of
// the unconstrained problem, 30-55 % off); a saturated torque gets no feedback.
#include <gtest/gtest.h>

#include "scara/common/error.h"
#include "scara/model/arm_kinematics.h"
#include "scara/ocp/nmpc_solver.h"
#include "scara/ocp/plan_feedback.h"
#include "test_util.h"

namespace scara {
namespace {

MpcParams Tight() {
  MpcParams p = testing::DefaultRobot().control.mpc;
  p.max_solve_time = 10.0;
  p.max_iterations = 500;
  p.tolerance = 1e-8;  // differences of solutions divided by the step
  return p;
}

State<double> RestOver(const Eigen::Vector2d& p0) {
  State<double> x = State<double>::Zero();
  x.head<2>() = InverseKinematics<double>(testing::DefaultRobot().model.arm, p0, Elbow::kPositive);
  return x;
}

// -du_0/dx_0 of the optimal plan, by central differences of cold solves (h in the state's units).
ControlGain SensitivityByDifferences(const OptimalControlProblem& ocp, const State<double>& x0,
                                     const Eigen::Vector2d& p0, double h = 1e-4) {
  ControlGain K;
  for (int i = 0; i < kStateSize; ++i) {
    State<double> up = x0, down = x0;
    up[i] += h;
    down[i] -= h;
    NmpcSolver a(ocp), b(ocp);
    const NmpcSolution& su = a.Solve(up, p0, 0.0, false);
    const NmpcSolution& sd = b.Solve(down, p0, 0.0, false);
    EXPECT_TRUE(Usable(su.status) && Usable(sd.status)) << "state entry " << i;
    K.col(i) = -(su.u0() - sd.u0()) / (2 * h);
  }
  return K;
}

double RelativeError(const ControlGain& K, const ControlGain& reference) {
  return (K - reference).norm() / reference.norm();
}

TEST(PlanFeedback, AtTheUprightRestEveryGainIsTheTerminalLqr) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, Tight());
  NmpcSolver solver(ocp);
  const Eigen::Vector2d p0(0.45, 0.1);
  const NmpcSolution& s = solver.Solve(RestOver(p0), p0, 0.0, false);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  const std::vector<ControlGain> K =
      PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kAll);
  ASSERT_EQ(static_cast<int>(K.size()), ocp.horizon());
  // The Riccati recursion started from the DARE's P stays there (up to RK4 against the exact discretisation).
  for (int k = 0; k < ocp.horizon(); ++k) {
    EXPECT_LT(RelativeError(K[k], solver.terminal().K), 1e-4) << "interval " << k;
  }
}

TEST(PlanFeedback, MatchesTheSolutionsSensitivityToTheState) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, Tight());
  const Eigen::Vector2d p0(0.45, 0.1);
  State<double> x0 = RestOver(p0);
  x0[2] = 0.03;
  x0[3] = -0.02;
  NmpcSolver solver(ocp);
  const NmpcSolution& s = solver.Solve(x0, p0, 0.0, false);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  const std::vector<ControlGain> K =
      PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kAll);
  const ControlGain reference = SensitivityByDifferences(ocp, x0, p0);
  // Measured 0.8 % (the Gauss-Newton Hessian leaves out the dynamics' curvature); the gain of the rest is
  // 3.5 % away, so this tells the plan's linearisation from the equilibrium's.
  EXPECT_LT(RelativeError(K[0], reference), 0.02) << "K_0\n" << K[0] << "\n-du0/dx0\n" << reference;
  EXPECT_GT(RelativeError(solver.terminal().K, reference), 0.02);
}

TEST(PlanFeedback, WithTheWorkspaceLimitActiveTheBarrierCurvatureMakesItTheConstrainedSensitivity) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, Tight());
  // As in NmpcSolver.KeepsTheWorkspaceAndTorqueLimitsWithThemActive: the plan rides x_max.
  const Eigen::Vector2d p0(robot.workspace.x_max - 0.04, 0.1);
  State<double> x0 = RestOver(p0);
  x0[3] = 0.05;
  NmpcSolver solver(ocp);
  const NmpcSolution& s = solver.Solve(x0, p0, 0.0, false);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  double largest_x = -1e9;
  for (int k = 1; k <= ocp.horizon(); ++k) {
    largest_x = std::max(largest_x, ocp.PathConstraint(s.z.segment<kStateSize>(ocp.state_index(k)))[1]);
  }
  ASSERT_GT(largest_x, robot.workspace.x_max - 1e-6);  // active
  const ControlGain reference = SensitivityByDifferences(ocp, x0, p0);
  const std::vector<ControlGain> K =
      PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kAll);
  EXPECT_LT(RelativeError(K[0], reference), 0.02) << "K_0\n" << K[0] << "\n-du0/dx0\n" << reference;  // 0.4 %
  // Without the constraints' curvature: the LQR of the cost and the dynamics alone (measured 55 % off).
  const std::vector<ControlGain> blind =
      PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kNone);
  EXPECT_GT(RelativeError(blind[0], reference), 0.2);
}

TEST(PlanFeedback, WithTheSoftWorkspaceItsSlackCombinesWithTheConstraint) {
  const RobotFile& robot = testing::DefaultRobot();
  MpcParams soft = Tight();
  soft.workspace_penalty = 5.0;  // per m: low enough that the plan uses slack (an independent review: 1.6 mm)
  const OptimalControlProblem ocp(robot.model, robot.workspace, soft);
  const Eigen::Vector2d p0(robot.workspace.x_max - 0.04, 0.1);
  State<double> x0 = RestOver(p0);
  x0[3] = 0.05;
  NmpcSolver solver(ocp);
  const NmpcSolution& s = solver.Solve(x0, p0, 0.0, false);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  ASSERT_GT(s.workspace_slack, 1e-4);  // m: the slack is in use
  const ControlGain reference = SensitivityByDifferences(ocp, x0, p0);
  const std::vector<ControlGain> K =
      PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kAll);
  EXPECT_LT(RelativeError(K[0], reference), 0.02) << "K_0\n" << K[0] << "\n-du0/dx0\n" << reference;
  const std::vector<ControlGain> blind =
      PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kNone);
  EXPECT_GT(RelativeError(blind[0], reference), 0.1);
}

TEST(PlanFeedback, ASaturatedTorqueGetsNoFeedback) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, Tight());
  // As in NmpcSolver.KeepsTheWorkspaceAndTorqueLimitsWithThemActive: a large tilt, a joint at full torque.
  const Eigen::Vector2d p0(0.45, 0.1);
  State<double> x0 = RestOver(p0);
  x0[2] = 0.25;
  x0[6] = 0.5;
  NmpcSolver solver(ocp);
  const NmpcSolution& s = solver.Solve(x0, p0, 0.0, false);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  const std::vector<ControlGain> with =
      PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kTorqueLimits);
  const std::vector<ControlGain> without =
      PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kNone);
  int saturated = 0;
  for (int k = 0; k < ocp.horizon(); ++k) {
    for (int i = 0; i < kControlSize; ++i) {
      const double u = s.z[ocp.control_index(k) + i];
      if (std::abs(u) < robot.model.arm.torque_limit[i] * (1 - 1e-6)) continue;
      ++saturated;
      EXPECT_LT(with[k].row(i).norm(), 1e-3 * without[k].row(i).norm())
          << "interval " << k << ", joint " << i;
    }
  }
  EXPECT_GT(saturated, 0);
}

TEST(PlanFeedback, RejectsMultipliersThatDoNotFitTheProblem) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, Tight());
  NmpcSolver solver(ocp);
  const Eigen::Vector2d p0(0.45, 0.1);
  const NmpcSolution& s = solver.Solve(RestOver(p0), p0, 0.0, false);
  const Eigen::VectorXd short_lambda = s.lambda.head(s.lambda.size() - 1);
  try {
    PlanFeedbackGains(ocp, {s.z, s.z_lower, s.z_upper, short_lambda}, p0, solver.terminal(),
                      ConstraintCurvature::kAll);
    FAIL() << "expected scara::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("constraint multipliers"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace scara
