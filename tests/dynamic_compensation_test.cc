// The dynamic compensation (eq. 13): on the ideal plant with the nominal model, the compensated robot follows
// the demanded joint accelerations exactly; the friction compensation adds F~.
#include <gtest/gtest.h>

#include <random>

#include "scara/control/dynamic_compensation.h"
#include "scara/plant/plant.h"
#include "test_util.h"

namespace scara {
namespace {

TEST(DynamicCompensation, TheCoupledModelFollowsTheDemandedAccelerationExactly) {
  const ModelParams& p = testing::DefaultRobot().model;
  const RigidBodyCompensation comp(p);
  const CoupledModel model(p);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int i = 0; i < 300; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Eigen::Vector2d ddq_s(u(rng), u(rng));
    const Vec4<double> a = model.Accelerations<double>(x, comp.Torque(x, ddq_s));
    EXPECT_LT((a.head<2>() - ddq_s).norm(), 1e-10 * (1 + ddq_s.norm()));
  }
}

TEST(DynamicCompensation, TheIdealPlantFollowsTheDemandedAcceleration) {
  // Over one short hold the plant's mean acceleration is the demanded one (up to the O(h) change of the
  // torque's effect along the way).
  const RobotFile& robot = testing::DefaultRobot();
  const RigidBodyCompensation comp(robot.model);
  Plant plant(robot.plant.Ideal());
  State<double> x;
  x << 0.2, 1.3, 0.03, -0.02, 0.5, -0.3, 0.1, 0.05;
  const Eigen::Vector2d ddq_s(3.0, -5.0);
  plant.Reset(x);
  const double h = 1e-5;
  plant.Advance(comp.Torque(x, ddq_s), h);
  const Eigen::Vector2d mean_ddq = (plant.state().segment<2>(4) - x.segment<2>(4)) / h;
  EXPECT_LT((mean_ddq - ddq_s).norm(), 1e-3 * ddq_s.norm());
  // Without the pendulum's reaction (the paper's arm-only M~ q_s + V~) it would not be exact.
  ModelParams no_pendulum = robot.model;
  no_pendulum.pendulum.mass = 1e-9;
  no_pendulum.pendulum.inertia = 1e-9 * no_pendulum.pendulum.length * no_pendulum.pendulum.length;
  plant.Reset(x);
  plant.Advance(RigidBodyCompensation(no_pendulum).Torque(x, ddq_s), h);
  const Eigen::Vector2d arm_only = (plant.state().segment<2>(4) - x.segment<2>(4)) / h;
  EXPECT_GT((arm_only - ddq_s).norm(), 10 * (mean_ddq - ddq_s).norm());
}

TEST(DynamicCompensation, FrictionCompensationAddsTheModel) {
  const FrictionCompensation fc(
      MakeFrictionCompensationModel(testing::DefaultRobot().control.friction_compensation));
  const Eigen::Vector2d tau(1.0, -2.0), q(0.1, 0.2), dq(0.5, -0.5);
  EXPECT_LT((fc.Apply(q, dq, tau) - tau - fc.model().Torque(q, dq)).norm(), 1e-15);
  EXPECT_NEAR(fc.Apply(q, dq, tau)[0] - tau[0], 2.75, 1e-12);  // the default polygon at 0.5 rad/s
  const FrictionCompensation none(MakeFrictionCompensationModel(FrictionPolygonParams{}));
  EXPECT_EQ(none.Apply(q, dq, tau), tau);
}

}  // namespace
}  // namespace scara
