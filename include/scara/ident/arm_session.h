// The arm alone (pendulum taken off) behind a RobotInterface, as the identification experiments drive it on a
// robot: nothing is ever reset. A joint position controller moves the arm between runs on a smooth
// trajectory and waits until it is at rest; every sample is watched by the safe stop (control.safe_stop
// without its tilt and workspace triggers, which mean nothing without the pendulum, plus the velocity
// limits). A trigger brakes the joints to rest within the torque limits, asks the drives off and throws
// IdentificationStopped naming the run and the reason, so that a procedure can keep the data recorded so far.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include <Eigen/Core>

#include "scara/common/error.h"
#include "scara/control/supervisor.h"
#include "scara/estimation/estimator.h"
#include "scara/hw/robot_interface.h"
#include "scara/params/params.h"

namespace scara {

struct ArmSessionParams {
  // The position controller (moves, and the joint held still during another joint's run): PD per joint.
  Eigen::Vector2d stiffness = Eigen::Vector2d(400.0, 400.0);  // N m/rad
  Eigen::Vector2d damping = Eigen::Vector2d(20.0, 20.0);      // N m s/rad
  double move_speed = 1.5;  // rad/s, a move's largest joint speed (minimum-jerk profile; at most half the
                            // velocity limit)
  double move_acceleration = 3.0;  // rad/s^2, a move's largest joint acceleration
  double braking_torque_fraction = 0.8;  // of the torque limit, the most a Brake() uses
  double rest_velocity = 0.01;     // rad/s: both estimated joint rates below this ...
  double rest_time = 0.2;          // s: ... for this long: the arm is at rest
  double max_settle_time = 3.0;    // s: a move or a brake not at rest this long after its end stops the session
  double position_tolerance = 0.02;  // rad: a move must come to rest this close to its target (PD against
                                     // sticking friction leaves (Fc + Fs) / stiffness)
  const std::atomic<bool>* interrupt = nullptr;  // becomes true: stop (SIGINT / SIGTERM)
};

// A session stopped by the safe stop (after braking to rest and asking the drives off).
class IdentificationStopped : public Error {
 public:
  IdentificationStopped(StopReason reason, double t, std::string run, const std::string& message)
      : Error(message), reason_(reason), t_(t), run_(std::move(run)) {}
  StopReason reason() const { return reason_; }
  double time() const { return t_; }                 // s, robot clock, when the trigger fired
  const std::string& run() const { return run_; }    // the run under way (ArmSession::SetRun)

 private:
  StopReason reason_;
  double t_;
  std::string run_;
};

// One sample as the procedures see it.
struct ArmSample {
  double t = 0;                                  // s, robot clock
  Eigen::Vector2d q = Eigen::Vector2d::Zero();   // rad, encoder angles
  Eigen::Vector2d dq = Eigen::Vector2d::Zero();  // rad/s, filtered difference over the time stamps
                                                 // (control.estimation.joint_rate_cutoff)
  Measurement measurement;                       // as read (the tilt readings are ignored)
  // The torque written for the previous sample acted over it, one sample period before this one: false after
  // a late or lost command or a lost state (RobotInterface::previous_command_applied, the time stamps).
  bool previous_command_applied = false;
};

class ArmSession {
 public:
  // `robot` must outlive the session; the pendulum must be off. The safe stop's triggers come from
  // robot_file.control.safe_stop (tilt and workspace off), the joint-rate filter from its estimation block.
  ArmSession(RobotInterface& robot, const RobotFile& robot_file, const ArmSessionParams& params);

  // Reads one sample and checks it. On a trigger: brakes to rest, drives off, throws IdentificationStopped.
  // Every Read() must be answered by one Write() before the next.
  const ArmSample& Read();
  // Answers the sample read last with these torques (clipped to the torque limits).
  void Write(const Eigen::Vector2d& tau);
  // Ends the session: the sample read last (or a new one) answered with the drives off.
  void TorqueOff();

  // The position controller's torque toward (q_target, dq_target) at `s`, N m.
  Eigen::Vector2d PositionTorque(const ArmSample& s, const Eigen::Vector2d& q_target,
                                 const Eigen::Vector2d& dq_target = Eigen::Vector2d::Zero()) const;
  // Moves both joints from rest to `q_target` (each within its joint range less the safe stop's margin) on a
  // minimum-jerk trajectory and holds them there until at rest; stops the session (IdentificationStopped)
  // when they do not come to rest within position_tolerance after max_settle_time.
  void MoveTo(const Eigen::Vector2d& q_target);
  // Brakes both joints until at rest, then holds them there: a rate loop as stiff as the sample period allows
  // (a quarter of the rate removed per sample on the nominal mass matrix), within braking_torque_fraction
  // of the torque limits.
  void Brake();
  // The distance joint `joint` needs to come to rest from `s` under Brake(), rad (nominal inertia, friction
  // neglected, plus the rate filter's lag): a run brakes once this reaches its far end.
  double StoppingDistance(const ArmSample& s, int joint) const;
  // The time a MoveTo from q_from to q_to takes, s (trajectory plus the rest time).
  double MoveDuration(const Eigen::Vector2d& q_from, const Eigen::Vector2d& q_to) const;

  // Names the run under way in a stop's message ("joint 1, +2.3 N m, repeat 2").
  void SetRun(std::string run) { run_ = std::move(run); }
  const ArmSample& last() const { return sample_; }
  double sample_period() const { return robot_.sample_period(); }
  const ArmParams& arm() const { return arm_; }
  double rest_time() const { return params_.rest_time; }

 private:
  [[noreturn]] void Stop(StopReason reason, const std::string& why);
  bool WaitForRest(const Eigen::Vector2d& q_hold, double deadline);

  RobotInterface& robot_;
  ArmParams arm_;
  ArmSessionParams params_;
  SafeStopParams stop_params_;
  SafeStop safe_stop_;
  FilteredDifference joint_rate_;
  ArmSample sample_;
  bool have_sample_ = false;
  bool answered_ = true;
  std::string run_ = "start";
};

}  // namespace scara
