// The friction identification chain of the paper (Figs. 4-5) on the plant: constant-torque runs measured
// through the encoders, per-level means over the repeats, the Ceres polygon fit. The fitted polygon must lie
// within 5 % of the largest friction torque of the true steady-state curve over the measured range, on the
// default plant and on one with another friction law. "True" is the mean of the laws the repeats drew (each
// run of the plant has its own seeded variation); the position ripple is left out of it because a steady run
// averages over it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <iostream>

#include "scara/common/error.h"
#include "scara/control/lqr_controller.h"
#include "scara/ident/friction_measurement.h"
#include "scara/params/scenario.h"
#include "scara/runtime/closed_loop.h"
#include "scara/runtime/compensation_experiment.h"
#include "scara/plant/plant.h"
#include "test_util.h"

namespace scara {
namespace {

double WorstRelativeError(const PlantParams& plant, int joint, const FrictionMeasurementPlan& plan,
                          const PolygonFit& fit, const std::vector<FrictionSample>& samples) {
  std::vector<SteadyStateFriction> runs;
  for (int r = 0; r < plan.repeats; ++r) {
    PlantParams pp = plant;
    pp.seed = plant.seed + r;
    FrictionLawParams drawn = Plant(pp).friction_law().params();
    drawn.ripple_amplitude.setZero();
    runs.emplace_back(drawn);
  }
  auto truth = [&](double v) {
    double sum = 0;
    for (const SteadyStateFriction& f : runs) sum += f.Sliding(joint, 0.0, v, 0.0);
    return sum / runs.size();
  };
  double lo = 1e9, hi = 0;
  for (const FrictionSample& s : samples) {
    lo = std::min(lo, std::fabs(s.velocity));
    hi = std::max(hi, std::fabs(s.velocity));
  }
  double worst = 0, largest = 0;
  for (double v = lo; v <= hi; v += 1e-3) {
    for (double sign : {-1.0, 1.0}) {
      worst = std::max(worst, std::fabs(PolygonFriction::Evaluate(fit.polygon, sign * v) - truth(sign * v)));
      largest = std::max(largest, std::fabs(truth(sign * v)));
    }
  }
  return worst / largest;
}

// The true breakaway torque Fc + Fs of the laws the repeats drew (the ripple averages over the start angles).
double TrueBreakaway(const PlantParams& plant, int joint, int repeats) {
  double sum = 0;
  for (int r = 0; r < repeats; ++r) {
    PlantParams pp = plant;
    pp.seed = plant.seed + r;
    const FrictionLawParams drawn = Plant(pp).friction_law().params();
    sum += drawn.coulomb[joint] + drawn.stribeck_torque[joint];
  }
  return sum / repeats;
}

// The default measurement of one joint: every steady run, the per-level means and the breakaway torques.
struct JointCampaign {
  FrictionMeasurementPlan plan;
  std::vector<FrictionPoint> points;
  std::vector<FrictionSample> means;
  BreakawayTorque breakaway;
};

std::array<JointCampaign, 2> MeasureCampaign(const RobotFile& robot) {
  std::array<JointCampaign, 2> c;
  for (int joint = 0; joint < 2; ++joint) {
    c[joint].plan = DefaultFrictionMeasurementPlan(robot, joint);
    c[joint].points = MeasureFriction(robot.plant, joint, c[joint].plan);
    c[joint].means = MeanSamples(c[joint].points, joint);
    c[joint].breakaway = MeanBreakaway(MeasureBreakaway(robot.plant, joint, c[joint].plan), joint);
  }
  return c;
}

// The default plant's campaign, measured once per process (ctest runs this file's tests in one process,
// tests/CMakeLists.txt) and shared by the tests that start from it.
const std::array<JointCampaign, 2>& DefaultPlantCampaign() {
  static const std::array<JointCampaign, 2> campaign = MeasureCampaign(testing::DefaultRobot());
  return campaign;
}

void CheckIdentification(const RobotFile& robot, const std::array<JointCampaign, 2>& campaign,
                         const std::string& name) {
  for (int joint = 0; joint < 2; ++joint) {
    const FrictionMeasurementPlan& plan = campaign[joint].plan;
    const std::vector<FrictionPoint>& points = campaign[joint].points;
    const std::vector<FrictionSample>& samples = campaign[joint].means;
    ASSERT_GE(samples.size(), 16u) << "joint " << joint + 1;
    const PolygonFit fit =
        FitFrictionPolygon(samples, PolygonFitOptions{}, "joint " + std::to_string(joint + 1));
    const double error = WorstRelativeError(robot.plant, joint, plan, fit, samples);
    EXPECT_LT(error, 0.05) << "joint " << joint + 1;
    // The breakaway ramps find the static friction, and the anchored polygon fits the steady data as well.
    const BreakawayTorque& b = campaign[joint].breakaway;
    EXPECT_EQ(b.negative_count, plan.repeats * plan.breakaway_positions);
    EXPECT_EQ(b.positive_count, plan.repeats * plan.breakaway_positions);
    const double truth = TrueBreakaway(robot.plant, joint, plan.repeats);
    EXPECT_NEAR(b.positive, truth, 0.05 * truth) << "joint " << joint + 1;
    EXPECT_NEAR(b.negative, truth, 0.05 * truth) << "joint " << joint + 1;
    const PolygonFit anchored =
        FitFrictionPolygon(samples, b, PolygonFitOptions{}, "joint " + std::to_string(joint + 1));
    const double anchored_error = WorstRelativeError(robot.plant, joint, plan, anchored, samples);
    EXPECT_LT(anchored_error, 0.05) << "joint " << joint + 1;
    std::cout << name << ", joint " << joint + 1 << ": breakaway " << -b.negative << " / +" << b.positive
              << " N m (true " << truth << "), anchored polygon within " << 100 * anchored_error << " %\n";
    // For comparison (not asserted): fitting every repeat's points instead of the per-level means.
    const std::vector<FrictionSample> pooled = SteadySamples(points, joint);
    const double pooled_error = WorstRelativeError(
        robot.plant, joint, plan, FitFrictionPolygon(pooled, PolygonFitOptions{}, "pooled"), pooled);
    std::cout << name << ", joint " << joint + 1 << ": fitted polygon within " << 100 * error
              << " % of the largest friction torque (per-level means), " << 100 * pooled_error
              << " % (all points pooled)\n";
  }
}

TEST(FrictionIdentification, DefaultPlant) {
  CheckIdentification(testing::DefaultRobot(), DefaultPlantCampaign(), "default plant");
}

TEST(FrictionIdentification, AnotherFrictionLaw) {
  RobotFile robot = testing::DefaultRobot();
  FrictionLawParams& f = robot.plant.friction;
  f.coulomb << 3.0, 0.8;
  f.viscous << 1.0, 1.4;
  f.stribeck_torque << 0.5, 0.9;
  f.stribeck_velocity << 0.1, 0.03;
  f.ripple_amplitude << 0.2, 0.1;
  CheckIdentification(robot, MeasureCampaign(robot), "other friction law");
}

TEST(FrictionIdentification, TheMeasurementStaysInsideTheJointRange) {
  const RobotFile& robot = testing::DefaultRobot();
  FrictionMeasurementPlan plan = DefaultFrictionMeasurementPlan(robot, 0);
  plan.torque_levels = {12.0};  // far too fast to settle before the limit
  plan.repeats = 1;
  const std::vector<FrictionPoint> points = MeasureFriction(robot.plant, 0, plan);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_FALSE(points[0].steady);  // turned round before the limit: no steady value claimed
  EXPECT_FALSE(points[1].steady);
}

// The whole chain ends in the controller: the dynamic compensation follows ddq_s within 10 % (Fig. 7), and
// the LQR with the identified (anchored) polygon balances and settles the pivot like the hand-written one; the paper's polygon, fitted to the steady data alone, keeps the
// pendulum up but leaves the pivot wandering (docs/identification.md).
TEST(FrictionIdentification, TheIdentifiedPolygonCompensatesAndTheLqrBalancesWithIt) {
  const RobotFile& robot = testing::DefaultRobot();
  FrictionPolygonParams identified, paper;
  identified.enabled = paper.enabled = true;
  for (int j = 0; j < 2; ++j) {
    const std::vector<FrictionSample>& means = DefaultPlantCampaign()[j].means;
    const BreakawayTorque& b = DefaultPlantCampaign()[j].breakaway;
    const PolygonFit a = FitFrictionPolygon(means, b, PolygonFitOptions{}, "anchored");
    const PolygonFit p = FitFrictionPolygon(means, PolygonFitOptions{}, "paper");
    identified.velocity[j] = a.polygon.velocity;
    identified.torque[j] = a.polygon.torque;
    paper.velocity[j] = p.polygon.velocity;
    paper.torque[j] = p.polygon.torque;
  }
  Scenario s = DefaultScenario(robot);
  s.initial[2] = 0.05;
  s.initial[3] = -0.04;
  s.duration = 20.0;
  auto run = [&](const FrictionPolygonParams& f) {
    LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
    return RunClosedLoop(robot, robot.plant, s, lqr, FrictionCompensation(MakeFrictionCompensationModel(f)))
        .summary;
  };
  // Fig. 7: the dynamic compensation with the identified polygon makes the joints follow ddq_s within 10 %
  // (mean relative deviation); without friction compensation they do not, with the true law they do better.
  const CompensationExperimentOptions fig7;
  const NoFriction none;
  const SteadyStateFriction truth = Plant(robot.plant.WithoutPendulum()).friction_law();
  const auto polygon = MakeFrictionCompensationModel(identified);
  const CompensationResult c_none = RunCompensationExperiment(robot, robot.plant, none, fig7);
  const CompensationResult c_polygon = RunCompensationExperiment(robot, robot.plant, *polygon, fig7);
  const CompensationResult c_truth = RunCompensationExperiment(robot, robot.plant, truth, fig7);
  for (int j = 0; j < 2; ++j) {
    EXPECT_LT(c_polygon.mean_relative_deviation[j], 0.10) << "joint " << j + 1;
    EXPECT_GT(c_none.mean_relative_deviation[j], 0.20) << "joint " << j + 1;
    EXPECT_LT(c_truth.mean_relative_deviation[j], c_polygon.mean_relative_deviation[j]) << "joint " << j + 1;
    EXPECT_LT(c_polygon.max_tracking_error[j], 0.05) << "joint " << j + 1;
    std::cout << "Fig. 7, joint " << j + 1 << ": mean relative deviation none "
              << 100 * c_none.mean_relative_deviation[j] << " %, identified polygon "
              << 100 * c_polygon.mean_relative_deviation[j] << " %, true law "
              << 100 * c_truth.mean_relative_deviation[j] << " %\n";
  }

  const RunSummary with_identified = run(identified);
  const RunSummary with_hand_written = run(robot.control.friction_compensation);
  const RunSummary with_paper = run(paper);
  EXPECT_TRUE(with_identified.balanced);
  EXPECT_LT(with_identified.final_pivot_error, 0.01);
  EXPECT_LT(with_identified.pivot_settling_time, with_hand_written.pivot_settling_time + 0.5);
  EXPECT_TRUE(with_hand_written.balanced);
  EXPECT_FALSE(with_paper.balanced);  // the pivot does not settle within 1 cm
  std::cout << "pivot settling: identified " << with_identified.pivot_settling_time << " s, hand-written "
            << with_hand_written.pivot_settling_time << " s; final pivot error with the paper's polygon "
            << with_paper.final_pivot_error << " m\n";
}

TEST(FrictionMeasurementFile, RoundTripsAndRejectsWhatIsNotAMeasurement) {
  FrictionMeasurements m;
  m.steady.push_back({1, 2, 0.25, -3.5, -0.75, true});
  m.breakaway.push_back({0, 1, -1.0, 3.1, true});
  const std::string path = ::testing::TempDir() + "/friction_measurement.csv";
  {
    std::ofstream out(path);
    WriteFrictionMeasurements(out, m);
  }
  const FrictionMeasurements back = ReadFrictionMeasurements(path);
  ASSERT_EQ(back.steady.size(), 1u);
  ASSERT_EQ(back.breakaway.size(), 1u);
  EXPECT_EQ(back.steady[0].joint, 1);
  EXPECT_EQ(back.steady[0].repeat, 2);
  EXPECT_EQ(back.steady[0].torque, -3.5);
  EXPECT_EQ(back.steady[0].velocity, -0.75);
  EXPECT_TRUE(back.steady[0].steady);
  EXPECT_EQ(back.breakaway[0].torque, 3.1);
  EXPECT_EQ(back.breakaway[0].position, -1.0);

  auto expect = [&](const std::string& text, const std::string& fragment) {
    const std::string bad = ::testing::TempDir() + "/bad_measurement.csv";
    std::ofstream(bad) << text;
    try {
      ReadFrictionMeasurements(bad);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  };
  const std::string header = "kind,joint,repeat,position,torque,velocity,valid\n";
  expect("t,tau1,tau2\n0,1,2\n", "not a friction measurement: expected the header");
  expect(header, "holds no 'steady' run");
  expect(header + "steady,3,0,0,1,1,1\n", "column 'joint': expected 1 or 2");
  expect(header + "sliding,1,0,0,1,1,1\n", "column 'kind'");
  expect(header + "steady,1,0,0,abc,1,1\n", ":2: column 'torque': expected a number");
  expect(header + "steady,1,0.5,0,1,1,1\n", "column 'repeat'");
  expect(header + "breakaway,1,0,0,1,0.2,1\nsteady,1,0,0,1,1,1\n", "starts from rest");
  expect(header + "steady,1,0,0,1,1\n", "expected 7 fields");
}

}  // namespace
}  // namespace scara
