// The plant simulator: integration accuracy, energy, sticking without chatter, breakaway and steady sliding,
// saturation, elasticity, sensors (encoders, Hall sensors in the end-effector frame, noise, quantisation,
// determinism) and events.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numeric>

#include "scara/common/error.h"
#include "scara/model/arm_kinematics.h"
#include "scara/model/pendulum.h"
#include "scara/plant/plant.h"
#include "test_util.h"

namespace scara {
namespace {

const PlantParams& Default() { return testing::DefaultRobot().plant; }

State<double> Upright(double q1 = 0.0, double q2 = 1.5) {
  State<double> x = State<double>::Zero();
  x[0] = q1;
  x[1] = q2;
  return x;
}

PlantParams FlippedGravity(PlantParams p) {
  p.model.gravity = -p.model.gravity;  // the pendulum hangs stably "up": long runs stay in the domain
  return p;
}

TEST(Plant, IdealPlantIsAccurate) {
  // Against a run at a ten times finer substep, the default 0.1 ms substep is exact to round-off over 0.3 s.
  State<double> x0;
  x0 << 0.2, 1.3, 0.05, -0.03, 0.5, -0.4, 0.2, 0.1;
  auto run = [&](double h) {
    PlantParams p = Default().Ideal();
    p.substep = h;
    Plant plant(p);
    plant.Reset(x0);
    for (int k = 0; k < 150; ++k) plant.Advance(Eigen::Vector2d(3.0 * std::sin(k * 0.05), -1.0), 0.002);
    return plant.state();
  };
  const State<double> ref = run(1e-5);
  EXPECT_LT((run(1e-4) - ref).norm(), 1e-11);
  EXPECT_GT((run(1e-4) - x0).norm(), 0.1);  // and it moved
}

TEST(Plant, EnergyIsConservedWithoutFrictionAndTorque) {
  for (bool elastic : {false, true}) {
    PlantParams p = FlippedGravity(Default().Ideal());
    if (elastic) {
      p.elasticity = Default().elasticity;
      p.elasticity.damping.setZero();
    }
    Plant plant(p);
    State<double> x0;
    x0 << 0.3, 1.4, 0.35, -0.25, 1.5, -2.0, 0.5, 1.0;
    plant.Reset(x0);
    const double e0 = plant.Energy();
    double worst = 0;
    for (int k = 0; k < 1000; ++k) {  // 2 s
      plant.Advance(Eigen::Vector2d::Zero(), 0.002);
      worst = std::max(worst, std::fabs(plant.Energy() - e0) / std::fabs(e0));
    }
    EXPECT_LT(worst, 1e-8) << (elastic ? "elastic" : "rigid");
    EXPECT_FALSE(plant.halted());
  }
}

PlantParams NoRipple(PlantParams p) {
  p.friction.ripple_amplitude.setZero();
  p.friction.variation = 0;
  return p;
}

TEST(Plant, StaysStuckBelowBreakawayWithoutChatter) {
  for (bool elastic : {false, true}) {
    PlantParams p = Default().Ideal();
    p.friction = Default().friction;
    if (elastic) {
      p.elasticity = Default().elasticity;
      p.elasticity.damping.setZero();  // the links keep swinging on the springs
    }
    Plant plant(p);
    State<double> x0 = Upright(0.1, 1.2);
    if (elastic) {
      // Everything starts moving slowly; friction stops the motors, the links go on swinging on the springs
      // and load the held motors with a varying torque.
      x0[4] = 0.002;
      x0[5] = -0.002;
    }
    plant.Reset(x0);
    const double b0 = plant.friction_law().Breakaway(0, x0[0]);
    const double b1 = plant.friction_law().Breakaway(1, x0[1]);
    const Eigen::Vector2d tau(0.6 * b0, -0.6 * b1);
    for (int k = 0; k < 50; ++k) plant.Advance(tau, 0.002);
    ASSERT_TRUE(plant.stuck()[0] && plant.stuck()[1]) << (elastic ? "elastic" : "rigid");
    const Eigen::Vector2d held = plant.motor_angle();
    double load_swing = 0;
    for (int k = 0; k < 500; ++k) {
      plant.Advance(tau, 0.002);
      load_swing = std::max(load_swing, (plant.friction_torque() - tau).cwiseAbs().maxCoeff());
      // Not a creep, not a chatter: the motors stand exactly still.
      ASSERT_EQ(plant.motor_velocity(), Eigen::Vector2d::Zero())
          << (elastic ? "elastic" : "rigid") << " k " << k;
    }
    EXPECT_EQ(plant.motor_angle(), held) << (elastic ? "elastic" : "rigid");
    if (elastic) {
      EXPECT_GT(load_swing, 0.05);  // the springs really loaded the held motors
    } else {
      EXPECT_EQ(held, x0.head<2>());
      EXPECT_LT(load_swing, 1e-9);  // rigid and at rest: the holding torque is the applied torque
    }
  }
}

TEST(Plant, BreaksAwayAndSlidesAtTheSteadyVelocityOfTheLaw) {
  // Joint 1 driven above breakaway, joint 2 unpowered: joint 1 reaches the velocity where tau = F(v).
  // (Flipped gravity keeps the pendulum from falling over the seconds this takes.)
  PlantParams p = FlippedGravity(NoRipple(Default().Ideal()));
  p.friction = NoRipple(Default()).friction;
  Plant plant(p);
  plant.Reset(Upright(0.0, 1.5));
  const double tau = 4.0;
  for (int k = 0; k < 4000; ++k) plant.Advance(Eigen::Vector2d(tau, 0.0), 0.002);  // 8 s, ~8 time constants
  ASSERT_FALSE(plant.halted());
  const double v = plant.state()[4];
  EXPECT_GT(v, 0.5);
  EXPECT_NEAR(plant.friction_law().Sliding(0, 0, v, 0), tau, 0.01 * tau);
  // The centrifugal push on joint 2 is below its breakaway: joint 2 sticks.
  EXPECT_EQ(plant.state()[5], 0.0);
}

TEST(Plant, StopsWhenTheTorqueIsRemoved) {
  PlantParams p = FlippedGravity(NoRipple(Default().Ideal()));
  p.friction = NoRipple(Default()).friction;
  Plant plant(p);
  State<double> x0 = Upright(0.0, 1.5);
  x0[4] = 1.0;  // joint 1 moving, no torque: friction stops it
  plant.Reset(x0);
  int sign_changes = 0;
  double last = x0[4];
  for (int k = 0; k < 500; ++k) {
    plant.Advance(Eigen::Vector2d::Zero(), 0.002);
    const double v = plant.state()[4];
    sign_changes += (v * last < 0);
    if (v != 0) last = v;
  }
  ASSERT_FALSE(plant.halted());
  EXPECT_EQ(plant.state()[4], 0.0);
  EXPECT_EQ(sign_changes, 0);
  EXPECT_TRUE(plant.stuck()[0]);
}

TEST(Plant, FrictionLowersEnergy) {
  // With friction and no torque, the total energy can only fall (flipped gravity keeps the run in range).
  PlantParams p = FlippedGravity(Default().Ideal());
  p.friction = Default().friction;
  Plant plant(p);
  State<double> x0;
  x0 << 0.0, 1.5, 0.2, -0.1, 2.0, -1.0, 0.0, 0.0;
  plant.Reset(x0);
  const double e0 = plant.Energy();
  double e = e0;
  for (int k = 0; k < 1000; ++k) {
    plant.Advance(Eigen::Vector2d::Zero(), 0.002);
    EXPECT_LE(plant.Energy(), e + 1e-9);
    e = plant.Energy();
  }
  EXPECT_LT(e - plant.model().PotentialEnergy(plant.state()), 0.5 * (e0 - plant.model().PotentialEnergy(x0)));
}

TEST(Plant, SaturatesTheTorque) {
  Plant plant(Default().Ideal());
  plant.Reset(Upright());
  plant.Advance(Eigen::Vector2d(100.0, -100.0), 0.002);
  EXPECT_EQ(plant.applied_torque(), Eigen::Vector2d(40.0, -20.0));
}

TEST(Plant, StiffElasticJointsApproachTheRigidPlant) {
  State<double> x0;
  x0 << 0.2, 1.3, 0.05, -0.03, 0.5, -0.4, 0.2, 0.1;
  auto run = [&](bool elastic, double stiffness) {
    PlantParams p = Default().Ideal();
    if (elastic) {
      p.elasticity.enabled = true;
      p.elasticity.stiffness.setConstant(stiffness);
      p.elasticity.damping.setConstant(2 * std::sqrt(stiffness * 0.068));  // critically damped motor mode
    }
    Plant plant(p);
    plant.Reset(x0);
    for (int k = 0; k < 100; ++k) plant.Advance(Eigen::Vector2d(2.0, -1.0), 0.002);
    return plant.state();
  };
  const State<double> rigid = run(false, 0);
  const double e_soft = (run(true, 1e4) - rigid).norm();
  const double e_stiff = (run(true, 1e6) - rigid).norm();
  EXPECT_LT(e_stiff, 0.2 * e_soft);
  EXPECT_LT(e_stiff, 2e-3);
}

TEST(Plant, ElasticJointsDeflectUnderLoad) {
  // While the motor accelerates the link through the spring, the link lags the motor by about
  // M ddq / K, which is at most tau / K (plus the transient's overshoot).
  PlantParams p = Default().Ideal();
  p.elasticity = Default().elasticity;
  Plant plant(p);
  plant.Reset(Upright(0.0, 1.5));
  for (int k = 0; k < 25; ++k) plant.Advance(Eigen::Vector2d(10.0, 0.0), 0.002);
  const double lag = plant.motor_angle()[0] - plant.state()[0];
  EXPECT_GT(lag, 0.0);
  EXPECT_LT(lag, 10.0 / p.elasticity.stiffness[0] * 3);
}

TEST(Plant, EncodersCountMotorSideIncrements) {
  PlantParams p = Default().Ideal();
  p.joint_encoder = Default().joint_encoder;
  Plant plant(p);
  plant.Reset(Upright(0.123456, -0.654321));
  const Measurement r = plant.Read();
  const double per_count = 2 * M_PI / (4096 * 100);
  EXPECT_EQ(r.joint_counts[0], static_cast<std::int64_t>(std::floor(0.123456 / per_count)));
  EXPECT_EQ(r.joint_counts[1], static_cast<std::int64_t>(std::floor(-0.654321 / per_count)));
  EXPECT_NEAR(r.q_encoder[0], 0.123456, per_count);
  EXPECT_LE(r.q_encoder[0], 0.123456);
}

TEST(Plant, HallSensorsMeasureTheTiltInTheEndEffectorFrame) {
  PlantParams p = Default().Ideal();
  Plant plant(p);
  State<double> x = Upright(0.5, 1.0708);  // q1 + q2 = pi/2 - 1e-5 ~ 90 deg
  x[3] = 0.1;                              // lean toward world +x ...
  plant.Reset(x);
  const Eigen::Vector2d th_E = plant.Read().tilt_E;
  EXPECT_NEAR(th_E[0], -0.1, 1e-4);  // ... which is the end effector's -y
  EXPECT_NEAR(th_E[1], 0.0, 1e-4);
  EXPECT_LT((th_E - RotateProjectionAngles<double>(x.segment<2>(2), x[0] + x[1])).norm(), 1e-15);
}

TEST(Plant, HallSensorNoiseOffsetAndQuantisation) {
  State<double> x = Upright(0.0, 1.5);
  x[2] = 0.0101;
  // Every reading is on the converter's grid and within half a step plus the noise of truth + offset.
  {
    PlantParams p = Default().Ideal();
    p.tilt_sensor = Default().tilt_sensor;
    Plant plant(p);
    plant.Reset(x);
    const Eigen::Vector2d th_E = RotateProjectionAngles<double>(x.segment<2>(2), x[0] + x[1]);
    const double step = p.tilt_sensor.quantization;
    for (int i = 0; i < 5000; ++i) {
      const Measurement r = plant.Read();
      for (int k = 0; k < 2; ++k) {
        EXPECT_NEAR(r.tilt_E[k], r.tilt_counts[k] * step, 1e-15);
        EXPECT_LE(std::fabs(r.tilt_E[k] - th_E[k] - p.tilt_sensor.offset[k]),
                  0.5 * step + 5 * p.tilt_sensor.noise_std);
      }
    }
  }
  // With noise of the order of the step (dither) the mean is unbiased and the spread is
  // sqrt(sigma^2 + step^2 / 12).
  PlantParams p = Default().Ideal();
  p.tilt_sensor = Default().tilt_sensor;
  p.tilt_sensor.noise_std = 0.002;
  Plant plant(p);
  plant.Reset(x);
  const Eigen::Vector2d th_E = RotateProjectionAngles<double>(x.segment<2>(2), x[0] + x[1]);
  const double step = p.tilt_sensor.quantization;
  std::vector<double> a;
  for (int i = 0; i < 20000; ++i) a.push_back(plant.Read().tilt_E[0]);
  const double mean = std::accumulate(a.begin(), a.end(), 0.0) / a.size();
  EXPECT_NEAR(mean, th_E[0] + p.tilt_sensor.offset[0], 1e-4);
  double var = 0;
  for (double v : a) var += (v - mean) * (v - mean);
  const double expected = std::sqrt(0.002 * 0.002 + step * step / 12);
  EXPECT_NEAR(std::sqrt(var / a.size()), expected, 0.05 * expected);
}

TEST(Plant, PendulumEncoderInPlaceOfTheHallSensors) {
  PlantParams p = Default().Ideal();
  p.tilt_sensor.type = TiltSensorParams::Type::kEncoder;
  p.tilt_sensor.counts_per_rev = 4096;
  p.tilt_sensor.quantization = 2 * M_PI / 4096;
  Plant plant(p);
  State<double> x = Upright(0.0, 1.5);
  x[2] = 0.01;
  plant.Reset(x);
  const Measurement r1 = plant.Read(), r2 = plant.Read();
  EXPECT_EQ(r1.tilt_E, r2.tilt_E);  // no noise
  EXPECT_NEAR(r1.tilt_counts[0] * 2 * M_PI / 4096, r1.tilt_E[0], 1e-15);
}

TEST(Plant, IsDeterministicForASeedAndVariesAcrossSeeds) {
  auto run = [](std::uint64_t seed) {
    PlantParams p = Default();
    p.seed = seed;
    Plant plant(p);
    plant.Reset(Upright());
    std::vector<double> out;
    for (int k = 0; k < 50; ++k) {
      plant.Advance(Eigen::Vector2d(5.0, 2.0), 0.002);
      out.push_back(plant.Read().tilt_E[0]);
    }
    out.push_back(plant.friction_law().params().coulomb[0]);
    out.push_back(plant.state()[0]);
    return out;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
  // The friction variation stays within its spread.
  for (std::uint64_t s = 0; s < 50; ++s) {
    const FrictionLawParams f = DrawFrictionVariation(Default().friction, s);
    EXPECT_LE(std::fabs(f.coulomb[0] / Default().friction.coulomb[0] - 1),
              Default().friction.variation + 1e-12);
  }
}

TEST(Plant, FallEventHaltsTheRun) {
  Plant plant(Default().Ideal());
  State<double> x = Upright();
  x[2] = 0.05;
  plant.Reset(x);
  for (int k = 0; k < 1000 && !plant.halted(); ++k) plant.Advance(Eigen::Vector2d::Zero(), 0.002);
  ASSERT_TRUE(plant.halted());
  ASSERT_FALSE(plant.events().empty());
  const Event& e = plant.events().back();
  EXPECT_EQ(e.type, EventType::kPendulumFallen);
  EXPECT_GT(e.t, 0.3);
  EXPECT_LT(e.t, 1.5);
  EXPECT_GT(std::fabs(plant.state()[2]), Default().fall_tilt);
  const double t = plant.time();
  plant.Advance(Eigen::Vector2d(1, 1), 0.002);
  EXPECT_EQ(plant.time(), t);  // halted: nothing moves any more
}

TEST(Plant, JumpEventWhenTheNormalForceTurnsNegative) {
  Plant plant(Default().Ideal());
  State<double> x = Upright();
  x[3] = 0.2;
  x[7] = 12.0;  // a violent swing
  plant.Reset(x);
  plant.Advance(Eigen::Vector2d::Zero(), 0.002);
  ASSERT_TRUE(plant.halted());
  EXPECT_EQ(plant.events().back().type, EventType::kPendulumJumped);
  EXPECT_LT(plant.events().back().values[0].second, 0.0);
}

TEST(Plant, LimitEventsAreRecordedOncePerCrossing) {
  PlantParams p = FlippedGravity(Default().Ideal());
  Plant plant(p);
  State<double> x = Upright(2.55, 1.0);
  x[4] = 1.0;  // joint 1 runs through its upper limit 2.6 rad
  plant.Reset(x);
  for (int k = 0; k < 100; ++k) plant.Advance(Eigen::Vector2d::Zero(), 0.002);
  int joint_events = 0, workspace_events = 0;
  for (const Event& e : plant.events()) {
    joint_events += e.type == EventType::kJointLimit;
    workspace_events += e.type == EventType::kWorkspaceLimit;
  }
  EXPECT_EQ(joint_events, 1);
  EXPECT_EQ(workspace_events, 1);  // outside the box x >= 0 all along: one crossing, one event
  const Event& first = plant.events().front();
  EXPECT_NEAR(first.t, 0.0, 1e-12);  // already outside the box at the start
  EXPECT_EQ(first.type, EventType::kWorkspaceLimit);
}

TEST(Plant, VelocityLimitEvent) {
  Plant plant(FlippedGravity(Default().Ideal()));
  State<double> x = Upright(0.0, 1.5);
  x[4] = 7.5;  // beyond robot.velocity_limit = 7 rad/s
  plant.Reset(x);
  for (int k = 0; k < 10; ++k) plant.Advance(Eigen::Vector2d::Zero(), 0.002);
  int n = 0;
  for (const Event& e : plant.events()) {
    if (e.type != EventType::kVelocityLimit) continue;
    ++n;
    EXPECT_EQ(e.values[0].second, 1.0);  // joint 1
    EXPECT_GT(e.values[1].second, 7.0);
  }
  EXPECT_EQ(n, 1);
}

TEST(Plant, BadInputIsAnError) {
  Plant plant(Default());
  State<double> x = Upright();
  x[2] = 1.0;
  EXPECT_THROW(plant.Reset(x), Error);  // beyond fall_tilt
  x[2] = NAN;
  EXPECT_THROW(plant.Reset(x), Error);
  plant.Reset(Upright());
  EXPECT_THROW(plant.Advance(Eigen::Vector2d(NAN, 0), 0.002), Error);
  EXPECT_THROW(plant.Advance(Eigen::Vector2d(0, 0), -1), Error);
  PlantParams bad = Default();
  bad.substep = 1e-3;
  EXPECT_THROW(Plant{bad}, Error);
}

}  // namespace
}  // namespace scara
