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

// The hard workspace on a uniform grid of 25 x 0.03 s: on a uniform grid the recursion at the rest is
// stationary, and the hard constraint's curvature is what these tests separate from the slack's.
MpcParams Tight() {
  MpcParams p = testing::DefaultRobot().control.mpc;
  p.problem.horizon = 25;
  p.problem.interval = 0.03;
  p.problem.first_interval = 0.03;
  p.problem.workspace_penalty = 0;
  p.solver.max_solve_time = 10.0;
  p.solver.max_iterations = 500;
  p.solver.tolerance = 1e-8;  // differences of solutions divided by the step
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
    NmpcSolver a(ocp, Tight().solver), b(ocp, Tight().solver);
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

// A problem solved cold from x0 toward p0 (m); the gains of its solution and, by differences, the reference.
struct Solved {
  Solved(const MpcParams& params, const Eigen::Vector2d& set_point, const State<double>& start)
      : ocp(testing::DefaultRobot().model, testing::DefaultRobot().workspace, params.problem),
        solver(ocp, params.solver),
        p0(set_point),
        x0(start),
        s(solver.Solve(x0, p0, 0.0, false)) {}
  std::vector<ControlGain> Gains(ConstraintCurvature curvature) const {
    return PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), curvature);
  }
  ControlGain Reference() const { return SensitivityByDifferences(ocp, x0, p0); }

  const OptimalControlProblem ocp;
  NmpcSolver solver;
  const Eigen::Vector2d p0;
  const State<double> x0;
  const NmpcSolution s;  // a copy: the solver's own is overwritten by the next solve
};

// The set point 4 cm inside x_max and the pendulum leaning toward it (as in
// NmpcSolver.KeepsTheWorkspaceAndTorqueLimitsWithThemActive): the plan rides x_max.
Eigen::Vector2d EdgeSetPoint() { return {testing::DefaultRobot().workspace.x_max - 0.04, 0.1}; }
State<double> LeaningToTheEdge() {
  State<double> x = RestOver(EdgeSetPoint());
  x[3] = 0.05;
  return x;
}

TEST(PlanFeedback, AtTheUprightRestEveryGainIsTheTerminalLqr) {
  const Eigen::Vector2d p0(0.45, 0.1);
  const Solved rest(Tight(), p0, RestOver(p0));
  ASSERT_TRUE(Usable(rest.s.status)) << rest.s.ipopt_status;
  const std::vector<ControlGain> K = rest.Gains(ConstraintCurvature::kAll);
  ASSERT_EQ(static_cast<int>(K.size()), rest.ocp.horizon());
  // The Riccati recursion started from the DARE's P stays there (up to RK4 against the exact discretisation).
  for (int k = 0; k < rest.ocp.horizon(); ++k) {
    EXPECT_LT(RelativeError(K[k], rest.solver.terminal().K), 1e-4) << "interval " << k;
  }
}

TEST(PlanFeedback, MatchesTheSolutionsSensitivityToTheState) {
  const Eigen::Vector2d p0(0.45, 0.1);
  State<double> x0 = RestOver(p0);
  x0[2] = 0.03;
  x0[3] = -0.02;
  const Solved tilted(Tight(), p0, x0);
  ASSERT_TRUE(Usable(tilted.s.status)) << tilted.s.ipopt_status;
  const ControlGain K0 = tilted.Gains(ConstraintCurvature::kAll)[0], reference = tilted.Reference();
  // Measured 0.8 % (the Gauss-Newton Hessian leaves out the dynamics' curvature); the gain of the rest is
  // 3.5 % away, so this tells the plan's linearisation from the equilibrium's.
  EXPECT_LT(RelativeError(K0, reference), 0.02) << "K_0\n" << K0 << "\n-du0/dx0\n" << reference;
  EXPECT_GT(RelativeError(tilted.solver.terminal().K, reference), 0.02);
}

TEST(PlanFeedback, WithTheWorkspaceLimitActiveTheBarrierCurvatureMakesItTheConstrainedSensitivity) {
  const Solved edge(Tight(), EdgeSetPoint(), LeaningToTheEdge());
  ASSERT_TRUE(Usable(edge.s.status)) << edge.s.ipopt_status;
  double largest_x = -1e9;
  for (int k = 1; k <= edge.ocp.horizon(); ++k) {
    largest_x = std::max(largest_x,
                         edge.ocp.PathConstraint(edge.s.z.segment<kStateSize>(edge.ocp.state_index(k)))[1]);
  }
  ASSERT_GT(largest_x, testing::DefaultRobot().workspace.x_max - 1e-6);  // active
  const ControlGain reference = edge.Reference(), K0 = edge.Gains(ConstraintCurvature::kAll)[0];
  EXPECT_LT(RelativeError(K0, reference), 0.02) << "K_0\n" << K0 << "\n-du0/dx0\n" << reference;  // 0.4 %
  // Without the constraints' curvature: the LQR of the cost and the dynamics alone (measured 55 % off).
  EXPECT_GT(RelativeError(edge.Gains(ConstraintCurvature::kNone)[0], reference), 0.2);
}

TEST(PlanFeedback, WithTheSoftWorkspaceItsSlackCombinesWithTheConstraint) {
  MpcParams soft = Tight();
  soft.problem.workspace_penalty = 5.0;  // per m: low enough that the plan uses slack (measured: 1.6 mm)
  soft.problem.workspace_penalty_width = 0;
  const Solved edge(soft, EdgeSetPoint(), LeaningToTheEdge());
  ASSERT_TRUE(Usable(edge.s.status)) << edge.s.ipopt_status;
  ASSERT_GT(edge.s.workspace_slack, 1e-4);  // m: the slack is in use
  const ControlGain reference = edge.Reference(), K0 = edge.Gains(ConstraintCurvature::kAll)[0];
  EXPECT_LT(RelativeError(K0, reference), 0.02) << "K_0\n" << K0 << "\n-du0/dx0\n" << reference;  // 0.5 %
  EXPECT_GT(RelativeError(edge.Gains(ConstraintCurvature::kNone)[0], reference), 0.1);            // 30 %
}

TEST(PlanFeedback, ASaturatedTorqueGetsNoFeedback) {
  // As in NmpcSolver.KeepsTheWorkspaceAndTorqueLimitsWithThemActive: a large tilt, a joint at full torque.
  const Eigen::Vector2d p0(0.45, 0.1);
  State<double> x0 = RestOver(p0);
  x0[2] = 0.25;
  x0[6] = 0.5;
  const Solved hard(Tight(), p0, x0);
  ASSERT_TRUE(Usable(hard.s.status)) << hard.s.ipopt_status;
  const std::vector<ControlGain> with = hard.Gains(ConstraintCurvature::kTorqueLimits);
  const std::vector<ControlGain> without = hard.Gains(ConstraintCurvature::kNone);
  int saturated = 0;
  for (int k = 0; k < hard.ocp.horizon(); ++k) {
    for (int i = 0; i < kControlSize; ++i) {
      const double u = hard.s.z[hard.ocp.control_index(k) + i];
      if (std::abs(u) < testing::DefaultRobot().model.arm.torque_limit[i] * (1 - 1e-6)) continue;
      ++saturated;
      EXPECT_LT(with[k].row(i).norm(), 1e-3 * without[k].row(i).norm())
          << "interval " << k << ", joint " << i;
    }
  }
  EXPECT_GT(saturated, 0);
}

TEST(PlanFeedback, RejectsMultipliersThatDoNotFitTheProblem) {
  const Eigen::Vector2d p0(0.45, 0.1);
  const Solved rest(Tight(), p0, RestOver(p0));
  const Eigen::VectorXd short_lambda = rest.s.lambda.head(rest.s.lambda.size() - 1);
  try {
    PlanFeedbackGains(rest.ocp, {rest.s.z, rest.s.z_lower, rest.s.z_upper, short_lambda}, p0,
                      rest.solver.terminal(), ConstraintCurvature::kAll);
    FAIL() << "expected scara::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("constraint multipliers"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace scara
