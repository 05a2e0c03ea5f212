// The NMPC in the closed loop, through the same hardware interface, estimator, friction compensation and
// supervisor as the LQR: it balances the full plant from a tilt; a solve made to fail or run late is
// replaced by the LQR's command for that sample, counted, and the MPC takes over again, with no sample
// missed. (Solve times are judged in benchmarks/, so the deadline here is generous.)
#include <gtest/gtest.h>

#include "scara/control/mpc_controller.h"
#include "scara/params/scenario.h"
#include "scara/runtime/closed_loop.h"
#include "test_util.h"

namespace scara {
namespace {

RobotFile Robot() {
  RobotFile robot = testing::DefaultRobot();
  robot.control.mpc.max_solve_time = 5.0;
  return robot;
}

Scenario Tilted(const RobotFile& robot, double duration) {
  Scenario s = DefaultScenario(robot);
  s.initial[2] = 0.05;
  s.initial[3] = -0.04;
  s.duration = duration;
  return s;
}

TEST(MpcController, BalancesTheFullPlantFromATilt) {
  const RobotFile robot = Robot();
  MpcController mpc(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 4.0), mpc, fc);
  EXPECT_FALSE(r.summary.fell);
  EXPECT_TRUE(r.summary.balanced) << "final pivot error " << r.summary.final_pivot_error;
  EXPECT_EQ(mpc.fallbacks(), 0);
  EXPECT_EQ(r.summary.max_workspace_violation, 0.0);
  EXPECT_EQ(mpc.records().size(), r.log.size());  // one solve per sample
}

TEST(MpcController, FallsBackToTheLqrWhenASolveFailsOrIsLateAndTakesOverAgain) {
  const RobotFile robot = Robot();
  MpcController mpc(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  // Faults from the first sample on: 3 failed solves, then (injected once those are used) 4 late ones.
  mpc.solver().InjectFault(InjectedFault::kFail, 3);
  Scenario s = Tilted(robot, 0.03);  // 15 samples
  ClosedLoopResult r = RunClosedLoop(robot, robot.plant.Ideal(), s, mpc, fc);
  ASSERT_EQ(r.log.size(), 16u);  // no sample missed
  ASSERT_EQ(mpc.records().size(), 16u);
  for (int k = 0; k < 16; ++k) EXPECT_EQ(mpc.records()[k].applied, k >= 3) << "sample " << k;
  EXPECT_EQ(mpc.fallbacks(), 3);
  // The fallback sample got the LQR's torque: the same as an LQR run would have applied.
  LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const ClosedLoopResult lqr_run = RunClosedLoop(robot, robot.plant.Ideal(), s, lqr, fc);
  EXPECT_LT((r.log[0].tau - lqr_run.log[0].tau).norm(), 1e-12);
  // After the MPC took over its torques differ from the LQR's.
  EXPECT_GT((r.log[5].tau - lqr_run.log[5].tau).norm(), 1e-6);

  mpc.Reset();
  mpc.solver().InjectFault(InjectedFault::kLate, 4);
  r = RunClosedLoop(robot, robot.plant.Ideal(), s, mpc, fc);
  ASSERT_EQ(r.log.size(), 16u);
  EXPECT_EQ(mpc.fallbacks(), 4);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(mpc.records()[k].status, SolveStatus::kDeadline);
  EXPECT_TRUE(mpc.records()[4].applied);
}

TEST(MpcController, AsynchronousModeAppliesTheNewestPlanWithLocalFeedback) {
  RobotFile robot = Robot();
  robot.control.mpc.mode = MpcParams::Mode::kAsynchronous;
  robot.control.mpc.solver_period = 0.01;  // 5 samples
  MpcController mpc(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 4.0), mpc, fc);
  EXPECT_TRUE(r.summary.balanced) << "final pivot error " << r.summary.final_pivot_error;
  // One solve per solver period; the control loop still ran every sample; until the first plan arrived
  // (one solver period) the LQR's command was applied.
  EXPECT_EQ(mpc.records().size(), (r.log.size() + 4) / 5);
  EXPECT_EQ(mpc.fallbacks(), 5);
  // Between solves the torque changes every sample (the plan at the current time plus local feedback).
  EXPECT_GT((r.log[101].tau - r.log[102].tau).norm(), 1e-9);
}

}  // namespace
}  // namespace scara
