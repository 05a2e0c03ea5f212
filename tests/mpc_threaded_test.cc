// The threaded NMPC on the wall clock (label realtime): its solver thread beside a loop paced to real time,
// through the same hardware interface, estimator, friction compensation and supervisor as the LQR. These
// tests take their duration in real time and assert counts that a slow build or a busy machine cannot
// change (solves started, samples served by each law, plan ages against their bound), not solve times.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "scara/control/mpc_controller.h"
#include "scara/runtime/closed_loop.h"
#include "mpc_test_util.h"

namespace scara {
namespace {

using testing::Robot;
using testing::Tilted;

TEST(MpcController, ThreadedModeSolvesBesideThePacedLoopAndBalances) {
  RobotFile robot = Robot();
  robot.control.mpc.schedule.mode = MpcParams::Mode::kThreaded;
  robot.control.mpc.schedule.solver_period = robot.control.sample_period;  // back to back
  robot.control.mpc.schedule.max_plan_age = 0.3;  // room for slow solves (sanitizer builds, a busy machine)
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
  // Many solves, each on the newest estimate, and at most one per solver period: a solve shorter than the
  // period waits for the next one, a longer one skips samples. (Counts, not times: a sanitizer build beside
  // another test solves several times slower, a fast machine finishes every solve inside its sample.)
  const std::size_t solves = mpc.records().size();
  EXPECT_GT(solves, 20u);
  EXPECT_LE(solves, r.log.size());
  long applied = 0;
  for (const MpcSolveRecord& rec : mpc.records()) applied += rec.applied;
  EXPECT_GE(applied, 0.9 * static_cast<double>(solves));
  // The LQR served only until the first plan came (well under a second of solving), the plans the rest.
  EXPECT_LT(mpc.fallbacks(), 500);
  EXPECT_EQ(mpc.plan_ages().size() + mpc.fallbacks(), r.log.size());
  // The log says which served each sample.
  const auto served_by = [&r](ControlLaw law) {
    return std::count_if(r.log.begin(), r.log.end(),
                         [law](const LogRow& row) { return row.law == law; });
  };
  EXPECT_EQ(served_by(ControlLaw::kLqr), mpc.fallbacks());
  EXPECT_EQ(served_by(ControlLaw::kPlan), static_cast<long>(mpc.plan_ages().size()));
  for (double age : mpc.plan_ages()) ASSERT_LT(age, mpc.ocp().horizon_time());
}

TEST(MpcController, ThreadedModeStartsFromTheStartUpStatesSolve) {
  // Start's unhurried solve serves the first sample (its state is the start-up state: the plan's first
  // torque), and the solver thread's first solve goes on from it.
  RobotFile robot = Robot();
  robot.control.mpc.schedule.mode = MpcParams::Mode::kThreaded;
  const Scenario s = Tilted(robot, 1.0);
  const Setpoint setpoint{s.setpoint_W};
  StateEstimate start;
  start.q = s.initial.head<2>();
  start.theta_W = s.initial.segment<2>(2);
  const OptimalControlProblem reference_ocp(robot.model, robot.workspace, robot.control.mpc.problem);
  NmpcSolver reference(reference_ocp, robot.control.mpc.solver);
  ASSERT_TRUE(Usable(reference.SolveUnhurried(s.initial, setpoint.p_pivot_W).status));
  MpcController mpc(robot);
  mpc.Reset();
  mpc.Start(start, setpoint);
  const ControlOutput first = mpc.Compute(start, setpoint);
  EXPECT_EQ(first.law, ControlLaw::kPlan);
  EXPECT_LT((first.tau_rigid_body - reference.last().u0()).norm(), 1e-9);
  EXPECT_EQ(mpc.fallbacks(), 0);
  // The solver thread's first solve, on the estimate the sample posted (a millisecond; 0.2 s of room), is
  // finished before Finish hands over its records.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  mpc.Finish();
  ASSERT_GE(mpc.records().size(), 1u);
  EXPECT_TRUE(mpc.records()[0].warm_started);
  EXPECT_TRUE(mpc.records()[0].applied);
}

TEST(MpcController, ThreadedModeKeepsSamplingWhileItsSolverStalls) {
  RobotFile robot = Robot();
  robot.control.mpc.schedule.mode = MpcParams::Mode::kThreaded;
  // A 0.03 s stall plus the solve fits; a 0.2 s one does not.
  robot.control.mpc.schedule.max_plan_age = 0.15;
  const double max_age = robot.control.mpc.schedule.max_plan_age;
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  {
    // The first three solves each take 0.03 s more: the loop does not wait; it follows the start-up solve's
    // plan until the first solve's is there, then the newest plan at the current time, 0.03 s old and
    // more, and never needs the LQR.
    MpcController mpc(robot);
    mpc.solver().InjectFault(InjectedFault::kStall, 3, 0.03);
    const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 2.0), mpc, fc);
    EXPECT_EQ(r.log.size(), 1001u);
    EXPECT_FALSE(r.summary.fell);
    EXPECT_EQ(mpc.fallbacks(), 0);
    ASSERT_GE(mpc.records().size(), 4u);
    for (int i = 0; i < 3; ++i) EXPECT_GE(mpc.records()[i].solve_time, 0.03);
    double oldest = 0;
    for (double age : mpc.plan_ages()) oldest = std::max(oldest, age);
    EXPECT_GE(oldest, 0.03);
    EXPECT_LE(oldest, max_age + 1e-9);
  }
  {
    // Stalls past max_plan_age: those solves are late (their plans would be too old); the start-up solve's
    // plan serves until it is max_plan_age old, the LQR holds the pendulum after it, and the MPC takes over
    // after the stalls.
    MpcController mpc(robot);
    mpc.solver().InjectFault(InjectedFault::kStall, 3, 0.2);  // > max_age
    const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 2.0), mpc, fc);
    EXPECT_EQ(r.log.size(), 1001u);
    EXPECT_FALSE(r.summary.fell);
    ASSERT_GE(mpc.records().size(), 4u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(mpc.records()[i].status, SolveStatus::kDeadline);
    EXPECT_TRUE(std::any_of(mpc.records().begin() + 3, mpc.records().end(),
                            [](const MpcSolveRecord& rec) { return rec.applied; }));
    // Three stalls of 0.2 s: no new plan for 0.6 s, of which the start-up plan covers 0.15 s (76 samples).
    EXPECT_GE(mpc.fallbacks(), 220);
    EXPECT_LT(mpc.fallbacks(), 1001);
    for (double age : mpc.plan_ages()) ASSERT_LE(age, max_age + 1e-9);
  }
}

}  // namespace
}  // namespace scara
