// The robot behind the robot link (docs/robot-protocol.md), as a RobotInterface: the controller's side of
// the link. The robot is the clock: Read() waits for the next state the robot sends, Write() answers it with
// one command carrying that state's seq. Nothing here allocates after Connect(); every wait has a deadline.
//
// The controller's watchdog: when no valid state has arrived for `watchdog_samples` sample periods, Read()
// sends torque-off commands and throws RobotLinkLost, so that the run ends with the drives asked off.
#pragma once

#include <cstdint>

#include "scara/common/error.h"
#include "scara/hw/robot_interface.h"
#include "scara/hw/robot_link.h"
#include "scara/hw/udp_socket.h"

namespace scara {

// The link to the robot failed: no valid state within the watchdog (or, at start-up, the connect timeout).
class RobotLinkLost : public Error {
 public:
  using Error::Error;
};

struct UdpRobotOptions {
  UdpAddress robot = ParseUdpAddress("127.0.0.1:7700", "robot");
  double sample_period = 0.002;       // s, the robot's: Read() throws scara::Error when 3 consecutive states'
                                      // clock says otherwise (by more than 20 %)
  int watchdog_samples = 10;          // no valid state for this many sample periods: the link is lost
  std::uint32_t timeout_us = 20'000;  // each command's timeout_us: the robot stops if the next is this late
  double connect_timeout = 5;         // s: Connect() gives up without a state by then
};

// The controller side's account of the link.
struct LinkStatistics {
  long states_accepted = 0;
  long states_missed = 0;      // seq gaps: states the robot sent that never arrived in time to be read
  long states_superseded = 0;  // arrived, but a newer one was already there when Read() looked
  long answered_late = 0;      // the next state had already arrived when the answer was sent
  long commands_sent = 0;
  long send_failures = 0;        // the kernel refused a command (counted as lost)
  link::RejectCounts rejects;    // states rejected, by cause
  std::uint16_t last_flags = 0;  // of the last accepted state
  std::uint32_t last_seq = 0;
};

class UdpRobot final : public RobotInterface {
 public:
  explicit UdpRobot(const UdpRobotOptions& options);

  // Sends enable = 0 commands (seq 0) every sample period until the first state arrives; RobotLinkLost when
  // none does within options.connect_timeout. `rearm` asks the robot to clear a latched safe torque off.
  void Connect(bool rearm = false);
  // Reads the states queued since the last one taken, answers none of them, and starts the run's counts
  // afresh (as Connect does): after start-up work of the controller's with the drives off, so that the run's
  // first Read() waits for a new state and those states count neither as missed nor as superseded.
  void DiscardPending();
  // The last state received, as a measurement (after Connect: the one that answered start-up). Throws before
  // Connect.
  Measurement last_measurement() const;

  // The next state newer than the last one read (waits for it; the newest if several are queued).
  Measurement Read() override;
  // Answers the state read last: enable = 1 with these torques.
  void Write(const Eigen::Vector2d& tau_joint) override;
  // Answers the state read last with enable = 0: zero torque, drives off.
  void TorqueOff() override;
  double sample_period() const override { return options_.sample_period; }
  bool safe_torque_off() const override { return (stats_.last_flags & link::kSafeTorqueOff) != 0; }
  bool previous_command_applied() const override { return previous_applied_; }

  // The flags of the last state read (link::kSafeTorqueOff, ...).
  std::uint16_t state_flags() const { return stats_.last_flags; }
  // The torques the robot reports it applied in the last state read, N m.
  Eigen::Vector2d tau_applied() const { return tau_applied_; }
  // Monotonic ns when the last state read arrived (the kernel's stamp).
  std::int64_t receive_time_ns() const { return last_valid_ns_; }
  const LinkStatistics& statistics() const { return stats_; }
  const UdpAddress& robot_address() const { return options_.robot; }

 private:
  // Reads the pending datagrams until none is left or deadline_ns; true when a new valid state was taken.
  bool Drain(std::int64_t deadline_ns);
  void RestartCounts();
  static Measurement ToMeasurement(const link::State& s);
  void Send(std::uint16_t flags, const Eigen::Vector2d& tau);

  UdpRobotOptions options_;
  UdpSocket socket_;
  link::State last_{};
  bool have_state_ = false;
  std::int64_t last_valid_ns_ = 0;  // kernel arrival of the last valid state (monotonic ns)
  Eigen::Vector2d tau_applied_ = Eigen::Vector2d::Zero();
  LinkStatistics stats_;
  int period_mismatches_ = 0;  // consecutive states whose clock disagreed with the sample period
  std::int64_t first_fresh_arrival_ns_ = 0;  // arrival of the first new valid state of the last Drain
  std::uint32_t enabled_answer_seq_ = 0;  // the state seq the last enable command answered (0: none)
  bool previous_applied_ = false;
};

}  // namespace scara
