// The control loop in simulated time: at every sample read -> estimate -> controller -> friction
// compensation -> supervisor (torque limits) -> write, on the plant behind the hardware interface. Logs the
// truth beside the estimate and summarises the run. As fast as the computer goes, unless the controller has
// work on the wall clock beside the loop (Controller::RequiresRealTime, the threaded NMPC): then every sample
// starts at its slot, start + k T of wall clock.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "scara/control/controller.h"
#include "scara/control/dynamic_compensation.h"
#include "scara/control/supervisor.h"
#include "scara/params/params.h"
#include "scara/params/scenario.h"
#include "scara/plant/plant.h"

namespace scara {

struct LogRow {
  double t = 0;
  State<double> x_true;                  // plant truth
  State<double> x_estimate;              // what the controller saw
  Eigen::Vector2d pivot_acceleration_W;  // m/s^2 commanded
  Eigen::Vector2d tau_rigid_body;        // N m
  Eigen::Vector2d tau;                   // N m, written (after friction compensation and limits)
  Eigen::Vector2d p_pivot_W;             // m, true
  double pivot_error = 0;                // m, |p - x0|
  double workspace_violation = 0;        // m, > 0 outside
  double compute_time = 0;               // s, estimation + controller + compensation
  std::string events;                    // events of this sample, ';'-separated
  ControlLaw law = ControlLaw::kUnset;   // the controller's law this sample (ControlOutput::law)
};

// When a run counts as balanced: it did not fall, ran its whole duration, and over its last `window` s the
// tilt stayed below `max_tilt` and the pivot within `max_pivot_error` of the set point. The pivot's settling
// time uses the same band; the rms tilt and torque leave out the first `transient` s.
struct BalanceCriterion {
  double window = 1.0;            // s
  double max_tilt = 0.02;         // rad, max(|alpha|, |beta|)
  double max_pivot_error = 0.01;  // m
  double transient = 1.0;         // s
  double limit_cycle_window = 2.0;  // s: the limit-cycle amplitude is measured over the run's last this long
  // "upright within 0.02 rad, pivot within 0.01 m of x0 over the last 1 s": the criterion in words.
  std::string Describe() const;
};

struct RunSummary {
  std::string controller;
  std::string scenario;
  double duration = 0;                 // s simulated
  BalanceCriterion criterion;          // what `balanced`, the settling time and the rms values mean
  bool balanced = false;               // upright, pivot settled at x0 at the end, not fallen
  bool fell = false;                   // the pendulum fell or jumped out of its notch
  double fall_time = -1;               // s, when it fell (-1: it did not)
  double max_tilt = 0;                 // rad, max over the run of max(|alpha|, |beta|)
  double rms_tilt = 0;                 // rad, sqrt(mean(alpha^2 + beta^2)) after criterion.transient
  double final_pivot_error = 0;        // m
  double rms_pivot_error = 0;          // m, after criterion.transient
  // rad, (alpha, beta): half the peak-to-peak of the true tilt over the last criterion.limit_cycle_window s
  Eigen::Vector2d limit_cycle_amplitude = Eigen::Vector2d::Zero();
  double pivot_settling_time = -1;  // s, from when on the pivot stays within max_pivot_error of x0 (-1: never)
  double max_workspace_violation = 0;  // m
  double max_torque = 0;               // N m, max |tau| written
  Eigen::Vector2d peak_torque = Eigen::Vector2d::Zero();  // N m, per joint, max |tau| written
  Eigen::Vector2d rms_torque = Eigen::Vector2d::Zero();  // N m, per joint, after criterion.transient
  long saturated_samples = 0;
  std::vector<Event> events;
  double compute_median = 0, compute_p99 = 0, compute_max = 0;  // s per sample
  bool real_time = false;                                       // paced to the wall clock
  long overruns = 0;        // real time: samples that started after their slot had ended (> T late)
  double max_lateness = 0;  // s, real time: the latest start of a sample after its slot began
  std::optional<MpcRunStatistics> solver_statistics;  // Controller::SolverStatistics() at the end of the run
  bool safe_stop_armed = false;                       // run --safe-stop: the supervisor's safe stop was on
  StopReason stop_reason = StopReason::kNone;         // what stopped the run early (kNone: it ran its duration)
  double stop_time = -1;                              // s, when the safe stop began braking
};

struct ClosedLoopResult {
  std::vector<LogRow> log;
  RunSummary summary;
};

// One sample's torque from an estimate, the same on the simulated loop and on a robot: the controller's
// command through the friction compensation and the supervisor's torque limits.
struct ControlStep {
  ControlOutput out;
  Eigen::Vector2d tau = Eigen::Vector2d::Zero();  // N m, what is written
};
ControlStep ComputeControlStep(Controller& controller, const StateEstimate& estimate, const Setpoint& setpoint,
                               const FrictionCompensation& friction_compensation, Supervisor& supervisor,
                               double friction_lookahead);

// Runs `scenario` with `controller`; the plant is built from robot.plant (with the scenario's sensor
// override) and the controller side from robot.model / robot.control; `criterion` judges the run. With
// `safe_stop` (robot.control.safe_stop, as on a robot) the supervisor's safe stop watches every sample, and a
// trigger brakes the arm to rest and ends the run (summary.stop_reason); without it, as by default, the
// controllers run their whole duration whatever happens.
ClosedLoopResult RunClosedLoop(const RobotFile& robot, const PlantParams& plant_params,
                               const Scenario& scenario, Controller& controller,
                               const FrictionCompensation& friction_compensation,
                               const BalanceCriterion& criterion = {}, bool safe_stop = false);

// log.csv: one row per sample, or every `every`-th sample from the first (docs/control.md "Command line").
// The summary's JSON is report/json.h's.
void WriteLogCsv(const std::vector<LogRow>& log, std::ostream& out, int every = 1);

}  // namespace scara
