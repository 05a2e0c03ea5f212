// The boundary between the controller and the robot, as on the real machine: read() one measurement sample,
// write() joint torques. Controllers only ever see this interface; the simulated plant is one
// implementation, and an out-of-process robot (the real drives over a field bus, a hardware-in-the-loop plant
// process over a network link) is just another.
//
// One sample: Read() returns the measurement at the current sample time; Write() hands over the joint
// torques computed from it and ends the sample. The implementation then moves on to the next sample time (the
// simulated robot integrates its plant over one sample period; a real one waits for the next clock tick).
#pragma once

#include <Eigen/Core>

#include "scara/hw/measurement.h"

namespace scara {

class RobotInterface {
 public:
  virtual ~RobotInterface() = default;
  // The measurement at the current sample time.
  virtual Measurement Read() = 0;
  // Joint torques for this sample (N m, joint side); ends the sample.
  virtual void Write(const Eigen::Vector2d& tau_joint) = 0;
  // Ends the sample with the drives asked off instead of a torque (a robot over a link: enable = 0); for a
  // robot without drives to switch, zero torque.
  virtual void TorqueOff() { Write(Eigen::Vector2d::Zero()); }
  // The sample period, s.
  virtual double sample_period() const = 0;
  // True when the last sample read reported the drives held off by the robot's own safety (a latched safe
  // torque off: its watchdog or a limit), so that torques written are not applied; false for a robot without
  // such a latch.
  virtual bool safe_torque_off() const { return false; }
  // True when the robot reports that the command written for the previous sample acted during that sample
  // (the state read last names it as the last command applied, and follows the previous state directly);
  // false when that command arrived late or was lost, or a state in between was lost. A record that assumes
  // each torque acted over its own sample must leave such samples out. True for a robot that does not report
  // it (the simulated robot applies every command at once).
  virtual bool previous_command_applied() const { return true; }
};

}  // namespace scara
