// The estimator: the end-effector -> world rotation of the tilt, the offset calibration, the filtered
// difference and the Kalman filter.
#include <gtest/gtest.h>

#include <random>

#include "scara/common/error.h"
#include "scara/estimation/estimator.h"
#include "scara/model/arm_kinematics.h"
#include "scara/model/pendulum.h"
#include "test_util.h"

namespace scara {
namespace {

Measurement Sample(double t, const Eigen::Vector2d& q, const Eigen::Vector2d& theta_W) {
  Measurement m;
  m.t = t;
  m.q_encoder = q;
  m.tilt_E = RotateProjectionAngles<double>(theta_W, q[0] + q[1]);
  return m;
}

TEST(Estimator, RotatesTheTiltFromTheEndEffectorIntoTheWorld) {
  EstimationParams p = testing::DefaultRobot().control.estimation;
  p.tilt_offset.setZero();
  Estimator est(p, testing::DefaultRobot().model, 0.002);
  // The end effector turned by 90 deg: a Hall reading of alpha_E = -0.1 is a lean toward world +x.
  Measurement m;
  m.q_encoder = Eigen::Vector2d(0.5, M_PI / 2 - 0.5);
  m.tilt_E = Eigen::Vector2d(-0.1, 0.0);
  const StateEstimate e = est.Update(m, Eigen::Vector2d::Zero());
  EXPECT_NEAR(e.theta_W[0], 0.0, 1e-12);
  EXPECT_NEAR(e.theta_W[1], 0.1, 1e-12);
  // Any tilt and yaw round-trips through the sensor frame.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    est.Reset();
    const Eigen::Vector2d q(2 * u(rng), 2 * u(rng)), th(0.4 * u(rng), 0.4 * u(rng));
    EXPECT_LT((est.Update(Sample(0, q, th), Eigen::Vector2d::Zero()).theta_W - th).norm(), 1e-12);
  }
}

TEST(Estimator, SubtractsTheCalibratedOffsetInTheSensorFrame) {
  const EstimationParams& p = testing::DefaultRobot().control.estimation;
  Estimator est(p, testing::DefaultRobot().model, 0.002);
  Measurement m;
  m.q_encoder = Eigen::Vector2d(0.3, 1.2);
  m.tilt_E = p.tilt_offset;  // the sensor reads its offset: the pendulum is upright
  EXPECT_LT(est.Update(m, Eigen::Vector2d::Zero()).theta_W.norm(), 1e-15);
}

TEST(Estimator, ChecksItsFiltersAgainstItsOwnSamplePeriodOnly) {
  const EstimationParams p = testing::DefaultRobot().control.estimation;  // cutoffs 80 and 10 Hz
  EXPECT_NO_THROW(Estimator(p, testing::DefaultRobot().model, 0.001));
  EXPECT_NO_THROW(Estimator(p, testing::DefaultRobot().model, 0.005));
  try {
    Estimator(p, testing::DefaultRobot().model, 0.01);  // Nyquist 50 Hz: the 80 Hz joint-rate filter is above
    ADD_FAILURE() << "accepted an 80 Hz filter at 100 Hz sampling";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("control.estimation.joint_rate_cutoff"), std::string::npos) << e.what();
  }
}

TEST(Estimator, FilteredDifferenceTracksARamp) {
  FilteredDifference d(25.0, 0.002);
  Eigen::Vector2d rate;
  for (int k = 0; k < 200; ++k) rate = d.Update(Eigen::Vector2d(0.3 * k * 0.002, -1.0 * k * 0.002));
  EXPECT_NEAR(rate[0], 0.3, 1e-9);
  EXPECT_NEAR(rate[1], -1.0, 1e-9);
}

// Over time stamps: a ramp sampled with a gap (a lost reading) keeps its rate, where the fixed-period
// update would read the gap's step as three times the speed.
TEST(Estimator, FilteredDifferenceOverTimeStampsKeepsARampsRateAcrossAGap) {
  const double T = 0.002, rate = 0.7;
  FilteredDifference stamped(80.0, T), fixed(80.0, T);
  double t = 0;
  Eigen::Vector2d r_stamped, r_fixed;
  for (int k = 0; k < 200; ++k) {
    t += (k == 150 ? 3 : 1) * T;  // readings 149 -> 150 three periods apart
    const Eigen::Vector2d v(rate * t, -rate * t);
    r_stamped = stamped.Update(v, k == 0 ? 0.0 : (k == 150 ? 3 : 1) * T);
    r_fixed = fixed.Update(v);
    if (k == 150) {
      EXPECT_NEAR(r_stamped[0], rate, 1e-9);
      EXPECT_GT(r_fixed[0], 1.5 * rate);
    }
  }
  EXPECT_NEAR(r_stamped[1], -rate, 1e-9);
}

TEST(Estimator, JointRatesAndPivotVelocity) {
  const RobotFile& robot = testing::DefaultRobot();
  Estimator est(robot.control.estimation, robot.model, 0.002);
  StateEstimate e;
  const Eigen::Vector2d dq(0.4, -0.2);
  for (int k = 0; k < 200; ++k) {
    e = est.Update(Sample(k * 0.002, Eigen::Vector2d(0.1, 1.3) + dq * (k * 0.002), Eigen::Vector2d::Zero()),
                   Eigen::Vector2d::Zero());
  }
  EXPECT_LT((e.dq - dq).norm(), 1e-9);
  EXPECT_LT((e.v_pivot_W - Jacobian<double>(robot.model.arm, e.q) * dq).norm(), 1e-9);
}

TEST(Estimator, KalmanFilterFollowsTheLinearPendulumBetterThanTheDifference) {
  // Quantised angles of a pendulum driven by a known pivot acceleration: the Kalman filter's rate error is
  // well below the filtered difference's.
  const RobotFile& robot = testing::DefaultRobot();
  const PlanarLinearModel lin = PlanarPendulumModel(robot.model.pendulum, robot.model.gravity);
  EstimationParams kp = robot.control.estimation;
  kp.tilt_rate = EstimationParams::TiltRate::kKalman;
  kp.process_noise = 0.05;  // rad/s^2, std per sample of the unmodelled tilt acceleration
  kp.measurement_noise = 0.003 / std::sqrt(12.0);
  kp.tilt_offset.setZero();
  EstimationParams fp = robot.control.estimation;
  fp.tilt_offset.setZero();
  Estimator kalman(kp, robot.model, 0.002), diff(fp, robot.model, 0.002);
  // A stable trajectory: angle = 0.02 sin(3 t), pivot acceleration that produces it.
  double err_k = 0, err_d = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 0.002;
    const double th = 0.02 * std::sin(3 * t), dth = 0.06 * std::cos(3 * t), ddth = -0.18 * std::sin(3 * t);
    const double ddp = (lin.A(1, 0) * th - ddth) / -lin.B(1);  // ddth = a th + B1 ddp
    const double q = std::round(th / 0.003) * 0.003;
    const Eigen::Vector2d acc(ddp, ddp);
    const StateEstimate ek = kalman.Update(Sample(t, Eigen::Vector2d(0, 1.5), Eigen::Vector2d(q, 0)), acc);
    const StateEstimate ed = diff.Update(Sample(t, Eigen::Vector2d(0, 1.5), Eigen::Vector2d(q, 0)), acc);
    if (t > 1.0) {
      err_k += std::pow(ek.dtheta_W[0] - dth, 2);
      err_d += std::pow(ed.dtheta_W[0] - dth, 2);
    }
  }
  EXPECT_LT(err_k, 0.25 * err_d);
}

}  // namespace
}  // namespace scara
