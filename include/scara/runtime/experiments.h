// Experiments on the closed loop that the docs report: the quantisation limit cycle (paper Fig. 10) and the
// largest initial tilt a controller recovers.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "scara/control/controller.h"
#include "scara/params/params.h"
#include "scara/params/scenario.h"
#include "scara/runtime/closed_loop.h"

namespace scara {

using ControllerFactory = std::function<std::unique_ptr<Controller>(const RobotFile&)>;

struct LimitCycle {
  double quantization = 0;      // rad, Hall converter step
  double alpha_amplitude = 0;   // rad, half the peak-to-peak of alpha after the transient
  double dalpha_amplitude = 0;  // rad/s
  double beta_amplitude = 0;    // rad
  double pivot_rms_error = 0;   // m
  bool balanced = false;
  std::vector<double> t, alpha, dalpha;  // the phase-plane trace after the transient (true values)
};

// Balances from rest for `duration` s with the Hall quantisation set to each step and measures the limit
// cycle after `settle` s.
std::vector<LimitCycle> MeasureLimitCycles(const RobotFile& robot, const ControllerFactory& make,
                                           const std::vector<double>& quantizations, double duration,
                                           double settle);

struct TiltRecovery {
  double direction = 0;      // rad: initial tilt (alpha, beta) = tilt * (cos, sin)(direction)
  double largest_tilt = 0;   // rad, the largest initial tilt that still ends balanced
  double first_failure = 0;  // rad, the smallest tilt found to fail
};

// Bisection on the initial tilt magnitude in each direction; "recovered" means RunSummary::balanced at the
// end of a `duration` s run of the tilt-recovery scenario.
std::vector<TiltRecovery> MeasureLargestTilt(const RobotFile& robot, const ControllerFactory& make,
                                             const std::vector<double>& directions, double duration,
                                             double resolution);

}  // namespace scara
