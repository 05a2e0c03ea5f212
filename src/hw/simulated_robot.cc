#include "scara/hw/simulated_robot.h"

#include <cmath>

#include "scara/common/error.h"

namespace scara {

SimulatedRobot::SimulatedRobot(Plant& plant, double sample_period, int computation_delay)
    : plant_(plant), sample_period_(sample_period), computation_delay_(computation_delay) {
  SCARA_THROW_UNLESS(std::isfinite(sample_period) && sample_period > 0,
                     "SimulatedRobot: the sample period must be > 0 s, got " << sample_period);
  SCARA_THROW_UNLESS(
      computation_delay == 0 || computation_delay == 1,
      "SimulatedRobot: the computation delay must be 0 or 1 samples, got " << computation_delay);
  for (int i = 0; i < computation_delay_; ++i) pending_.push_back(Eigen::Vector2d::Zero());
}

Measurement SimulatedRobot::Read() { return plant_.Read(); }

void SimulatedRobot::Write(const Eigen::Vector2d& tau_joint) {
  pending_.push_back(tau_joint);
  const Eigen::Vector2d applied = pending_.front();
  pending_.pop_front();
  plant_.Advance(applied, sample_period_);
}

}  // namespace scara
