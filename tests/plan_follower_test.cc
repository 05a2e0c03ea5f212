// Following a plan without a solver: plans built by hand from the OCP's own RK4 rollout, so that every
// expected torque and prediction is known exactly. The follower gives a plan state its node's torque, corrects
// a deviation by its gain with the sign u = u_j + K_j (x_plan - x), clips to the torque limits, refuses what
// it does not cover (before node 0, past the horizon, too old, not valid), and predicts as the loop follows.
#include <gtest/gtest.h>

#include "scara/control/plan_follower.h"
#include "scara/model/arm_kinematics.h"
#include "test_util.h"

namespace scara {
namespace {

// The robot file's problem on a uniform grid (first_interval 0: every interval `interval` long).
OcpParams Uniform() {
  OcpParams p = testing::DefaultRobot().control.mpc.problem;
  p.first_interval = 0;
  return p;
}

struct Fixture {
  explicit Fixture(const OcpParams& problem = Uniform()) : ocp(robot.model, robot.workspace, problem) {}
  const RobotFile& robot = testing::DefaultRobot();
  OptimalControlProblem ocp;
  PlanFollower follower{ocp, 1.0};  // s: longer than the horizon, so that only coverage limits it
  double dt = ocp.interval(1);

  // A plan with node 0 at t0, solved from the state of t_state: the rollout of torques u_k = (0.5, -0.3) +
  // 0.1 k N m from a tilted rest, with gains K_k = (k + 1) * G.
  Plan MakePlan(double t0, double t_state, bool gains = true) const {
    Plan p;
    p.valid = true;
    p.t0 = t0;
    p.t_state = t_state;
    p.z = Eigen::VectorXd::Zero(ocp.num_variables());
    State<double> x = State<double>::Zero();
    x.head<2>() = InverseKinematics<double>(robot.model.arm, Eigen::Vector2d(0.45, 0.1), Elbow::kPositive);
    x[2] = 0.03;
    for (int k = 0; k < ocp.horizon(); ++k) {
      const Vec2<double> u(0.5 + 0.1 * k, -0.3 + 0.1 * k);
      p.z.segment<kStateSize>(ocp.state_index(k)) = x;
      p.z.segment<kControlSize>(ocp.control_index(k)) = u;
      x = ocp.Step(k, x, u);
      if (gains) p.K.push_back((k + 1) * Gain());
    }
    p.z.segment<kStateSize>(ocp.state_index(ocp.horizon())) = x;
    return p;
  }
  static ControlGain Gain() {
    ControlGain G = ControlGain::Zero();
    G(0, 2) = 3.0;  // N m per rad of alpha
    G(1, 6) = 0.5;  // N m per rad/s of dbeta
    return G;
  }
  State<double> Node(const Plan& p, int k) const { return p.z.segment<kStateSize>(ocp.state_index(k)); }
  Eigen::Vector2d U(const Plan& p, int k) const { return p.z.segment<kControlSize>(ocp.control_index(k)); }
};

TEST(PlanFollower, APlanStateGetsItsNodesTorqueAndADeviationIsCorrectedByTheGain) {
  Fixture f;
  const Plan plan = f.MakePlan(1.0, 0.99);
  Eigen::Vector2d tau;
  for (int k : {0, 3, 7}) {
    ASSERT_TRUE(f.follower.Torque(plan, 1.0 + k * f.dt, f.Node(plan, k), &tau)) << k;
    EXPECT_LT((tau - f.U(plan, k)).norm(), 1e-12) << k;
  }
  // Between nodes the plan's state is node j integrated under u_j; a deviation from it costs -K_j dx.
  const double now = 1.0 + 0.4 * f.dt;
  const State<double> x_plan = f.ocp.Integrate(0, f.Node(plan, 0), f.U(plan, 0), 0.4 * f.dt);
  ASSERT_TRUE(f.follower.Torque(plan, now, x_plan, &tau));
  EXPECT_LT((tau - f.U(plan, 0)).norm(), 1e-12);
  State<double> dx = State<double>::Zero();
  dx[2] = 0.01;
  dx[6] = -0.2;
  ASSERT_TRUE(f.follower.Torque(plan, now, x_plan + dx, &tau));
  EXPECT_LT((tau - (f.U(plan, 0) - Fixture::Gain() * dx)).norm(), 1e-12);
  // Interval 2: its own gain, three times the first.
  const State<double> x2 = f.ocp.Integrate(2, f.Node(plan, 2), f.U(plan, 2), 0.5 * f.dt);
  ASSERT_TRUE(f.follower.Torque(plan, 1.0 + 2.5 * f.dt, x2 + dx, &tau));
  EXPECT_LT((tau - (f.U(plan, 2) - 3 * Fixture::Gain() * dx)).norm(), 1e-12);
  // Without gains the plan's torque is open loop.
  const Plan open = f.MakePlan(1.0, 0.99, false);
  ASSERT_TRUE(f.follower.Torque(open, now, x_plan + dx, &tau));
  EXPECT_LT((tau - f.U(open, 0)).norm(), 1e-12);
}

// With a short first interval the plan's nodes lie on that grid: node 0 covers the first 10 ms, node k >= 1
// starts at 10 ms + (k - 1) dt.
TEST(PlanFollower, FollowsAPlanWithAShortFirstInterval) {
  OcpParams problem = testing::DefaultRobot().control.mpc.problem;
  problem.first_interval = 0.01;
  Fixture f(problem);
  const Plan plan = f.MakePlan(1.0, 1.0);
  const State<double> dx = 0.01 * State<double>::Ones();
  Eigen::Vector2d tau;
  const State<double> x0 = f.ocp.Integrate(0, f.Node(plan, 0), f.U(plan, 0), 0.006);
  ASSERT_TRUE(f.follower.Torque(plan, 1.006, x0 - dx, &tau));
  EXPECT_LT((tau - (f.U(plan, 0) + plan.K[0] * dx)).norm(), 1e-12);
  const State<double> x1 = f.ocp.Integrate(1, f.Node(plan, 1), f.U(plan, 1), 0.4 * f.dt);
  ASSERT_TRUE(f.follower.Torque(plan, 1.01 + 0.4 * f.dt, x1 - dx, &tau));
  EXPECT_LT((tau - (f.U(plan, 1) + plan.K[1] * dx)).norm(), 1e-12);
  const State<double> x3 = f.ocp.Integrate(3, f.Node(plan, 3), f.U(plan, 3), 0.1 * f.dt);
  ASSERT_TRUE(f.follower.Torque(plan, 1.01 + 2.1 * f.dt, x3, &tau));
  EXPECT_LT((tau - f.U(plan, 3)).norm(), 1e-12);
  EXPECT_FALSE(f.follower.Torque(plan, 1.0 + f.ocp.horizon_time() + 1e-6, x3, &tau));
}

TEST(PlanFollower, TheTorqueIsClippedToTheLimits) {
  Fixture f;
  const Plan plan = f.MakePlan(0.0, 0.0);
  State<double> dx = State<double>::Zero();
  dx[2] = -1e3;  // K dx far beyond the limits
  Eigen::Vector2d tau;
  ASSERT_TRUE(f.follower.Torque(plan, 0.0, f.Node(plan, 0) + dx, &tau));
  EXPECT_EQ(tau[0], f.ocp.control_upper()[0]);
  dx[2] = 1e3;
  ASSERT_TRUE(f.follower.Torque(plan, 0.0, f.Node(plan, 0) + dx, &tau));
  EXPECT_EQ(tau[0], f.ocp.control_lower()[0]);
}

TEST(PlanFollower, RefusesWhatThePlanDoesNotCover) {
  Fixture f;
  const Plan plan = f.MakePlan(1.0, 0.99);
  const State<double> x = f.Node(plan, 0);
  Eigen::Vector2d tau(7, 7);
  EXPECT_FALSE(f.follower.Torque(plan, 1.0 - 1e-3, x, &tau));  // before node 0
  EXPECT_TRUE(f.follower.Torque(plan, 1.0 + (f.ocp.horizon() - 0.5) * f.dt, x, &tau));
  EXPECT_FALSE(f.follower.Torque(plan, 1.0 + f.ocp.horizon() * f.dt + 1e-6, x, &tau));  // past the horizon
  const PlanFollower young(f.ocp, 0.05);
  EXPECT_TRUE(young.Torque(plan, 0.99 + 0.05, x, &tau));  // exactly max_plan_age old
  tau = Eigen::Vector2d(7, 7);
  EXPECT_FALSE(young.Torque(plan, 0.99 + 0.05 + 1e-6, x, &tau));  // older
  Plan invalid = plan;
  invalid.valid = false;
  EXPECT_FALSE(f.follower.Torque(invalid, 1.0, x, &tau));
  EXPECT_EQ(tau, Eigen::Vector2d(7, 7));  // untouched
  EXPECT_THROW(PlanFollower(f.ocp, 0.0), Error);
}

TEST(PlanFollower, PredictsAsTheLoopFollowsAndSwitchesToTheNewerPlanAtItsNodeZero) {
  Fixture f;
  const double T = 0.002;
  const Plan older = f.MakePlan(1.0, 0.99);
  Plan newer = f.MakePlan(1.006, 1.0);
  for (int k = 0; k < f.ocp.horizon(); ++k) newer.z.segment<kControlSize>(f.ocp.control_index(k)) *= -1;  // not `older`
  State<double> x = f.Node(older, 0);
  x[3] += 0.004;
  // By hand: samples at 1.000, 1.002, 1.004 under `older`, then 1.006, 1.008 under `newer`.
  State<double> expected = x;
  Eigen::Vector2d tau;
  for (int i = 0; i < 5; ++i) {
    const double t = 1.0 + i * T;
    ASSERT_TRUE(f.follower.Torque(i < 3 ? older : newer, t, expected, &tau));
    expected = f.ocp.Integrate(expected, tau, T);
  }
  State<double> y = State<double>::Zero();
  ASSERT_TRUE(f.follower.Predict(older, newer, 1.0, x, 5 * T, T, &y));
  EXPECT_LT((y - expected).norm(), 1e-12);
  // Without a newer plan, `older` throughout; a part step at the end is integrated for its own length.
  expected = x;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(f.follower.Torque(older, 1.0 + i * T, expected, &tau));
    expected = f.ocp.Integrate(expected, tau, i < 2 ? T : 0.5 * T);
  }
  ASSERT_TRUE(f.follower.Predict(older, Plan{}, 1.0, x, 2.5 * T, T, &y));
  EXPECT_LT((y - expected).norm(), 1e-12);
  // A sample neither plan covers: no prediction, *y untouched.
  const State<double> before = y;
  EXPECT_FALSE(f.follower.Predict(older, Plan{}, 0.99 - 2 * T, x, 5 * T, T, &y));
  EXPECT_EQ(y, before);
}

}  // namespace
}  // namespace scara
