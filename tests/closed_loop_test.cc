// End to end: the paper's loop balances the pendulum on the full plant (friction, elasticity, noise, 0.003
// rad Hall quantisation) from alpha = 0.05, beta = -0.04 rad, brings the pivot back to x0 within 5 s and
// keeps balancing for 60 s. The same run without friction compensation shows the test can fail.
#include <gtest/gtest.h>

#include "scara/common/error.h"
#include "scara/control/lqr_controller.h"
#include "scara/params/scenario.h"
#include "scara/runtime/closed_loop.h"
#include "test_util.h"

namespace scara {
namespace {

Scenario TiltedStart(double duration) {
  Scenario s = DefaultScenario(testing::DefaultRobot());
  s.initial[2] = 0.05;
  s.initial[3] = -0.04;
  s.duration = duration;
  return s;
}

ClosedLoopResult RunLqr(const Scenario& s, const FrictionPolygonParams& friction) {
  const RobotFile& robot = testing::DefaultRobot();
  LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const FrictionCompensation fc(MakeFrictionCompensationModel(friction));
  return RunClosedLoop(robot, robot.plant, s, lqr, fc);
}

TEST(ClosedLoop, LqrBalancesFromATiltAndHoldsForSixtySeconds) {
  const ClosedLoopResult r = RunLqr(TiltedStart(60.0), testing::DefaultRobot().control.friction_compensation);
  const RunSummary& s = r.summary;
  EXPECT_FALSE(s.fell);
  EXPECT_TRUE(s.balanced);
  EXPECT_NEAR(s.duration, 60.0, 1e-9);
  EXPECT_GE(s.pivot_settling_time, 0.0);
  EXPECT_LE(s.pivot_settling_time, 5.0);
  EXPECT_LT(s.final_pivot_error, 0.01);
  // After the transient the tilt stays within a few quantisation steps (the limit cycle).
  double late_tilt = 0;
  for (const LogRow& row : r.log) {
    if (row.t > 5.0) late_tilt = std::max(late_tilt, row.x_true.segment<2>(2).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(late_tilt, 0.015);
  EXPECT_EQ(s.max_workspace_violation, 0.0);
  EXPECT_LE(s.max_torque, 40.0);
  EXPECT_EQ(r.log.size(), 30001u);
}

TEST(ClosedLoop, BalancesWithAOneSampleComputationDelay) {
  RobotFile robot = testing::DefaultRobot();
  robot.control.computation_delay = 1;
  LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  const ClosedLoopResult delayed = RunClosedLoop(robot, robot.plant, TiltedStart(20.0), lqr, fc);
  EXPECT_TRUE(delayed.summary.balanced);
  // The delay is real: the first sample's torque is not applied in the first sample.
  const ClosedLoopResult prompt =
      RunClosedLoop(testing::DefaultRobot(), robot.plant, TiltedStart(0.1), lqr, fc);
  EXPECT_NE(delayed.log[3].x_true, prompt.log[3].x_true);
}

TEST(ClosedLoop, WithoutFrictionCompensationThePendulumFalls) {
  const ClosedLoopResult r = RunLqr(TiltedStart(10.0), FrictionPolygonParams{});
  EXPECT_TRUE(r.summary.fell || !r.summary.balanced);
}

TEST(ClosedLoop, ScenarioFilesAreCheckedLikeParameterFiles) {
  const RobotFile& robot = testing::DefaultRobot();
  const std::string good =
      "duration: 5\ninitial: {pivot: [0.45, 0.30], elbow: positive, dq: [0, 0], tilt: [0.01, 0], "
      "tilt_rate: [0, 0]}\nsetpoint: [0.45, 0.30]\ndisturbances: [{push: {time: 1.0, duration: 0.05, force: "
      "[1.0, 0.0]}}]\n"
      "sensors: {tilt: {quantization: 0.001}}\n";
  const Scenario s = ParseScenario(good, "good.yaml", robot);
  EXPECT_EQ(s.pushes.size(), 1u);
  EXPECT_DOUBLE_EQ(s.tilt_sensor->quantization, 0.001);
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& fragment) {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    try {
      ParseScenario(text, "bad.yaml", robot);
      ADD_FAILURE() << "accepted " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("duration: 5", "duration: -5", "key 'duration': must be > 0");
  expect_error("pivot: [0.45, 0.30]", "pivot: [1.45, 0.30]", "initial.pivot");
  expect_error("elbow: positive", "elbow: left", "'positive' or 'negative'");
  expect_error("tilt: [0.01, 0]", "tilt: [0.9, 0]", "fall_tilt");
  expect_error("setpoint: [0.45, 0.30]", "setpoint: [0.0, 0.0]", "setpoint");
  expect_error("force: [1.0, 0.0]", "force: [1.0]", "disturbances[0].push.force");
  expect_error("quantization: 0.001", "quantisation: 0.001", "unknown key 'sensors.tilt.quantisation'");
  expect_error("duration: 5\n", "", "missing key 'duration'");
  // The optional model mismatch scales the plant's pendulum, not the controllers' model.
  const Scenario longer = ParseScenario(good + "mismatch: {pendulum_length: 1.2}\n", "m.yaml", robot);
  EXPECT_DOUBLE_EQ(longer.pendulum_length_scale, 1.2);
  const PlantParams pp = ScenarioPlant(longer, robot.plant);
  EXPECT_DOUBLE_EQ(pp.model.pendulum.length, 1.2 * robot.plant.model.pendulum.length);
  EXPECT_DOUBLE_EQ(pp.model.pendulum.inertia, 1.44 * robot.plant.model.pendulum.inertia);
  EXPECT_DOUBLE_EQ(pp.model.pendulum.mass, robot.plant.model.pendulum.mass);
  EXPECT_DOUBLE_EQ(s.pendulum_length_scale, 1.0);
  expect_error("sensors:", "mismatch: {pendulum_length: 3.0}\nsensors:",
               "key 'mismatch.pendulum_length': must lie in");
  // Mass, friction and rotor inertia: the plant's values scale, the controllers' model stays.
  const Scenario other = ParseScenario(
      good + "mismatch: {pendulum_mass: 1.3, friction: 0.5, rotor_inertia: 2.0}\n", "m.yaml", robot);
  const PlantParams po = ScenarioPlant(other, robot.plant);
  EXPECT_DOUBLE_EQ(po.model.pendulum.mass, 1.3 * robot.plant.model.pendulum.mass);
  EXPECT_DOUBLE_EQ(po.model.pendulum.inertia, 1.3 * robot.plant.model.pendulum.inertia);
  EXPECT_DOUBLE_EQ(po.model.pendulum.com, robot.plant.model.pendulum.com);
  EXPECT_EQ(po.friction.coulomb, 0.5 * robot.plant.friction.coulomb);
  EXPECT_EQ(po.friction.viscous, 0.5 * robot.plant.friction.viscous);
  EXPECT_EQ(po.friction.stribeck_velocity, robot.plant.friction.stribeck_velocity);
  EXPECT_EQ(po.model.arm.rotor_inertia, 2.0 * robot.plant.model.arm.rotor_inertia);
  EXPECT_EQ(po.model.arm.link[0].mass, robot.plant.model.arm.link[0].mass);
  expect_error("sensors:", "mismatch: {friction: 0}\nsensors:", "key 'mismatch.friction': must lie in [0.1, 5]");
  expect_error("sensors:", "mismatch: {pendulum_mas: 1.1}\nsensors:", "unknown key 'mismatch.pendulum_mas'");
}

TEST(ClosedLoop, SummaryMetricsMatchTheLog) {
  Scenario s = TiltedStart(4.0);
  const ClosedLoopResult r = RunLqr(s, testing::DefaultRobot().control.friction_compensation);
  const RunSummary& m = r.summary;
  ASSERT_FALSE(m.fell);
  EXPECT_EQ(m.fall_time, -1);
  // The metrics recomputed from the log, independently of the loop's running sums.
  Eigen::Vector2d peak = Eigen::Vector2d::Zero(), low = Eigen::Vector2d::Constant(1e9), high = -low;
  double pivot_sq = 0;
  long n = 0;
  for (const LogRow& row : r.log) {
    peak = peak.cwiseMax(row.tau.cwiseAbs());
    if (row.t >= m.criterion.transient) {
      pivot_sq += row.pivot_error * row.pivot_error;
      ++n;
    }
    if (row.t >= m.duration - m.criterion.limit_cycle_window - 1e-9) {
      low = low.cwiseMin(row.x_true.segment<2>(2));
      high = high.cwiseMax(row.x_true.segment<2>(2));
    }
  }
  EXPECT_NEAR(m.rms_pivot_error, std::sqrt(pivot_sq / n), 1e-12);
  EXPECT_EQ(m.peak_torque, peak);
  EXPECT_DOUBLE_EQ(m.max_torque, peak.maxCoeff());
  EXPECT_NEAR((m.limit_cycle_amplitude - 0.5 * (high - low)).norm(), 0, 1e-15);
  EXPECT_GT(m.limit_cycle_amplitude.maxCoeff(), 0);
  EXPECT_LT(m.limit_cycle_amplitude.maxCoeff(), m.max_tilt);
  // A fall is timed: the run halts at the fall.
  Scenario steep = TiltedStart(2.0);
  steep.initial[2] = 0.45;  // rad: beyond what the LQR recovers
  const ClosedLoopResult fall = RunLqr(steep, testing::DefaultRobot().control.friction_compensation);
  ASSERT_TRUE(fall.summary.fell);
  EXPECT_DOUBLE_EQ(fall.summary.fall_time, fall.summary.duration);
  EXPECT_LT(fall.summary.fall_time, 2.0);
}

TEST(ClosedLoop, APushIsRejected) {
  Scenario s = DefaultScenario(testing::DefaultRobot());
  s.duration = 12.0;
  s.pushes.push_back(
      Push{2.0, 0.05, Eigen::Vector2d(0.2, 0.1)});  // 0.011 N s at the tip: ~0.4 rad/s of tilt rate
  const ClosedLoopResult r = RunLqr(s, testing::DefaultRobot().control.friction_compensation);
  EXPECT_TRUE(r.summary.balanced);
  double tilt_after_push = 0;
  for (const LogRow& row : r.log) {
    if (row.t > 2.0 && row.t < 3.0)
      tilt_after_push = std::max(tilt_after_push, row.x_true.segment<2>(2).norm());
  }
  EXPECT_GT(tilt_after_push, 0.015);  // the push really tilted it
}


// run --safe-stop in simulation: a trigger brakes the arm to rest within the torque limits and ends the run;
// without the flag the same run goes on.
TEST(ClosedLoop, SafeStopBrakesTheArmToRestAndEndsTheRunOnlyWhenArmed) {
  RobotFile robot = testing::DefaultRobot();
  robot.control.safe_stop.max_tilt = 0.045;  // below the initial 0.05 rad: fires at the first sample
  Scenario s = TiltedStart(3.0);
  s.initial[4] = 1.0;  // joint 1 moving at 1 rad/s
  LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  const ClosedLoopResult stopped = RunClosedLoop(robot, robot.plant, s, lqr, fc, {}, /*safe_stop=*/true);
  const RunSummary& r = stopped.summary;
  EXPECT_TRUE(r.safe_stop_armed);
  EXPECT_EQ(r.stop_reason, StopReason::kTilt);
  EXPECT_EQ(r.stop_time, 0.0);
  EXPECT_FALSE(r.balanced);
  EXPECT_LT(r.duration, robot.control.safe_stop.max_braking_time);  // at rest before the braking time is up
  ASSERT_GT(stopped.log.size(), 10u);
  for (const LogRow& row : stopped.log) {
    // Braking opposes the (estimated) motion and stays within the limits.
    if (std::fabs(row.x_estimate[4]) > 0.05) {
      EXPECT_LT(row.tau[0] * row.x_estimate[4], 0.0) << row.t;
    }
    EXPECT_LE(row.tau.cwiseAbs().maxCoeff(), 40.0);
    EXPECT_EQ(row.law, ControlLaw::kUnset);  // no controller command once the stop began
  }
  EXPECT_LT(std::fabs(stopped.log.back().x_estimate[4]), robot.control.safe_stop.rest_velocity + 0.01);
  // Not armed: the run goes its whole duration.
  const ClosedLoopResult on = RunClosedLoop(robot, robot.plant, s, lqr, fc);
  EXPECT_FALSE(on.summary.safe_stop_armed);
  EXPECT_EQ(on.summary.stop_reason, StopReason::kNone);
  EXPECT_NEAR(on.summary.duration, 3.0, 1e-9);
}

}  // namespace
}  // namespace scara
