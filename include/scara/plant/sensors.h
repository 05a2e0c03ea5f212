// The robot's sensors as the plant simulates them: motor-side joint encoders and the tilt sensor in the end
// effector (two Hall-effect sensors, or a 4096-pulse encoder in their place).
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "scara/hw/measurement.h"
#include "scara/params/params.h"

namespace scara {

class Sensors {
 public:
  Sensors(const PlantParams& params, std::uint64_t seed);

  // Samples the sensors. `motor_angle` is the motor position in joint-side radians (= q for rigid joints),
  // `link_angle` the link angles (they set the end-effector frame) and theta_W the projection angles in the
  // world frame. Draws noise.
  Measurement Sample(double t, const Eigen::Vector2d& motor_angle, const Eigen::Vector2d& link_angle,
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
