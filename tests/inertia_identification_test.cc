// Identification of the arm's base inertial parameters on the plant: the base-parameter arm has the same
// dynamics as the true one; on noise-free angles the fit lands within 2 % of the plant's true values (with
// friction, elasticity and run-to-run variation in the plant); the error grows with angle noise; bad records
// are rejected.
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "scara/common/error.h"
#include "scara/ident/inertia_identification.h"
#include "scara/model/arm_dynamics.h"
#include "test_util.h"

namespace scara {
namespace {

TEST(BaseParameters, TheBaseParameterArmHasTheSameDynamics) {
  const ArmParams& arm = testing::DefaultRobot().model.arm;
  const ArmParams base = ArmWithBaseParameters(arm, ArmBaseParameters(arm));
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    const State<double> x = testing::RandomState(rng);
    const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
    EXPECT_LT((ArmMassMatrix<double>(base, q) - ArmMassMatrix<double>(arm, q)).norm(), 1e-12);
    EXPECT_LT((ArmCoriolis<double>(base, q, dq) - ArmCoriolis<double>(arm, q, dq)).norm(), 1e-12);
  }
  EXPECT_THROW(ArmWithBaseParameters(arm, Eigen::Vector4d(0.1, 0.1, 0.5, 0.01)), Error);  // not PD
  EXPECT_THROW(ArmWithBaseParameters(arm, Eigen::Vector4d(1.0, -0.1, 0.1, 0.01)), Error);
}

double WorstRelativeError(const InertiaFit& fit, const Eigen::Vector4d& truth) {
  return (fit.theta - truth).cwiseQuotient(truth).cwiseAbs().maxCoeff();
}

TEST(InertiaIdentification, NoiseFreeWithinTwoPercentAndErrorGrowsWithNoise) {
  RobotFile robot = testing::DefaultRobot();
  // A plant whose arm differs from the nominal model, so that the fit cannot just return the nominal values.
  ArmParams& true_arm = robot.plant.model.arm;
  true_arm.link[0].mass *= 1.1;
  true_arm.link[1].mass *= 0.9;
  true_arm.link[1].inertia *= 1.15;
  true_arm.rotor_inertia[1] *= 1.2;
  const Eigen::Vector4d truth = ArmBaseParameters(true_arm);
  const ExcitationOptions excitation;
  const InertiaFitOptions fit_options;
  AngleSensing exact;
  exact.quantized = false;
  const InertiaFit clean = FitBaseParameters(RecordExcitation(robot, robot.plant, excitation, exact),
                                             robot.model.arm, fit_options, "noise-free");
  const double clean_error = WorstRelativeError(clean, truth);
  std::cout << "noise-free: theta = " << clean.theta.transpose() << " (true " << truth.transpose()
            << "), worst " << 100 * clean_error << " %, condition " << clean.condition_number << "\n";
  EXPECT_LT(clean_error, 0.02);
  // The nominal values are more than 2 % off, so the test could fail.
  EXPECT_GT((ArmBaseParameters(robot.model.arm) - truth).cwiseQuotient(truth).cwiseAbs().maxCoeff(), 0.05);
  // Through the encoders and with added white noise: the reported uncertainty grows with the noise, and so
  // does the error (measured here, docs/identification.md has the table).
  double previous_std = 0, largest_error = 0;
  for (double noise : {0.0, 1e-3, 1e-2}) {
    AngleSensing noisy;
    noisy.angle_noise_std = noise;
    const InertiaFit fit = FitBaseParameters(RecordExcitation(robot, robot.plant, excitation, noisy),
                                             robot.model.arm, fit_options, "noisy");
    const double e = WorstRelativeError(fit, truth);
    const double std = fit.theta_std.cwiseQuotient(truth).maxCoeff();
    std::cout << "encoder + noise " << noise << " rad: worst error " << 100 * e << " %, largest 1-sigma "
              << 100 * std << " %\n";
    EXPECT_GT(std, previous_std);
    previous_std = std;
    largest_error = e;
  }
  EXPECT_GT(largest_error, clean_error);
}

TEST(InertiaIdentification, RejectsRecordsItCannotFit) {
  const RobotFile& robot = testing::DefaultRobot();
  ExcitationRecord rec;
  rec.sample_period = 0.002;
  rec.q.assign(100, Eigen::Vector2d::Zero());
  rec.tau.assign(100, Eigen::Vector2d::Zero());
  auto expect = [&](const ExcitationRecord& r, const std::string& fragment) {
    try {
      FitBaseParameters(r, robot.model.arm, InertiaFitOptions{}, "record.csv");
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("record.csv"), std::string::npos) << e.what();
    }
  };
  expect(rec, "too few");
  rec.q.assign(5000, Eigen::Vector2d(0.0, 1.5));  // standing still
  rec.tau.assign(5000, Eigen::Vector2d::Zero());
  expect(rec, "samples faster than");
}

}  // namespace
}  // namespace scara
