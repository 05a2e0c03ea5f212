// The real-time runner: the control loop on a robot behind the robot link (`run --robot udp://HOST:PORT`).
// The robot is the clock: each state it sends is read, estimated, controlled (the same estimator, controller,
// friction compensation and supervisor as the simulated loop) and answered with one command. The supervisor's
// safe stop is armed throughout; every run ends through it (or with the drives asked off when the link is
// lost), and the run's account — what each sample saw and sent, the cycle's latency, the link's losses — is
// the result.
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "scara/control/controller.h"
#include "scara/control/dynamic_compensation.h"
#include "scara/control/supervisor.h"
#include "scara/hw/udp_robot.h"
#include "scara/params/params.h"
#include "scara/runtime/closed_loop.h"
#include "scara/runtime/realtime.h"

namespace scara {

struct RobotRunOptions {
  double duration = 10;                          // s of robot time from the first state; then the safe stop
  std::optional<Eigen::Vector2d> setpoint_W;     // m; nullopt: where the pivot is at start-up
  BalanceCriterion criterion;                    // judged on the estimate over the window before the stop
  const std::atomic<bool>* interrupt = nullptr;  // becomes true: stop (SIGINT / SIGTERM)
  bool rearm = false;                            // start-up asks the robot to clear a latched safe torque off
};

// What the loop does in a sample.
enum class RunPhase { kControl, kBraking, kOff };
template <>
struct EnumNames<RunPhase> {
  static constexpr std::array<std::pair<RunPhase, const char*>, 3> kNames{
      {{RunPhase::kControl, "control"}, {RunPhase::kBraking, "braking"}, {RunPhase::kOff, "off"}}};
};

struct RobotLogRow {
  double t = 0;             // s, the robot's clock
  std::uint32_t seq = 0;    // of the state
  std::uint16_t flags = 0;  // of the state
  Measurement measurement;  // as received
  State<double> x_estimate = State<double>::Zero();
  Eigen::Vector2d p_pivot_W = Eigen::Vector2d::Zero();             // m, estimated
  double pivot_error = 0;                                          // m, |p - x0| of the estimate
  Eigen::Vector2d pivot_acceleration_W = Eigen::Vector2d::Zero();  // m/s^2 commanded
  Eigen::Vector2d tau_rigid_body = Eigen::Vector2d::Zero();        // N m
  Eigen::Vector2d tau = Eigen::Vector2d::Zero();                   // N m sent (after compensation and limits)
  Eigen::Vector2d tau_applied = Eigen::Vector2d::Zero();           // N m, what the robot reported it applied
  // s, how late the state arrived against the robot's sample schedule (its arrival less its robot time,
  // against the least of the last 256 states'); the solve's deadline and Prepare's time are that much shorter
  double lateness = 0;
  double latency = 0;                                              // s, state received -> command sent
  bool late = false;  // the next state had arrived before the answer went
  ControlLaw law = ControlLaw::kUnset;
  RunPhase phase = RunPhase::kControl;
};

struct CycleStatistics {
  double latency_median = 0, latency_p99 = 0, latency_p999 = 0, latency_max = 0;  // s, receive -> send
  long samples = 0;                                                               // states answered
  long answered_late = 0;     // after the next state had arrived
  long answered_over_period = 0;  // more than one sample period after their own state's arrival: the loop late
  long states_missed = 0;     // states the robot sent that were never read (lost or superseded)
  long longest_late_run = 0;  // consecutive samples late or missing
  LinkStatistics link;        // the controller side's counters
};

struct RobotRunSummary {
  std::string controller;
  std::string robot;         // udp://HOST:PORT
  double sample_period = 0;  // s
  double duration = 0;       // s of robot time from the first state to the last
  StopReason stop_reason = StopReason::kNone;
  double stop_time = -1;  // s, robot clock, when the stop began
  std::string message;    // what ended the run, in words
  BalanceCriterion criterion;
  bool balanced = false;              // on the estimate, over criterion.window before the stop
  double max_tilt = 0;                // rad, estimate, while controlling
  double final_pivot_error = 0;       // m, estimate, when the stop began
  double max_torque = 0;              // N m, max |tau| sent
  // Samples served by each ControlLaw, indexed by its value.
  std::array<long, EnumNames<ControlLaw>::kNames.size()> law_samples{};
  long braking_samples = 0;
  bool drives_off_confirmed = false;  // a state after the stop reported the drives off
  CycleStatistics cycle;
  RealTimeSetup realtime;
  std::optional<MpcRunStatistics> solver_statistics;
};

struct RobotRunResult {
  std::vector<RobotLogRow> log;
  RobotRunSummary summary;
};

// Runs `controller` on `robot_link` (not yet connected) for options.duration s, then stops through the safe
// stop. The controller is Reset first, before the link connects, so that its set-up (an NMPC's priming solve)
// does not delay the first answer while the robot streams states. Then the link connects (UdpRobot::Connect
// with options.rearm), and the controller is Started from the state that answered start-up
// (Controller::Start). `realtime` is what the caller's SetUpRealTime did (recorded in the summary). Returns
// normally for every way a run can end once connected (summary.stop_reason); throws RobotLinkLost when the
// robot does not answer start-up, and otherwise only for errors in the arguments.
RobotRunResult RunOnRobot(const RobotFile& robot, UdpRobot& robot_link, Controller& controller,
                          const FrictionCompensation& friction_compensation, const RobotRunOptions& options,
                          const RealTimeSetup& realtime);

// The exit code of a run that ended this way: 0 for the duration (and an interrupt), 3 link lost, 4 a safe
// stop or the robot's own stop, 5 a controller fault.
int ExitCode(StopReason reason);

// log.csv of a robot run: one row per state answered.
void WriteRobotLogCsv(const std::vector<RobotLogRow>& log, std::ostream& out);

}  // namespace scara
