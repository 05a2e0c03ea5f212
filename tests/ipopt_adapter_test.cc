// The NMPC's Ipopt TNLP (ocp/src/ipopt_adapter.h), called as Ipopt calls it, on the robot file's problem
// (the smooth workspace penalty), with the workspace slacks and with the hard workspace: the objective's
// gradient and the constraints' Jacobian (the sparse pattern with its values) agree with central differences
// of eval_f and eval_g at a point off the trajectory whose nodes straddle the workspace's x and reach limits,
// so that the derivatives Ipopt steps with are those of the functions it measures progress by; and the
// deadline's two readings: of Ipopt's termination test, against the test itself, and of the next iteration,
// predicted from the recent solves' iterations.
#include <chrono>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include <coin/IpIpoptApplication.hpp>

#include "../ocp/src/ipopt_adapter.h"
#include "scara/model/arm_kinematics.h"
#include "test_util.h"

namespace scara {
namespace {

void ExpectDerivativesMatchDifferences(const OcpParams& problem) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, problem);
  internal::OcpNlp nlp(ocp, robot.control.mpc.solver);
  const Eigen::Vector2d p0(0.69, 0.25);  // m: 1 cm inside x_max, 1.6 cm inside the reach
  const TerminalCost terminal = ocp.Terminal(p0, Elbow::kPositive);

  // A trajectory near the set point's rest, perturbed: joint angles of the pivot p0 (the perturbations move
  // it by a few cm, across the limits), tilts, rates and torques at random, slacks positive.
  std::mt19937 rng(21);
  std::normal_distribution<double> g(0.0, 1.0);
  const State<double> rest = terminal.x_ref;
  Eigen::VectorXd z(ocp.num_variables());
  for (int k = 0; k <= ocp.horizon(); ++k) {
    State<double> x = rest;
    for (int i = 0; i < kStateSize; ++i) x[i] += 0.05 * g(rng);
    z.segment<kStateSize>(ocp.state_index(k)) = x;
    if (k < ocp.horizon()) z.segment<kControlSize>(ocp.control_index(k)) << 3 * g(rng), 2 * g(rng);
  }
  for (int i = ocp.num_trajectory_variables(); i < ocp.num_variables(); ++i) z[i] = 0.01 + 0.01 * std::abs(g(rng));
  nlp.SetProblem(z.segment<kStateSize>(0), p0, terminal);

  Ipopt::Index n = 0, m = 0, nnz_jac = 0, nnz_h = 0;
  Ipopt::TNLP::IndexStyleEnum style;
  ASSERT_TRUE(nlp.get_nlp_info(n, m, nnz_jac, nnz_h, style));
  ASSERT_EQ(n, ocp.num_variables());
  ASSERT_EQ(m, ocp.num_constraints());

  Eigen::VectorXd grad(n);
  ASSERT_TRUE(nlp.eval_grad_f(n, z.data(), true, grad.data()));
  std::vector<Ipopt::Index> rows(nnz_jac), cols(nnz_jac);
  std::vector<double> values(nnz_jac);
  ASSERT_TRUE(nlp.eval_jac_g(n, nullptr, false, m, nnz_jac, rows.data(), cols.data(), nullptr));
  ASSERT_TRUE(nlp.eval_jac_g(n, z.data(), false, m, nnz_jac, nullptr, nullptr, values.data()));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
  for (int e = 0; e < nnz_jac; ++e) {
    ASSERT_GE(rows[e], 0);
    ASSERT_LT(rows[e], m);
    ASSERT_GE(cols[e], 0);
    ASSERT_LT(cols[e], n);
    J(rows[e], cols[e]) += values[e];
  }

  const double h = 1e-6;
  double f_plus = 0, f_minus = 0;
  Eigen::VectorXd g_plus(m), g_minus(m);
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd zp = z, zm = z;
    zp[j] += h;
    zm[j] -= h;
    ASSERT_TRUE(nlp.eval_f(n, zp.data(), true, f_plus));
    ASSERT_TRUE(nlp.eval_g(n, zp.data(), false, m, g_plus.data()));
    ASSERT_TRUE(nlp.eval_f(n, zm.data(), true, f_minus));
    ASSERT_TRUE(nlp.eval_g(n, zm.data(), false, m, g_minus.data()));
    const double df = (f_plus - f_minus) / (2 * h);
    EXPECT_NEAR(grad[j], df, 1e-5 * (1 + std::abs(df))) << "variable " << j;
    const Eigen::VectorXd dg = (g_plus - g_minus) / (2 * h);
    EXPECT_LT((J.col(j) - dg).cwiseAbs().maxCoeff(), 1e-5 * (1 + dg.cwiseAbs().maxCoeff())) << "variable " << j;
  }
  // eval_f is the problem's objective.
  double f = 0;
  ASSERT_TRUE(nlp.eval_f(n, z.data(), true, f));
  EXPECT_EQ(f, ocp.Objective(z, p0, terminal));
}

TEST(OcpNlp, GradientAndJacobianAreTheDifferencesOfTheObjectiveAndConstraints) {
  ExpectDerivativesMatchDifferences(testing::DefaultRobot().control.mpc.problem);
}

TEST(OcpNlp, GradientAndJacobianAreTheDifferencesOfTheObjectiveAndConstraintsWithTheWorkspaceSlacks) {
  OcpParams slacks = testing::DefaultRobot().control.mpc.problem;
  slacks.workspace_penalty_width = 0;
  ExpectDerivativesMatchDifferences(slacks);
}

TEST(OcpNlp, GradientAndJacobianAreTheDifferencesOfTheObjectiveAndConstraintsWithTheHardWorkspace) {
  OcpParams hard = testing::DefaultRobot().control.mpc.problem;
  hard.workspace_penalty = 0;
  ExpectDerivativesMatchDifferences(hard);
}

// The deadline's reading of Ipopt's termination test against the test itself: over cold solves to
// convergence, with Ipopt's default complementarity tolerance and with a much tighter one (set in Ipopt's
// options and in the Termination alike), the first iterate the deadline reads as ending the solve is the
// solve's last.
TEST(OcpNlp, TheDeadlineReadsIpoptsTerminationTestAsIpoptDoes) {
  const RobotFile& robot = testing::DefaultRobot();
  const NmpcSolverOptions& options = robot.control.mpc.solver;
  const OptimalControlProblem ocp(robot.model, robot.workspace, robot.control.mpc.problem);
  const Ipopt::SmartPtr<internal::OcpNlp> nlp = new internal::OcpNlp(ocp, options);
  const Eigen::Vector2d p0(0.45, 0.1);
  const TerminalCost terminal = ocp.Terminal(p0, Elbow::kPositive);
  State<double> x0 = terminal.x_ref;
  x0[2] = 0.05;  // rad: a tilt to recover from
  Eigen::VectorXd z = Eigen::VectorXd::Zero(ocp.num_variables());
  for (int k = 0; k <= ocp.horizon(); ++k) z.segment<kStateSize>(ocp.state_index(k)) = x0;
  const Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetNumericValue("tol", options.tolerance);
  app->Options()->SetNumericValue("constr_viol_tol", options.tolerance);
  ASSERT_EQ(app->Initialize(""), Ipopt::Solve_Succeeded);
  std::vector<int> iterations;
  for (const double compl_inf_tol : {1e-4, 1e-10}) {
    app->Options()->SetNumericValue("compl_inf_tol", compl_inf_tol);
    internal::OcpNlp::Termination termination;
    termination.constr_viol_tol = options.tolerance;
    termination.compl_inf_tol = compl_inf_tol;
    nlp->SetTermination(termination);
    nlp->SetProblem(x0, p0, terminal);
    nlp->SetStart(z, false, Eigen::VectorXd(), Eigen::VectorXd(), Eigen::VectorXd());
    nlp->ResetCounters();
    nlp->SetDeadline(std::chrono::steady_clock::now(), 10.0);
    ASSERT_EQ(app->OptimizeTNLP(nlp), Ipopt::Solve_Succeeded) << "compl_inf_tol " << compl_inf_tol;
    EXPECT_GE(nlp->iterations(), 2);
    EXPECT_EQ(nlp->ending_iterate(), nlp->iterations()) << "compl_inf_tol " << compl_inf_tol;
    iterations.push_back(nlp->iterations());
  }
  EXPECT_GT(iterations[1], iterations[0]);  // the tighter tolerance took iterations more
}

// Ipopt's intermediate callback at the iterates of two solves, timed by sleeping: once the solver's recent
// iterations took 60 ms each, a solve stops at its first iterate when less than that is left before its
// deadline, although its own set-up took almost nothing; with more left it goes on. (Without an IpoptData,
// no iterate counts as one Ipopt's test ends the solve at.)
TEST(OcpNlp, TheRecentSolvesIterationsPredictTheNextIterationBeforeTheSolveHasTimedOne) {
  using Clock = std::chrono::steady_clock;
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, robot.control.mpc.problem);
  internal::OcpNlp nlp(ocp, robot.control.mpc.solver);
  const auto callback = [&nlp](int iter) {
    return nlp.intermediate_callback(Ipopt::RegularMode, iter, 0, 1, 1, 0.1, 0, 0, 1, 1, 0, nullptr, nullptr);
  };
  const auto iteration = std::chrono::milliseconds(60);
  nlp.ResetCounters();
  nlp.SetDeadline(Clock::now(), 10.0);
  ASSERT_TRUE(callback(0));
  for (int iter = 1; iter <= 2; ++iter) {
    std::this_thread::sleep_for(iteration);
    ASSERT_TRUE(callback(iter));
  }

  nlp.ResetCounters();
  nlp.SetDeadline(Clock::now(), 0.5);  // s: several iterations
  EXPECT_TRUE(callback(0));
  EXPECT_FALSE(nlp.deadline_hit());

  nlp.ResetCounters();
  nlp.SetDeadline(Clock::now(), 0.05);  // s: less than an iteration
  EXPECT_FALSE(callback(0));
  EXPECT_TRUE(nlp.deadline_hit());
  EXPECT_EQ(nlp.iterations(), 0);
}

}  // namespace
}  // namespace scara
