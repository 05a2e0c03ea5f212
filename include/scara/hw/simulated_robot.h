// The in-process simulated robot: the plant behind the hardware interface.
#pragma once

#include <deque>

#include "scara/hw/robot_interface.h"
#include "scara/plant/plant.h"

namespace scara {

class SimulatedRobot final : public RobotInterface {
 public:
  // `plant` must outlive this object and be Reset() already. `computation_delay` (0 or 1 samples): with 1,
  // the torque written in one sample is applied during the next one (as when the drives latch new set points
  // at the next clock tick), and zero torque during the first.
  SimulatedRobot(Plant& plant, double sample_period, int computation_delay);

  Measurement Read() override;
  void Write(const Eigen::Vector2d& tau_joint) override;
  double sample_period() const override { return sample_period_; }

  // The simulation's truth, for logging and experiments only (never for a controller).
  const Plant& plant() const { return plant_; }

 private:
  Plant& plant_;
  double sample_period_;
  int computation_delay_;
  std::deque<Eigen::Vector2d> pending_;
};

}  // namespace scara
