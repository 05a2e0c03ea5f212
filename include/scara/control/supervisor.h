// The last stage before the hardware interface: keeps the joint torques inside the torque limits. (Fall,
// workspace and deadline checks with a fallback controller join it with the NMPC.)
#pragma once

#include <Eigen/Core>

#include "scara/params/params.h"

namespace scara {

class Supervisor {
 public:
  explicit Supervisor(const ArmParams& arm) : limit_(arm.torque_limit) {}
  // The torque clipped to +-robot.torque_limit (N m).
  Eigen::Vector2d Limit(const Eigen::Vector2d& tau) {
    const Eigen::Vector2d out = tau.cwiseMax(-limit_).cwiseMin(limit_);
    saturated_samples_ += (out != tau);
    return out;
  }
  long saturated_samples() const { return saturated_samples_; }

 private:
  Eigen::Vector2d limit_;
  long saturated_samples_ = 0;
};

}  // namespace scara
