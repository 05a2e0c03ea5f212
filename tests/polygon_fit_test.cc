// The Ceres fit of the 5-segment friction polygon: it recovers the plant's steady-state friction law within
// 5 % of its largest torque over the measured range, resists outliers through the robust loss, reports
// uncertainties that shrink with more data, and rejects data it cannot fit.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "scara/common/error.h"
#include "scara/ident/polygon_fit.h"
#include "test_util.h"

namespace scara {
namespace {

// Steady-state (velocity, torque) pairs of one joint's law, from 0.1 to 2 rad/s in both directions (slower
// steady sliding is unstable on the Stribeck branch and cannot be measured with constant torques).
std::vector<FrictionSample> Measure(const FrictionLawParams& law, int joint, int per_side, double noise,
                                    int outliers, std::uint64_t seed) {
  FrictionLawParams p = law;
  p.ripple_amplitude.setZero();  // averaged out in a steady measurement
  const SteadyStateFriction f(p);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  std::vector<FrictionSample> out;
  for (int side : {-1, 1}) {
    for (int i = 0; i < per_side; ++i) {
      const double v = side * 0.1 * std::pow(20.0, i / (per_side - 1.0));
      out.push_back({v, f.Sliding(joint, 0.0, v, 0) + noise * n01(rng)});
    }
  }
  for (int i = 0; i < outliers; ++i) out[(7 * i + 3) % out.size()].torque += 1.0;
  return out;
}

double MaxErrorOverMeasuredRange(const PolygonFriction::Joint& poly, const FrictionLawParams& law,
                                 int joint) {
  FrictionLawParams p = law;
  p.ripple_amplitude.setZero();
  const SteadyStateFriction f(p);
  double worst = 0;
  for (double v = 0.1; v <= 2.0; v += 0.001) {
    for (double s : {-1.0, 1.0}) {
      worst =
          std::max(worst, std::fabs(PolygonFriction::Evaluate(poly, s * v) - f.Sliding(joint, 0, s * v, 0)));
    }
  }
  return worst;
}

double LargestFriction(const FrictionLawParams& law, int joint) {
  FrictionLawParams p = law;
  p.ripple_amplitude.setZero();
  return std::fabs(SteadyStateFriction(p).Sliding(joint, 0, 2.0, 0));
}

TEST(PolygonFit, RecoversTheDefaultLawWithinFivePercent) {
  const FrictionLawParams& law = testing::DefaultRobot().plant.friction;
  for (int joint = 0; joint < 2; ++joint) {
    const PolygonFit fit =
        FitFrictionPolygon(Measure(law, joint, 20, 0.02, 0, 1), PolygonFitOptions{}, "test");
    const double err = MaxErrorOverMeasuredRange(fit.polygon, law, joint);
    EXPECT_LT(err, 0.05 * LargestFriction(law, joint)) << "joint " << joint + 1;
    std::cout << "synthetic data, joint " << joint + 1 << ": largest error " << err
              << " N m = " << 100 * err / LargestFriction(law, joint)
              << " % of the largest friction torque\n";
    EXPECT_LT(fit.rms_residual, 0.05);
    for (int k = 1; k < 6; ++k) EXPECT_GT(fit.polygon.velocity[k], fit.polygon.velocity[k - 1]);
    for (double s : fit.torque_std) EXPECT_GT(s, 0.0);
  }
}

TEST(PolygonFit, RecoversAnotherLaw) {
  FrictionLawParams law = testing::DefaultRobot().plant.friction;
  law.coulomb << 3.5, 0.6;
  law.viscous << 0.4, 2.5;
  law.stribeck_torque << 2.0, 0.1;
  law.stribeck_velocity << 0.2, 0.02;
  for (int joint = 0; joint < 2; ++joint) {
    const PolygonFit fit =
        FitFrictionPolygon(Measure(law, joint, 20, 0.02, 0, 2), PolygonFitOptions{}, "test");
    EXPECT_LT(MaxErrorOverMeasuredRange(fit.polygon, law, joint), 0.05 * LargestFriction(law, joint))
        << "joint " << joint + 1;
  }
}

TEST(PolygonFit, TheRobustLossResistsOutliers) {
  const FrictionLawParams& law = testing::DefaultRobot().plant.friction;
  const std::vector<FrictionSample> data = Measure(law, 0, 20, 0.02, 4, 3);
  const PolygonFit robust = FitFrictionPolygon(data, PolygonFitOptions{}, "test");
  PolygonFitOptions plain;
  plain.robust_scale = 1e6;  // effectively least squares
  const PolygonFit ls = FitFrictionPolygon(data, plain, "test");
  const double e_robust = MaxErrorOverMeasuredRange(robust.polygon, law, 0);
  EXPECT_LT(e_robust, 0.05 * LargestFriction(law, 0));
  EXPECT_LT(e_robust, MaxErrorOverMeasuredRange(ls.polygon, law, 0));
  EXPECT_GT(robust.max_abs_residual, 0.8);  // the outliers stay outliers
}

TEST(PolygonFit, UncertaintyShrinksWithMoreData) {
  const FrictionLawParams& law = testing::DefaultRobot().plant.friction;
  const PolygonFit few = FitFrictionPolygon(Measure(law, 0, 10, 0.05, 0, 4), PolygonFitOptions{}, "test");
  const PolygonFit many = FitFrictionPolygon(Measure(law, 0, 80, 0.05, 0, 4), PolygonFitOptions{}, "test");
  EXPECT_LT(many.torque_std[5], few.torque_std[5]);
  EXPECT_LT(many.torque_std[0], few.torque_std[0]);
}

void ExpectError(const std::vector<FrictionSample>& data, const std::string& fragment) {
  try {
    FitFrictionPolygon(data, PolygonFitOptions{}, "friction.csv joint 1");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("friction.csv joint 1"), std::string::npos) << e.what();
  }
}

TEST(PolygonFit, RejectsDataItCannotFit) {
  const FrictionLawParams& law = testing::DefaultRobot().plant.friction;
  std::vector<FrictionSample> data = Measure(law, 0, 20, 0.02, 0, 5);
  ExpectError(std::vector<FrictionSample>(data.begin(), data.begin() + 7), "too few");
  std::vector<FrictionSample> one_sided(data.begin() + 20, data.end());
  ExpectError(one_sided, "both directions");
  std::vector<FrictionSample> nan = data;
  nan[3].torque = NAN;
  ExpectError(nan, "not finite");
  // Two speeds per direction only: the breakpoints between them cannot be placed.
  std::vector<FrictionSample> clustered;
  for (double v : {-2.0, -1.0, 1.0, 2.0}) {
    for (int k = 0; k < 3; ++k) clustered.push_back({v, v > 0 ? 4.0 : -4.0});
  }
  ExpectError(clustered, "do not cover");
}

// The breakaway-anchored polygon: the outer segments fit the steady data as well as the paper's polygon, the
// middle segment reaches the breakaway torques at +-sticking velocity, and the anchors are held exactly.
TEST(PolygonFit, AnchoredPolygonFitsTheDataAndHoldsTheBreakaway) {
  const FrictionLawParams& law = testing::DefaultRobot().plant.friction;
  for (int joint = 0; joint < 2; ++joint) {
    BreakawayTorque b;
    b.positive = law.coulomb[joint] + law.stribeck_torque[joint];
    b.negative = 1.05 * b.positive;  // direction-dependent
    b.positive_count = b.negative_count = 5;
    b.positive_std = 0.01;
    const PolygonFit fit = FitFrictionPolygon(Measure(law, joint, 20, 0.02, 0, 6), b, PolygonFitOptions{}, "t");
    EXPECT_LT(MaxErrorOverMeasuredRange(fit.polygon, law, joint), 0.05 * LargestFriction(law, joint));
    EXPECT_EQ(fit.polygon.velocity[2], -0.03);
    EXPECT_EQ(fit.polygon.velocity[3], 0.03);
    EXPECT_EQ(fit.polygon.torque[2], -b.negative);
    EXPECT_EQ(fit.polygon.torque[3], b.positive);
    EXPECT_EQ(fit.torque_std[3], 0.01);
    EXPECT_NEAR(fit.polygon.velocity[1], -0.1, 1e-12);  // the slowest measured speeds
    EXPECT_NEAR(fit.polygon.velocity[4], 0.1, 1e-12);
    EXPECT_GT(fit.torque_std[0], 0.0);
    EXPECT_GT(fit.torque_std[5], 0.0);
    // Every measurement lies on an outer segment (the slowest one of each side on its end point).
    EXPECT_GE(fit.points_per_segment[0], 19);
    EXPECT_GE(fit.points_per_segment[4], 19);
    EXPECT_EQ(fit.points_per_segment[2], 0);
  }
}

TEST(PolygonFit, AnchoredPolygonRejectsBadBreakawayData) {
  const FrictionLawParams& law = testing::DefaultRobot().plant.friction;
  const std::vector<FrictionSample> data = Measure(law, 0, 20, 0.02, 0, 7);
  BreakawayTorque b;
  b.positive = b.negative = 3.0;
  b.positive_count = b.negative_count = 3;
  PolygonFitOptions slow;
  slow.sticking_velocity = 0.15;  // above the slowest measured speed (0.1 rad/s)
  auto expect = [&](const BreakawayTorque& bt, const PolygonFitOptions& o, const std::string& fragment) {
    try {
      FitFrictionPolygon(data, bt, o, "friction.csv joint 1");
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("friction.csv joint 1"), std::string::npos) << e.what();
    }
  };
  expect(b, slow, "sticking velocity");
  BreakawayTorque none = b;
  none.negative_count = 0;
  expect(none, PolygonFitOptions{}, "negative breakaway");
  BreakawayTorque bad = b;
  bad.positive = -1.0;
  expect(bad, PolygonFitOptions{}, "positive breakaway");
}

}  // namespace
}  // namespace scara
