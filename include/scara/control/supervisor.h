// The last stage before the hardware interface, for every controller. Supervisor keeps the joint torques
// inside the torque limits; SafeStop, armed whenever the loop runs on a robot, watches each sample for a
// reason to stop (the pendulum fallen, the pivot out of the workspace, a joint near its limit or faster than
// its velocity limit, an implausible sensor reading) and then takes over from the controller: it brakes the
// joints to rest within the torque limits and asks the drives off (a stop category 1: controlled stop, then
// torque off).
#pragma once

#include <optional>

#include <Eigen/Core>

#include "scara/common/enum_names.h"
#include "scara/estimation/estimator.h"
#include "scara/hw/measurement.h"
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

// Why a run on a robot ended.
enum class StopReason {
  kNone,
  kDuration,         // --duration reached (braked to rest like any stop)
  kTilt,             // the estimated tilt beyond control.safe_stop.max_tilt: the pendulum has fallen
  kWorkspace,        // the estimated pivot beyond the workspace by more than workspace_margin
  kJointLimit,       // an encoder angle within joint_limit_margin of its limit
  kVelocityLimit,    // an estimated joint rate beyond the arm's velocity_limit
  kSensorFault,      // a non-finite estimate, or a reading that jumped more than max_*_step in one sample
  kRobotStopped,     // the robot reported safe torque off (its watchdog or a limit)
  kLinkLost,         // no valid state for control.realtime.watchdog_samples samples
  kInterrupted,      // SIGINT / SIGTERM
  kControllerFault,  // a non-finite torque, or an error thrown inside the loop
};
template <>
struct EnumNames<StopReason> {
  static constexpr std::array<std::pair<StopReason, const char*>, 11> kNames{
      {{StopReason::kNone, "none"},
       {StopReason::kDuration, "duration"},
       {StopReason::kTilt, "tilt"},
       {StopReason::kWorkspace, "workspace"},
       {StopReason::kJointLimit, "joint_limit"},
       {StopReason::kVelocityLimit, "velocity_limit"},
       {StopReason::kSensorFault, "sensor_fault"},
       {StopReason::kRobotStopped, "robot_stopped"},
       {StopReason::kLinkLost, "link_lost"},
       {StopReason::kInterrupted, "interrupted"},
       {StopReason::kControllerFault, "controller_fault"}}};
};

class SafeStop {
 public:
  // `sample_period` (s, > 0): the step triggers allow their step per sample period elapsed on the robot's
  // clock between two readings, so that a state lost on the link does not read as a jump; 0: per reading.
  SafeStop(const SafeStopParams& params, const ArmParams& arm, const WorkspaceParams& workspace,
           double sample_period = 0);

  // The first trigger that fires on this sample (kNone: none). `m` is the raw measurement the estimate `e`
  // was made from; the step triggers compare it with the previous sample's.
  StopReason Check(const Measurement& m, const StateEstimate& e);

  // Starts braking at time t (s) for `reason` (kept from the first call).
  void Begin(StopReason reason, double t);
  bool braking() const { return reason_ != StopReason::kNone; }
  StopReason reason() const { return reason_; }
  double start_time() const { return start_; }
  // The braking torque for this sample, -D dq within the torque limits (N m); zero for a non-finite rate.
  Eigen::Vector2d BrakingTorque(const StateEstimate& e) const;
  // True once the joints are at rest (|dq| < rest_velocity, after at least kMinBrakingTime of braking) or
  // max_braking_time has passed: drives off.
  bool Done(const StateEstimate& e) const;
  static constexpr double kMinBrakingTime = 0.02;  // s: 10 time constants of the default 80 Hz rate filter

 private:
  SafeStopParams params_;
  ArmParams arm_;
  WorkspaceParams workspace_;
  double sample_period_;
  bool have_last_ = false;
  Measurement last_;
  StopReason reason_ = StopReason::kNone;
  double start_ = 0;
};

}  // namespace scara
