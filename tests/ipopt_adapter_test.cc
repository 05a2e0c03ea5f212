// The NMPC's Ipopt TNLP (ocp/src/ipopt_adapter.h), called as Ipopt calls it, on the robot file's problem
// (the smooth workspace penalty), with the workspace slacks and with the hard workspace: the objective's
// gradient and the constraints' Jacobian (the sparse pattern with its values) agree with central differences
// of eval_f and eval_g at a point off the trajectory whose nodes straddle the workspace's x and reach limits,
// so that the derivatives Ipopt steps with are those of the functions it measures progress by.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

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

}  // namespace
}  // namespace scara
