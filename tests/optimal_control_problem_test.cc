// The optimal control problem's pieces against finite differences (Pinocchio-style derivative tests): the
// RK4 interval map and its Jacobian (also against forward-mode AutoDiff through RK4), the stage residual, the workspace constraint, the exact stage
// Hessian of the Lagrangian (second-order forward differentiation); the terminal cost is
// the Riccati cost-to-go of the linearised coupled model; the partial-interval integration that shifts plans.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "scara/common/riccati.h"
#include "scara/model/arm_kinematics.h"
#include "scara/ocp/optimal_control_problem.h"
#include "test_util.h"

namespace scara {
namespace {

OptimalControlProblem DefaultOcp() {
  const RobotFile& robot = testing::DefaultRobot();
  return OptimalControlProblem(robot.model, robot.workspace, robot.control.mpc.problem);
}

// Central differences of f over the 10 stage variables.
template <int Rows, typename F>
Eigen::Matrix<double, Rows, kStageVars> NumericJacobian(const F& f, const State<double>& x, const Vec2<double>& u) {
  Eigen::Matrix<double, Rows, kStageVars> J;
  const double h = 1e-6;
  for (int j = 0; j < kStageVars; ++j) {
    State<double> xp = x, xm = x;
    Vec2<double> up = u, um = u;
    if (j < kStateSize) {
      xp[j] += h;
      xm[j] -= h;
    } else {
      up[j - kStateSize] += h;
      um[j - kStateSize] -= h;
    }
    J.col(j) = (f(xp, up) - f(xm, um)) / (2 * h);
  }
  return J;
}

TEST(OptimalControlProblem, StepJacobianMatchesFiniteDifferences) {
  const OptimalControlProblem ocp = DefaultOcp();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> torque(-10.0, 10.0);
  for (int i = 0; i < 20; ++i) {
    const State<double> x = testing::RandomState(rng, 0.3, 1.5);
    const Vec2<double> u(torque(rng), torque(rng));
    StageJacobian J;
    const State<double> y = ocp.Step(1, x, u, &J);
    EXPECT_LT((y - ocp.Step(1, x, u)).norm(), 1e-12);
    const auto num = NumericJacobian<kStateSize>(
        [&](const State<double>& a, const Vec2<double>& b) { return ocp.Step(1, a, b); }, x, u);
    EXPECT_LT((J - num).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, num.cwiseAbs().maxCoeff())) << "state " << i;
  }
}

// The interval map by forward-mode AutoDiff through every RK4 step: an independent reference for Step's
// chain rule through the stages.
State<double> JetStep(const CoupledModel& model, const State<double>& x, const Vec2<double>& u, double h,
                      int steps, StageJacobian* jacobian) {
  State<AutoDiff> y;
  Vec2<AutoDiff> uj;
  for (int i = 0; i < kStateSize; ++i) y[i] = AutoDiff(x[i], i);
  for (int i = 0; i < kControlSize; ++i) uj[i] = AutoDiff(u[i], kStateSize + i);
  const AutoDiff dt(h / steps);
  for (int s = 0; s < steps; ++s) {
    const State<AutoDiff> k1 = model.Derivative<AutoDiff>(y, uj);
    const State<AutoDiff> k2 = model.Derivative<AutoDiff>(State<AutoDiff>(y + (dt * 0.5) * k1), uj);
    const State<AutoDiff> k3 = model.Derivative<AutoDiff>(State<AutoDiff>(y + (dt * 0.5) * k2), uj);
    const State<AutoDiff> k4 = model.Derivative<AutoDiff>(State<AutoDiff>(y + dt * k3), uj);
    y += (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  State<double> out;
  for (int i = 0; i < kStateSize; ++i) {
    out[i] = y[i].a;
    jacobian->row(i) = y[i].v.transpose();
  }
  return out;
}

TEST(OptimalControlProblem, StepJacobianIsTheAutoDiffJacobian) {
  const RobotFile& robot = testing::DefaultRobot();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> torque(-10.0, 10.0);
  for (int steps : {1, 3}) {
    OcpParams problem = robot.control.mpc.problem;
    problem.rk4_steps = steps;
    const OptimalControlProblem ocp(robot.model, robot.workspace, problem);
    for (int i = 0; i < 20; ++i) {
      const State<double> x = testing::RandomState(rng, 0.4, 2.0);
      const Vec2<double> u(torque(rng), torque(rng));
      StageJacobian J, J_jet;
      const State<double> y = ocp.Step(1, x, u, &J);
      const State<double> y_jet = JetStep(ocp.model(), x, u, problem.interval, steps, &J_jet);
      EXPECT_EQ(y, ocp.Step(1, x, u)) << "the value is the double step's, bit for bit";
      EXPECT_LT((y - y_jet).cwiseAbs().maxCoeff(), 1e-13);
      EXPECT_LT((J - J_jet).cwiseAbs().maxCoeff(), 1e-11 * std::max(1.0, J_jet.cwiseAbs().maxCoeff()))
          << "rk4_steps " << steps << ", state " << i;
    }
  }
}

TEST(OptimalControlProblem, ResidualAndPathJacobiansMatchFiniteDifferences) {
  const OptimalControlProblem ocp = DefaultOcp();
  const Eigen::Vector2d p0(0.45, 0.2);
  std::mt19937 rng(6);
  for (int i = 0; i < 20; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> u(3.0 * i - 30.0, 1.5);
    ResidualJacobian Jr;
    ocp.StageResidual(1, x, u, p0, &Jr);
    const auto num = NumericJacobian<kStageResiduals>(
        [&](const State<double>& a, const Vec2<double>& b) { return ocp.StageResidual(1, a, b, p0); }, x, u);
    EXPECT_LT((Jr - num).cwiseAbs().maxCoeff(), 1e-6);
    PathJacobian Jg;
    ocp.PathConstraint(x, &Jg);
    const auto gnum = NumericJacobian<kPathConstraints>(
        [&](const State<double>& a, const Vec2<double>&) { return ocp.PathConstraint(a); }, x, u);
    EXPECT_LT((Jg - gnum.leftCols<2>()).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT(gnum.rightCols<8>().cwiseAbs().maxCoeff(), 1e-9);  // only q enters
  }
}

// The smooth workspace penalty: the L1 penalty's values far from the bound (0 well inside, penalty times the
// distance well outside), penalty * w * log 2 on it; its gradient in q against central differences of the
// value, and against differences of that gradient its exact Hessian, the Gauss-Newton part plus the
// constraints' curvature under the slopes. Points along x across x_max and along the reach across its maximum.
TEST(OptimalControlProblem, TheSmoothWorkspacePenaltyIsTheL1PenaltySmoothed) {
  const RobotFile& robot = testing::DefaultRobot();
  OcpParams params = robot.control.mpc.problem;
  params.workspace_penalty = 300;
  params.workspace_penalty_width = 0.005;
  const OptimalControlProblem ocp(robot.model, robot.workspace, params);
  ASSERT_TRUE(ocp.smooth_workspace());
  ASSERT_FALSE(ocp.workspace_slacks());
  EXPECT_EQ(ocp.num_slacks(), 0);
  EXPECT_EQ(ocp.num_path_rows(), 0);
  EXPECT_EQ(ocp.num_constraints(), kStateSize * ocp.horizon());  // the dynamics only
  const double rho = 300, w = 0.005, x_max = robot.workspace.x_max;
  const auto at = [&](double px, double py) {
    State<double> x = State<double>::Zero();
    x.head<2>() = InverseKinematics<double>(robot.model.arm, Eigen::Vector2d(px, py), Elbow::kPositive);
    return x;
  };
  // penalty * w * log(1 + exp(v / w)) summed over the six bounds, v from the pivot's position.
  const WorkspaceParams& ws = robot.workspace;
  const auto formula = [&](double px, double py, double width) {
    const double r = std::hypot(px, py);
    double f = 0;
    for (double v : {r - ws.reach_max, ws.reach_min - r, px - ws.x_max, ws.x_min - px, py - ws.y_max, ws.y_min - py}) {
      f += rho * width * std::log1p(std::exp(v / width));
    }
    return f;
  };
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0.45, 0.1), Eigen::Vector2d(x_max, 0.0),
                                   Eigen::Vector2d(x_max + 0.01, -0.1), Eigen::Vector2d(0.52, 0.53)}) {
    EXPECT_NEAR(ocp.WorkspacePenalty(at(p.x(), p.y())), formula(p.x(), p.y(), w), 1e-9) << p.transpose();
  }
  EXPECT_LT(ocp.WorkspacePenalty(at(0.45, 0.1)), 1e-12);  // 25 cm inside every bound
  // Narrow, it is the L1 penalty: penalty times the distance outside, nothing inside.
  params.workspace_penalty_width = 1e-4;
  const OptimalControlProblem narrow(robot.model, robot.workspace, params);
  EXPECT_NEAR(narrow.WorkspacePenalty(at(x_max + 0.02, 0.0)), rho * 0.02, 1e-9);  // 3 cm inside the reach
  EXPECT_LT(narrow.WorkspacePenalty(at(x_max - 0.01, 0.0)), 1e-12);
  EXPECT_NEAR(ocp.WorkspaceExcess(at(x_max + 0.02, 0.1)), 0.02, 1e-9);
  EXPECT_EQ(ocp.WorkspaceExcess(at(x_max - 0.02, 0.1)), 0.0);
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(x_max - 0.004, 0.1), Eigen::Vector2d(x_max + 0.003, 0.1),
                                   Eigen::Vector2d(0.52, 0.52), Eigen::Vector2d(0.535, 0.53)}) {
    const State<double> x = at(p.x(), p.y());
    Eigen::Vector2d grad;
    Eigen::Matrix2d gauss_newton;
    Eigen::Vector3d slopes;
    ocp.WorkspacePenalty(x, &grad, &gauss_newton, &slopes);
    const Eigen::Matrix2d exact = gauss_newton + ocp.PathHessian(x, slopes).topLeftCorner<2, 2>();
    const double h = 1e-6;
    for (int j = 0; j < 2; ++j) {
      State<double> xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      const double df = (ocp.WorkspacePenalty(xp) - ocp.WorkspacePenalty(xm)) / (2 * h);
      EXPECT_NEAR(grad[j], df, 1e-6 * (1 + std::abs(df))) << "p = " << p.transpose() << ", q" << j + 1;
      Eigen::Vector2d gp, gm;
      ocp.WorkspacePenalty(xp, &gp);
      ocp.WorkspacePenalty(xm, &gm);
      const Eigen::Vector2d dgrad = (gp - gm) / (2 * h);
      EXPECT_LT((exact.col(j) - dgrad).cwiseAbs().maxCoeff(), 1e-4 * (1 + dgrad.cwiseAbs().maxCoeff()))
          << "p = " << p.transpose() << ", q" << j + 1;
    }
    EXPECT_GE(gauss_newton.eigenvalues().real().minCoeff(), -1e-9);  // positive semi-definite
  }
}

// The exact stage Hessian of sigma |r|^2 + nu^T F + mu^T g against central differences of its gradient,
// 2 sigma Jr^T r + dF^T nu + dg^T mu, built from the (separately tested) first-order Jet Jacobians.
TEST(OptimalControlProblem, StageLagrangianHessianMatchesDifferencesOfTheGradient) {
  const OptimalControlProblem ocp = DefaultOcp();
  const Eigen::Vector2d p0(0.45, 0.2);
  std::mt19937 rng(7);
  std::normal_distribution<double> unit(0.0, 1.0);
  auto gradient = [&](const State<double>& x, const Vec2<double>& u, double sigma, const State<double>& nu,
                      const Eigen::Vector3d& mu) {
    ResidualJacobian Jr;
    const Eigen::Matrix<double, kStageResiduals, 1> r = ocp.StageResidual(1, x, u, p0, &Jr);
    StageJacobian JF;
    ocp.Step(1, x, u, &JF);
    PathJacobian Jg;
    ocp.PathConstraint(x, &Jg);
    Eigen::Matrix<double, kStageVars, 1> g = 2 * sigma * Jr.transpose() * r + JF.transpose() * nu;
    g.head<2>() += Jg.transpose() * mu;
    return g;
  };
  for (int i = 0; i < 10; ++i) {
    const State<double> x = testing::RandomState(rng, 0.3, 1.5);
    const Vec2<double> u(8 * unit(rng), 4 * unit(rng));
    const double sigma = 0.5 + i;
    State<double> nu;
    for (int j = 0; j < kStateSize; ++j) nu[j] = 50 * unit(rng);
    const Eigen::Vector3d mu(unit(rng), unit(rng), unit(rng));
    const StageHessian H = ocp.StageLagrangianHessian(1, x, u, p0, sigma, nu, mu);
    EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    const auto num = NumericJacobian<kStageVars>(
        [&](const State<double>& a, const Vec2<double>& b) { return gradient(a, b, sigma, nu, mu); }, x, u);
    EXPECT_LT((H - num).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, num.cwiseAbs().maxCoeff())) << "point " << i;
    // Only the cost part: its Gauss-Newton term 2 Jr^T Jr plus the residuals' own curvature.
    ResidualJacobian Jr;
    ocp.StageResidual(1, x, u, p0, &Jr);
    const StageHessian Hc = ocp.StageLagrangianHessian(1, x, u, p0, 1.0, State<double>::Zero(), Eigen::Vector3d::Zero());
    EXPECT_GT((Hc - 2 * Jr.transpose() * Jr).norm(), 1e-9);  // the pivot residual is nonlinear in q
    // PathHessian is the q block of mu^T g and nothing else.
    const StateMatrix Hp = ocp.PathHessian(x, mu);
    const StageHessian Hg = ocp.StageLagrangianHessian(1, x, u, p0, 0.0, State<double>::Zero(), mu);
    EXPECT_LT((Hp - Hg.topLeftCorner<kStateSize, kStateSize>()).norm(), 1e-12);
    EXPECT_LT((Hp.bottomRightCorner<6, 6>().norm() + Hp.topRightCorner<2, 6>().norm()), 1e-12);
  }
}

TEST(OptimalControlProblem, TerminalCostIsTheRiccatiCostToGo) {
  const OptimalControlProblem ocp = DefaultOcp();
  const Eigen::Vector2d p0(0.45, 0.1);
  const TerminalCost t = ocp.Terminal(p0, Elbow::kPositive);
  // The reference is upright at rest over p0, and an equilibrium at zero torque.
  const Vec2<double> q_ref = t.x_ref.head<2>();
  EXPECT_LT((ForwardKinematics<double>(ocp.model().params().arm, q_ref) - p0).norm(), 1e-12);
  EXPECT_LT((ocp.Step(1, t.x_ref, Vec2<double>::Zero()) - t.x_ref).norm(), 1e-12);
  EXPECT_LT((t.P - t.P.transpose()).norm(), 1e-9 * t.P.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<StateMatrix>(t.P).eigenvalues().minCoeff(), 0.0);
  // The LQR it implies stabilises the linearised interval map.
  StageJacobian J;
  ocp.Step(1, t.x_ref, Vec2<double>::Zero(), &J);
  ResidualJacobian Jr;
  ocp.StageResidual(1, t.x_ref, Vec2<double>::Zero(), p0, &Jr);
  const Eigen::Matrix<double, kStageVars, kStageVars> H = Jr.transpose() * Jr;
  const StateMatrix A = J.leftCols<kStateSize>();
  const Eigen::Matrix<double, kStateSize, kControlSize> B = J.rightCols<kControlSize>();
  const StateMatrix P = 0.5 * t.P;  // the cost-to-go x^T P x
  const Eigen::Matrix2d R = H.bottomRightCorner<2, 2>();
  const Eigen::Matrix<double, kControlSize, kStateSize> K = (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
  const StateMatrix Acl = A - B * K;
  EXPECT_LT(Eigen::EigenSolver<StateMatrix>(Acl).eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  // And the DARE holds for the interval map's own (RK4) linearisation to the RK4 error.
  const StateMatrix residual = A.transpose() * P * A - A.transpose() * P * B * K + H.topLeftCorner<8, 8>() - P;
  EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-3 * P.cwiseAbs().maxCoeff());
}

TEST(OptimalControlProblem, IntegrateOverTheIntervalIsTheStep) {
  const OptimalControlProblem ocp = DefaultOcp();
  std::mt19937 rng(7);
  const State<double> x = testing::RandomState(rng);
  const Vec2<double> u(4.0, -2.0);
  EXPECT_LT((ocp.Integrate(x, u, ocp.interval(1)) - ocp.Step(1, x, u)).norm(), 1e-12);
  EXPECT_LT((ocp.Integrate(x, u, 0.0) - x).norm(), 1e-15);
  // Two halves agree with the whole to the RK4 error.
  const State<double> half = ocp.Integrate(ocp.Integrate(x, u, 0.5 * ocp.interval(1)), u, 0.5 * ocp.interval(1));
  EXPECT_LT((half - ocp.Step(1, x, u)).norm(), 1e-4);
}

}  // namespace
}  // namespace scara

namespace scara {
namespace {

// A short first interval: interval 0 is first_interval long, the others `interval`; the grid's times, the
// lookup of a time's interval, the steps and the stage weights follow it.
TEST(OptimalControlProblem, ShortFirstInterval) {
  const RobotFile& robot = testing::DefaultRobot();
  OcpParams problem = robot.control.mpc.problem;
  problem.horizon = 12;
  problem.interval = 0.06;
  problem.first_interval = 0.01;
  const OptimalControlProblem ocp(robot.model, robot.workspace, problem);
  EXPECT_DOUBLE_EQ(ocp.interval(0), 0.01);
  EXPECT_DOUBLE_EQ(ocp.interval(1), 0.06);
  EXPECT_DOUBLE_EQ(ocp.interval(12), 0.06);  // past the horizon
  EXPECT_DOUBLE_EQ(ocp.node_time(1), 0.01);
  EXPECT_DOUBLE_EQ(ocp.horizon_time(), 0.01 + 11 * 0.06);
  double into = -1;
  EXPECT_EQ(ocp.IntervalAt(0.004, &into), 0);
  EXPECT_NEAR(into, 0.004, 1e-15);
  EXPECT_EQ(ocp.IntervalAt(0.01, &into), 1);
  EXPECT_NEAR(into, 0.0, 1e-15);
  EXPECT_EQ(ocp.IntervalAt(0.135, &into), 3);  // 0.01 + 2 * 0.06 = 0.13
  EXPECT_NEAR(into, 0.005, 1e-12);
  EXPECT_EQ(ocp.IntervalAt(0.01 + 11 * 0.06 + 0.07, &into), 13);
  EXPECT_NEAR(into, 0.01, 1e-12);

  std::mt19937 rng(3);
  const State<double> x = testing::RandomState(rng, 0.2, 1.0);
  const Vec2<double> u(2.0, -1.0);
  // Step 0 is the integration over 0.01 s; its Jacobian the finite differences of that step.
  EXPECT_LT((ocp.Step(0, x, u) - ocp.Integrate(0, x, u, 0.01)).norm(), 1e-14);
  EXPECT_LT((ocp.Step(1, x, u) - ocp.Integrate(1, x, u, 0.06)).norm(), 1e-14);
  EXPECT_GT((ocp.Step(0, x, u) - ocp.Step(1, x, u)).norm(), 1e-3);
  StageJacobian J;
  ocp.Step(0, x, u, &J);
  const auto num = NumericJacobian<kStateSize>(
      [&](const State<double>& a, const Vec2<double>& b) { return ocp.Step(0, a, b); }, x, u);
  EXPECT_LT((J - num).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, num.cwiseAbs().maxCoeff()));
  // The stage cost integrates over its interval: |r_0|^2 = (0.01 / 0.06) |r_1|^2 at the same (x, u).
  const Eigen::Vector2d p0(0.45, 0.1);
  EXPECT_NEAR(ocp.StageResidual(0, x, u, p0).squaredNorm(),
              0.01 / 0.06 * ocp.StageResidual(1, x, u, p0).squaredNorm(), 1e-12);
  // Integrate refuses a duration past its interval.
  EXPECT_THROW(ocp.Integrate(0, x, u, 0.02), Error);
  problem.first_interval = 0.07;
  EXPECT_THROW(OptimalControlProblem(robot.model, robot.workspace, problem), Error);
}

}  // namespace
}  // namespace scara
