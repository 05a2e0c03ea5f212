// The NMPC in the closed loop, through the same hardware interface, estimator, friction compensation and
// supervisor as the LQR: it balances the full plant from a tilt; a solve made to fail or run late is
// replaced by the LQR's command for that sample, counted, and the MPC takes over again, with no sample
// missed. (Solve times are judged in benchmarks/, so the deadline here is generous.)
#include <algorithm>
#include <cmath>
#include <string>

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
  for (int k = 0; k < 16; ++k) {
    EXPECT_EQ(mpc.records()[k].applied, k >= 3) << "sample " << k;
    EXPECT_STREQ(r.log[k].law, k >= 3 ? "mpc" : "lqr") << "sample " << k;  // logged per sample
  }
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
  for (int k = 0; k < 10; ++k) EXPECT_STREQ(r.log[k].law, k < 5 ? "lqr" : "plan") << "sample " << k;
  // Between solves the torque changes every sample (the plan at the current time plus local feedback).
  EXPECT_GT((r.log[101].tau - r.log[102].tau).norm(), 1e-9);
}

// The edge scenario (a set point 4 cm inside x_max, the pendulum leaning toward it) with a solve every 4 ms:
// following each plan with its own time-varying LQR the pivot settles at the set point (6 of 6 seeds in
// docs/control.md); with the equilibrium LQR's gain at the 2 ms sample the loop chatters (the joints ring
// at about 50 Hz, twice the torque) and the pivot does not settle (0 of 6).
TEST(MpcController, FollowsEachPlanWithItsOwnGainsAtTheWorkspaceEdge) {
  RobotFile robot = Robot();
  robot.control.mpc.mode = MpcParams::Mode::kAsynchronous;
  robot.control.mpc.solver_period = 0.004;
  Scenario s = LoadScenario(SCARA_SOURCE_DIR "/experiments/scenarios/edge_setpoint.yaml", robot);
  s.duration = 3.0;
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  struct Outcome {
    double worst_pivot_error = 0;  // m, over the last second
    double rms_torque = 0;         // N m, rigid-body torque over the last second
  };
  auto run = [&](MpcParams::LocalFeedback feedback) {
    RobotFile r = robot;
    r.control.mpc.local_feedback = feedback;
    MpcController mpc(r);
    const ClosedLoopResult result = RunClosedLoop(r, ScenarioPlant(s, r.plant), s, mpc, fc);
    EXPECT_FALSE(result.summary.fell);
    Outcome o;
    int n = 0;
    for (const LogRow& row : result.log) {
      if (row.t < s.duration - 1.0) continue;
      o.worst_pivot_error = std::max(o.worst_pivot_error, row.pivot_error);
      o.rms_torque += row.tau_rigid_body.squaredNorm();
      ++n;
    }
    o.rms_torque = std::sqrt(o.rms_torque / n);
    return o;
  };
  const Outcome plan = run(MpcParams::LocalFeedback::kPlan);
  const Outcome equilibrium = run(MpcParams::LocalFeedback::kEquilibrium);
  EXPECT_LT(plan.worst_pivot_error, 0.01);
  EXPECT_GT(equilibrium.worst_pivot_error, 0.01);
  EXPECT_GT(equilibrium.rms_torque, 1.5 * plan.rms_torque)
      << "plan " << plan.rms_torque << " N m, " << plan.worst_pivot_error << " m; equilibrium "
      << equilibrium.rms_torque << " N m, " << equilibrium.worst_pivot_error << " m";
}

// The threaded mode runs on the wall clock: these two tests take their duration in real time.
TEST(MpcController, ThreadedModeSolvesBesideThePacedLoopAndBalances) {
  RobotFile robot = Robot();
  robot.control.mpc.mode = MpcParams::Mode::kThreaded;
  robot.control.mpc.solver_period = robot.control.sample_period;  // back to back
  robot.control.mpc.max_plan_age = 0.3;  // room for slow solves (sanitizer builds, a busy machine)
  MpcController mpc(robot);
  ASSERT_TRUE(mpc.RequiresRealTime());
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 4.0), mpc, fc);
  EXPECT_TRUE(r.summary.real_time);
  EXPECT_EQ(r.log.size(), 2001u);  // every sample
  // Upright over the last second. (How soon the pivot settles depends on how fast this build solves: under
  // the sanitizers it does not within 4 s, so that is not asserted here; docs/control.md has the full runs.)
  EXPECT_FALSE(r.summary.fell);
  for (std::size_t k = r.log.size() - 500; k < r.log.size(); ++k) {
    ASSERT_LT(r.log[k].x_true.segment<2>(2).cwiseAbs().maxCoeff(), 0.03) << "t = " << r.log[k].t;
  }
  EXPECT_LT(r.summary.final_pivot_error, 0.05);
  // Many solves, each on the newest estimate, and never one per sample (a solve takes longer than 2 ms).
  // (Counts, not times: a sanitizer build beside another test solves several times slower.)
  const std::size_t solves = mpc.records().size();
  EXPECT_GT(solves, 20u);
  EXPECT_LT(solves, r.log.size());
  long applied = 0;
  for (const MpcSolveRecord& rec : mpc.records()) applied += rec.applied;
  EXPECT_GE(applied, 0.9 * static_cast<double>(solves));
  // The LQR served only until the first plan came (well under a second of solving), the plans the rest.
  EXPECT_LT(mpc.fallbacks(), 500);
  EXPECT_EQ(mpc.plan_ages().size() + mpc.fallbacks(), r.log.size());
  // The log says which served each sample.
  const auto served_by = [&r](const char* law) {
    return std::count_if(r.log.begin(), r.log.end(),
                         [law](const LogRow& row) { return row.law == std::string(law); });
  };
  EXPECT_EQ(served_by("lqr"), mpc.fallbacks());
  EXPECT_EQ(served_by("plan"), static_cast<long>(mpc.plan_ages().size()));
  for (double age : mpc.plan_ages()) ASSERT_LT(age, mpc.ocp().horizon() * mpc.ocp().interval());
}

TEST(MpcController, ThreadedModeKeepsSamplingWhileItsSolverStalls) {
  RobotFile robot = Robot();
  robot.control.mpc.mode = MpcParams::Mode::kThreaded;
  // A 0.03 s stall plus the solve fits; a 0.2 s one does not.
  robot.control.mpc.max_plan_age = 0.15;
  const double max_age = robot.control.mpc.max_plan_age;
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  {
    // The first three solves each take 0.03 s more: the loop does not wait; it serves the LQR's command
    // until a plan exists, then the newest plan at the current time, 0.03 s old and more.
    MpcController mpc(robot);
    mpc.solver().InjectFault(InjectedFault::kStall, 3, 0.03);
    const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 2.0), mpc, fc);
    EXPECT_EQ(r.log.size(), 1001u);
    EXPECT_FALSE(r.summary.fell);
    EXPECT_GE(mpc.fallbacks(), 14);  // the first solve's 0.03 s at 2 ms: the loop kept sampling
    ASSERT_GE(mpc.records().size(), 4u);
    for (int i = 0; i < 3; ++i) EXPECT_GE(mpc.records()[i].solve_time, 0.03);
    double oldest = 0;
    for (double age : mpc.plan_ages()) oldest = std::max(oldest, age);
    EXPECT_GE(oldest, 0.03);
    EXPECT_LE(oldest, max_age + 1e-9);
  }
  {
    // Stalls past max_plan_age: those solves are late (their plans would be too old), the LQR holds the
    // pendulum meanwhile, and the MPC takes over after them.
    MpcController mpc(robot);
    mpc.solver().InjectFault(InjectedFault::kStall, 3, 0.2);  // > max_age
    const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 2.0), mpc, fc);
    EXPECT_EQ(r.log.size(), 1001u);
    EXPECT_FALSE(r.summary.fell);
    ASSERT_GE(mpc.records().size(), 4u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(mpc.records()[i].status, SolveStatus::kDeadline);
    EXPECT_TRUE(std::any_of(mpc.records().begin() + 3, mpc.records().end(),
                            [](const MpcSolveRecord& rec) { return rec.applied; }));
    EXPECT_GE(mpc.fallbacks(), 290);  // three stalls of 0.2 s
    EXPECT_LT(mpc.fallbacks(), 1001);
    for (double age : mpc.plan_ages()) ASSERT_LE(age, max_age + 1e-9);
  }
}

}  // namespace
}  // namespace scara
