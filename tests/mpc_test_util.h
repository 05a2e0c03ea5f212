// Helpers of the NMPC's closed-loop tests (mpc_controller_test, mpc_threaded_test).
#pragma once

#include "scara/params/params.h"
#include "scara/params/scenario.h"
#include "test_util.h"

namespace scara::testing {

// The default robot with a generous solve deadline: solve times are judged in benchmarks/, not here.
inline RobotFile Robot() {
  RobotFile robot = testing::DefaultRobot();
  robot.control.mpc.solver.max_solve_time = 5.0;
  return robot;
}

inline Scenario Tilted(const RobotFile& robot, double duration) {
  Scenario s = DefaultScenario(robot);
  s.initial[2] = 0.05;
  s.initial[3] = -0.04;
  s.duration = duration;
  return s;
}

}  // namespace scara::testing
