// The NMPC at the workspace edge over seconds of simulated time (tier campaign: its cost is the closed loop's
// length, and the code it runs is covered under the sanitizers by mpc_controller_test).
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "scara/control/mpc_controller.h"
#include "scara/params/scenario.h"
#include "scara/runtime/closed_loop.h"
#include "mpc_test_util.h"
#include "test_util.h"

namespace scara {
namespace {

using testing::Robot;

// The edge scenario (a set point 4 cm inside x_max, the pendulum leaning toward it) with a solve every 4 ms:
// following each plan with its own time-varying LQR the pivot settles at the set point (6 of 6 seeds in
// docs/control.md); with the equilibrium LQR's gain at the 2 ms sample the loop chatters (the joints ring
// at about 50 Hz, twice the torque) and the pivot does not settle (0 of 6). On the horizon of 25 x 0.03 s
// with the hard workspace, where the equilibrium's gain still holds the pendulum (on the robot file's
// 10 intervals it lets it fall, docs/control.md "Following a plan").
TEST(MpcController, FollowsEachPlanWithItsOwnGainsAtTheWorkspaceEdge) {
  RobotFile robot = Robot();
  robot.control.mpc.problem.horizon = 25;
  robot.control.mpc.problem.interval = 0.03;
  robot.control.mpc.problem.first_interval = 0.03;
  robot.control.mpc.problem.workspace_penalty = 0;
  robot.control.mpc.schedule.mode = MpcParams::Mode::kAsynchronous;
  robot.control.mpc.schedule.solver_period = 0.004;
  Scenario s = LoadScenario(SCARA_SOURCE_DIR "/experiments/scenarios/edge_setpoint.yaml", robot);
  s.duration = 3.0;
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  struct Outcome {
    double worst_pivot_error = 0;  // m, over the last second
    double rms_torque = 0;         // N m, rigid-body torque over the last second
  };
  auto run = [&](MpcParams::LocalFeedback feedback) {
    RobotFile r = robot;
    r.control.mpc.schedule.local_feedback = feedback;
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

}  // namespace
}  // namespace scara
