// The robot's sensors as the plant simulates them: motor-side joint encoders and the tilt sensor in the end
// effector (two Hall-effect sensors, or a 4096-pulse encoder in their place).
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "scara/params/params.h"

namespace scara {

// One sample of every sensor, as the robot's electronics deliver it.
struct SensorReading {
  double t = 0;                                         // s, time stamp
  std::array<std::int64_t, 2> joint_counts{};           // motor-side encoder counts (0 = joint angle 0)
  Eigen::Vector2d q_encoder = Eigen::Vector2d::Zero();  // rad, joint side: counts * 2 pi / (n cpr)
  std::array<std::int64_t, 2> tilt_counts{};            // converter codes of (alpha_E, beta_E)
  Eigen::Vector2d tilt_E = Eigen::Vector2d::Zero();     // rad, (alpha_E, beta_E) in the end-effector frame
};

class Sensors {
 public:
  Sensors(const PlantParams& params, std::uint64_t seed);

  // Samples the sensors. `motor_angle` is the motor position in joint-side radians (= q for rigid joints),
  // `link_angle` the link angles (they set the end-effector frame) and theta_W the projection angles in the
  // world frame. Draws noise.
  SensorReading Sample(double t, const Eigen::Vector2d& motor_angle, const Eigen::Vector2d& link_angle,
                       const Eigen::Vector2d& theta_W);

  // Joint-side radians per encoder count (0 for exact angles).
  Eigen::Vector2d joint_resolution() const { return joint_resolution_; }
  // Radians per tilt code (0 for exact angles).
  double tilt_resolution() const { return tilt_resolution_; }

 private:
  TiltSensorParams tilt_;
  Eigen::Vector2d joint_resolution_;
  double tilt_resolution_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace scara
