// One sample of every sensor, as the robot's electronics deliver it: the value that crosses the hardware
// interface from the robot (real, simulated, or a plant process over a network link) to the controller.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace scara {

struct Measurement {
  double t = 0;                                         // s, time stamp of the sample
  std::array<std::int64_t, 2> joint_counts{};           // motor-side encoder counts (0 = joint angle 0)
  Eigen::Vector2d q_encoder = Eigen::Vector2d::Zero();  // rad, joint side: counts * 2 pi / (n cpr)
  std::array<std::int64_t, 2> tilt_counts{};            // converter codes of (alpha_E, beta_E)
  Eigen::Vector2d tilt_E = Eigen::Vector2d::Zero();     // rad, (alpha_E, beta_E) in the end-effector frame
};

}  // namespace scara
