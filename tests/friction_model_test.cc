// Friction models behind the FrictionModel interface: the 5-segment polygon and the plant's steady law.
#include <gtest/gtest.h>

#include "scara/common/error.h"
#include "scara/model/friction_model.h"
#include "test_util.h"

namespace scara {
namespace {

PolygonFriction::Joint OddPolygon(double fc, double b) {
  // A Fig. 5-like curve: steep through zero, Coulomb level plus viscous slope outside.
  PolygonFriction::Joint j;
  j.velocity = {-2.0, -0.5, -0.01, 0.01, 0.5, 2.0};
  j.torque = {-fc - 2 * b, -fc - 0.5 * b, -fc, fc, fc + 0.5 * b, fc + 2 * b};
  return j;
}

TEST(PolygonFriction, InterpolatesAndExtends) {
  const PolygonFriction f({OddPolygon(2.0, 1.5), OddPolygon(1.2, 0.8)});
  EXPECT_DOUBLE_EQ(PolygonFriction::Evaluate(f.joints()[0], 0.5), 2.75);
  EXPECT_DOUBLE_EQ(PolygonFriction::Evaluate(f.joints()[0], 0.0), 0.0);
  EXPECT_NEAR(PolygonFriction::Evaluate(f.joints()[0], 1.25), 2.0 + 1.25 * 1.5, 1e-12);
  // Beyond the outer breakpoints the outer segments continue.
  EXPECT_NEAR(PolygonFriction::Evaluate(f.joints()[0], 4.0), 2.0 + 4.0 * 1.5, 1e-12);
  EXPECT_NEAR(PolygonFriction::Evaluate(f.joints()[0], -4.0), -2.0 - 4.0 * 1.5, 1e-12);
  const Eigen::Vector2d t = f.Torque(Eigen::Vector2d::Zero(), Eigen::Vector2d(1.25, -1.25));
  EXPECT_NEAR(t[1], -(1.2 + 1.25 * 0.8), 1e-12);
}

TEST(PolygonFriction, IsContinuous) {
  const PolygonFriction f({OddPolygon(2.0, 1.5), OddPolygon(1.2, 0.8)});
  for (double v : f.joints()[0].velocity) {
    EXPECT_NEAR(PolygonFriction::Evaluate(f.joints()[0], v - 1e-9),
                PolygonFriction::Evaluate(f.joints()[0], v + 1e-9), 1e-6);
  }
}

TEST(PolygonFriction, RejectsBreakpointsThatDoNotIncrease) {
  PolygonFriction::Joint bad = OddPolygon(2.0, 1.5);
  bad.velocity[3] = bad.velocity[2];
  try {
    PolygonFriction f({OddPolygon(2.0, 1.5), bad}, "friction.yaml");
    ADD_FAILURE() << "accepted non-increasing breakpoints";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("friction.yaml: joint 2"), std::string::npos) << e.what();
  }
}

TEST(SteadyStateFriction, FollowsTheLaw) {
  FrictionLawParams p = testing::DefaultRobot().plant.friction;
  const SteadyStateFriction f(p);
  // At speed: Coulomb + ripple + viscous; Stribeck gone.
  const double q = 0.3, v = 2.0;
  const double expected = p.coulomb[0] + p.ripple_amplitude[0] * std::sin(2 * M_PI * q / p.ripple_period[0]) +
                          p.stribeck_torque[0] * std::exp(-std::pow(v / p.stribeck_velocity[0], 2)) +
                          p.viscous[0] * v;
  EXPECT_NEAR(f.Sliding(0, q, v, 0), expected, 1e-12);
  // Odd in the velocity at a fixed position.
  EXPECT_NEAR(f.Sliding(1, q, -0.07, 0), -f.Sliding(1, q, 0.07, 0), 1e-12);
  // The breakaway torque is the limit of the sliding friction at zero speed.
  EXPECT_NEAR(f.Sliding(0, q, 1e-12, 0), f.Breakaway(0, q), 1e-9);
  EXPECT_NEAR(f.Sliding(0, q, 0.0, -1.0), -f.Breakaway(0, q), 1e-12);
  // Stribeck: friction drops after breakaway before the viscous part takes over.
  EXPECT_LT(f.Sliding(0, 0.0, 0.1, 0), f.Breakaway(0, 0.0));
  EXPECT_EQ(f.Torque(Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()), Eigen::Vector2d::Zero());
  p.enabled = false;
  EXPECT_EQ(SteadyStateFriction(p).Sliding(0, q, v, 0), 0.0);
}

}  // namespace
}  // namespace scara
