// Experiments on the closed loop that the docs report: the quantisation limit cycle (paper Fig. 10) and the
// largest initial tilt a controller recovers.
#pragma once

#include <functional>
#include <memory>
#include <ostream>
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
// CSV `quantization,alpha_amplitude,dalpha_amplitude,beta_amplitude,pivot_rms_error,balanced` (balanced 0/1).
void WriteLimitCycleCsv(std::ostream& out, const std::vector<LimitCycle>& cycles);
// CSV `quantization,t,alpha,dalpha`: every cycle's phase-plane trace.
void WritePhasePlaneCsv(std::ostream& out, const std::vector<LimitCycle>& cycles);

struct TiltRecovery {
  double direction = 0;      // rad: initial tilt (alpha, beta) = tilt * (cos, sin)(direction)
  double largest_tilt = 0;   // rad, the largest initial tilt that still ends balanced
  double first_failure = 0;  // rad, the smallest tilt found to fail
};

struct LargestTilt {
  std::string controller;      // Controller::Name()
  double duration = 0;         // s, of each run
  BalanceCriterion criterion;  // what "recovered" means
  std::vector<TiltRecovery> directions;
};

// Bisection on the initial tilt magnitude in each direction; "recovered" means RunSummary::balanced (by
// `criterion`) at the end of a `duration` s run from rest at the default set point. Throws scara::Error
// for a resolution that is not > 0.
LargestTilt MeasureLargestTilt(const RobotFile& robot, const ControllerFactory& make,
                               const std::vector<double>& directions, double duration, double resolution,
                               const BalanceCriterion& criterion = {});

}  // namespace scara
