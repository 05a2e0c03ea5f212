// Open-loop simulation of the plant under a torque schedule, sampled at a fixed output period.
#pragma once

#include <string>
#include <vector>

#include "scara/io/csv.h"
#include "scara/plant/plant.h"

namespace scara {

// One output sample of the true plant.
struct PlantSample {
  double t = 0;                 // s
  State<double> x;              // true link-side state
  Eigen::Vector2d tau;          // N m, applied (saturated) torque held over the next interval
  Eigen::Vector2d motor_angle;  // rad, joint side
  Eigen::Vector2d friction;     // N m
  double normal_force = 0;      // N
  Eigen::Vector2d p_pivot_W;    // m, end effector (pivot) position
  Vec3<double> p_tip_W;         // m, pivot + length * u, pivot at z = 0
  double energy = 0;            // J
  Measurement measurement;      // what the sensors read at t (encoders, tilt sensor in the EE frame)
};

struct OpenLoopResult {
  std::vector<PlantSample> samples;
  std::vector<Event> events;
  bool halted = false;  // the pendulum fell or jumped out of its notch; samples end there
};

// Runs `plant` from x0 for `duration` s (at most 1e6 s), torques from `schedule` (changes honoured exactly,
// also between output samples), one sample every `dt_out` s from t = 0 and one at `duration` if that is not
// on the grid.
OpenLoopResult SimulateOpenLoop(Plant& plant, const State<double>& x0, const TorqueSchedule& schedule,
                                double duration, double dt_out);

// The column names written by WriteSamplesCsv.
std::vector<std::string> PlantSampleColumns();
void WriteSamplesCsv(const std::vector<PlantSample>& samples, std::ostream& out);

}  // namespace scara
