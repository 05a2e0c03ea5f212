// The friction identification chain of the paper (Figs. 4-5) on the plant: constant-torque runs measured
// through the encoders, per-level means over the repeats, the Ceres polygon fit. The fitted polygon must lie
// within 5 % of the largest friction torque of the true steady-state curve over the measured range, on the
// default plant and on one with another friction law. "True" is the mean of the laws the repeats drew (each
// run of the plant has its own seeded variation); the position ripple is left out of it because a steady run
// averages over it.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "scara/ident/friction_measurement.h"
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

void CheckIdentification(const RobotFile& robot, const std::string& name) {
  for (int joint = 0; joint < 2; ++joint) {
    const FrictionMeasurementPlan plan = DefaultFrictionMeasurementPlan(robot, joint);
    const std::vector<FrictionPoint> points = MeasureFriction(robot.plant, joint, plan);
    const std::vector<FrictionSample> samples = MeanSamples(points, joint);
    ASSERT_GE(samples.size(), 16u) << "joint " << joint + 1;
    const PolygonFit fit =
        FitFrictionPolygon(samples, PolygonFitOptions{}, "joint " + std::to_string(joint + 1));
    const double error = WorstRelativeError(robot.plant, joint, plan, fit, samples);
    EXPECT_LT(error, 0.05) << "joint " << joint + 1;
    // For comparison (not asserted): fitting every repeat's points instead of the per-level means.
    const std::vector<FrictionSample> pooled = SteadySamples(points, joint);
    const double pooled_error = WorstRelativeError(
        robot.plant, joint, plan, FitFrictionPolygon(pooled, PolygonFitOptions{}, "pooled"), pooled);
    std::cout << name << ", joint " << joint + 1 << ": fitted polygon within " << 100 * error
              << " % of the largest friction torque (per-level means), " << 100 * pooled_error
              << " % (all points pooled)\n";
  }
}

TEST(FrictionIdentification, DefaultPlant) { CheckIdentification(testing::DefaultRobot(), "default plant"); }

TEST(FrictionIdentification, AnotherFrictionLaw) {
  RobotFile robot = testing::DefaultRobot();
  FrictionLawParams& f = robot.plant.friction;
  f.coulomb << 3.0, 0.8;
  f.viscous << 1.0, 1.4;
  f.stribeck_torque << 0.5, 0.9;
  f.stribeck_velocity << 0.1, 0.03;
  f.ripple_amplitude << 0.2, 0.1;
  CheckIdentification(robot, "other friction law");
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

}  // namespace
}  // namespace scara
