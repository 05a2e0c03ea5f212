// The supervisor's safe stop (control/supervisor.h): each trigger fires at its threshold and not below it, a
// trigger set "off" never fires, and the braking torque opposes the motion within the torque limits until the
// joints are at rest or the braking time is up.
#include <limits>

#include <gtest/gtest.h>

#include "scara/control/supervisor.h"
#include "scara/model/arm_kinematics.h"
#include "scara/params/scenario.h"
#include "scara/plant/plant.h"

namespace scara {
namespace {

RobotFile Robot() { return LoadRobotFile(std::string(SCARA_SOURCE_DIR) + "/config/scara.yaml"); }

// An estimate at joint angles q (at rest, upright) and the measurement it came from.
struct Sample {
  Measurement m;
  StateEstimate e;
};
Sample At(const RobotFile& robot, const Eigen::Vector2d& q) {
  Sample s;
  s.m.q_encoder = q;
  s.e.q = q;
  s.e.p_pivot_W = ForwardKinematics<double>(robot.model.arm, Vec2<double>(q));
  return s;
}

// The default scenario's joint angles: the pivot well inside the workspace.
Eigen::Vector2d Inside(const RobotFile& robot) { return DefaultScenario(robot).initial.head<2>(); }

TEST(SafeStop, QuietInsideEveryThreshold) {
  const RobotFile robot = Robot();
  SafeStop stop(robot.control.safe_stop, robot.model.arm, robot.workspace);
  Sample s = At(robot, Inside(robot));
  for (int k = 0; k < 10; ++k) {
    s.e.theta_W = Eigen::Vector2d(0.3, -0.3);
    EXPECT_EQ(stop.Check(s.m, s.e), StopReason::kNone);
  }
}

TEST(SafeStop, TiltTriggerAndItsOff) {
  RobotFile robot = Robot();
  Sample s = At(robot, Inside(robot));
  s.e.theta_W = Eigen::Vector2d(0.0, -0.36);
  EXPECT_EQ(SafeStop(robot.control.safe_stop, robot.model.arm, robot.workspace).Check(s.m, s.e),
            StopReason::kTilt);
  robot.control.safe_stop.max_tilt.reset();
  EXPECT_EQ(SafeStop(robot.control.safe_stop, robot.model.arm, robot.workspace).Check(s.m, s.e),
            StopReason::kNone);
}

TEST(SafeStop, SensorFaultOnJumpsAndNonFiniteValues) {
  RobotFile robot = Robot();
  SafeStop stop(robot.control.safe_stop, robot.model.arm, robot.workspace);
  Sample s = At(robot, Inside(robot));
  ASSERT_EQ(stop.Check(s.m, s.e), StopReason::kNone);
  Sample jump = s;
  jump.m.tilt_E[1] += 0.051;  // one Hall reading jumps
  EXPECT_EQ(stop.Check(jump.m, jump.e), StopReason::kSensorFault);
  EXPECT_EQ(stop.Check(jump.m, jump.e), StopReason::kNone);  // the new value is steady again
  jump.m.q_encoder[0] += 0.06;
  EXPECT_EQ(stop.Check(jump.m, jump.e), StopReason::kSensorFault);
  Sample nan = s;
  nan.e.dtheta_W[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(stop.Check(nan.m, nan.e), StopReason::kSensorFault);
  // With the step triggers off, a jump passes; a non-finite estimate never does.
  robot.control.safe_stop.max_tilt_step.reset();
  robot.control.safe_stop.max_joint_step.reset();
  SafeStop lenient(robot.control.safe_stop, robot.model.arm, robot.workspace);
  ASSERT_EQ(lenient.Check(s.m, s.e), StopReason::kNone);
  jump = s;
  jump.m.tilt_E[1] += 0.2;
  EXPECT_EQ(lenient.Check(jump.m, jump.e), StopReason::kNone);
  EXPECT_EQ(lenient.Check(nan.m, nan.e), StopReason::kSensorFault);
}

TEST(SafeStop, JointLimitMargin) {
  RobotFile robot = Robot();
  robot.control.safe_stop.max_joint_step.reset();
  robot.control.safe_stop.workspace_margin.reset();
  const ArmParams& arm = robot.model.arm;
  SafeStop stop(robot.control.safe_stop, arm, robot.workspace);
  Eigen::Vector2d q = Inside(robot);
  q[1] = arm.joint_max[1] - 0.051;
  EXPECT_EQ(stop.Check(At(robot, q).m, At(robot, q).e), StopReason::kNone);
  q[1] = arm.joint_max[1] - 0.049;
  EXPECT_EQ(stop.Check(At(robot, q).m, At(robot, q).e), StopReason::kJointLimit);
  q = Inside(robot);
  q[0] = arm.joint_min[0] + 0.01;
  EXPECT_EQ(stop.Check(At(robot, q).m, At(robot, q).e), StopReason::kJointLimit);
}

// With a sample period the step triggers allow their step per period elapsed: a state lost on the link is
// not a jump.
TEST(SafeStop, StepTriggersScaleWithTheTimeBetweenReadings) {
  RobotFile robot = Robot();
  const double T = robot.control.sample_period;
  for (double gap : {1.0, 2.0}) {
    SafeStop stop(robot.control.safe_stop, robot.model.arm, robot.workspace, T);
    Sample s = At(robot, Inside(robot));
    ASSERT_EQ(stop.Check(s.m, s.e), StopReason::kNone);
    Sample next = At(robot, Inside(robot) + Eigen::Vector2d(0.08, 0.0));  // 1.6 max_joint_step
    next.m.t = s.m.t + gap * T;
    EXPECT_EQ(stop.Check(next.m, next.e), gap == 1.0 ? StopReason::kSensorFault : StopReason::kNone) << gap;
  }
}

TEST(SafeStop, VelocityLimit) {
  const RobotFile robot = Robot();
  const ArmParams& arm = robot.model.arm;
  SafeStop stop(robot.control.safe_stop, arm, robot.workspace);
  Sample s = At(robot, Inside(robot));
  s.e.dq = Eigen::Vector2d(-arm.velocity_limit[0] + 0.01, arm.velocity_limit[1] - 0.01);
  EXPECT_EQ(stop.Check(s.m, s.e), StopReason::kNone);
  s.e.dq[1] = arm.velocity_limit[1] + 0.01;
  EXPECT_EQ(stop.Check(s.m, s.e), StopReason::kVelocityLimit);
  s.e.dq = Eigen::Vector2d(-arm.velocity_limit[0] - 0.01, 0.0);
  EXPECT_EQ(stop.Check(s.m, s.e), StopReason::kVelocityLimit);
}

TEST(SafeStop, WorkspaceMargin) {
  RobotFile robot = Robot();
  robot.control.safe_stop.max_joint_step.reset();
  SafeStop stop(robot.control.safe_stop, robot.model.arm, robot.workspace);
  Sample s = At(robot, Inside(robot));
  s.e.p_pivot_W =
      Eigen::Vector2d(robot.workspace.x_max + 0.029, 0.5 * (robot.workspace.y_min + robot.workspace.y_max));
  double violation = 0;
  InWorkspace(robot.workspace, s.e.p_pivot_W, &violation);
  ASSERT_NEAR(violation, 0.029, 1e-9);  // outside the box, inside the annulus
  EXPECT_EQ(stop.Check(s.m, s.e), StopReason::kNone);
  s.e.p_pivot_W.x() = robot.workspace.x_max + 0.05;
  EXPECT_EQ(stop.Check(s.m, s.e), StopReason::kWorkspace);
}

TEST(SafeStop, BrakesAgainstTheMotionWithinTheLimitsUntilAtRest) {
  const RobotFile robot = Robot();
  SafeStop stop(robot.control.safe_stop, robot.model.arm, robot.workspace);
  StateEstimate e;
  e.t = 5.0;
  e.dq = Eigen::Vector2d(0.5, -10.0);
  EXPECT_FALSE(stop.Done(e));
  stop.Begin(StopReason::kTilt, 5.0);
  stop.Begin(StopReason::kDuration, 5.1);  // the first reason stays
  EXPECT_EQ(stop.reason(), StopReason::kTilt);
  const Eigen::Vector2d tau = stop.BrakingTorque(e);
  EXPECT_LT(tau[0], 0.0);
  EXPECT_DOUBLE_EQ(tau[1], robot.model.arm.torque_limit[1]);  // -8 * -10 = 80 N m, clamped
  EXPECT_FALSE(stop.Done(e));
  e.dq = Eigen::Vector2d(0.01, -0.01);
  EXPECT_FALSE(stop.Done(e));  // a rate estimate right at the start is not believed
  e.t = 5.0 + SafeStop::kMinBrakingTime;
  EXPECT_TRUE(stop.Done(e));
  e.dq = Eigen::Vector2d(1.0, 0.0);
  e.t = 5.0 + robot.control.safe_stop.max_braking_time;
  EXPECT_TRUE(stop.Done(e));
  e.dq[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(stop.BrakingTorque(e), Eigen::Vector2d::Zero());
}

}  // namespace
}  // namespace scara
