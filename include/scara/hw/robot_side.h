// The robot's side of the robot link (docs/robot-protocol.md "What the robot does with a command"): which
// datagrams it accepts, its peer, its watchdogs and its safe torque off, as a state machine on the robot's
// clock. It owns no socket and no plant: the robot stand-in (runtime/robot_server.h) feeds it the datagrams
// with their arrival times and asks it, at every sample, what to apply and which flags to send; a drive PC
// can reuse it the same way. Time is the caller's monotonic clock in ns.
#pragma once

#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "scara/hw/robot_link.h"
#include "scara/hw/udp_socket.h"

namespace scara::link {

// Why the robot latched safe torque off.
enum class StopCause { kNone, kTimeout, kMissedSamples, kLimit };

struct RobotSideConfig {
  double sample_period = 0.002;  // s
  int max_missed_samples = 20;   // consecutive samples without a valid command while the drives are on
  double peer_release = 1.0;     // s of silence after which a new peer may take over (drives off)
  Eigen::Vector2d torque_limit = Eigen::Vector2d::Zero();  // N m, joint side: commands are clamped to it
};

class RobotSide {
 public:
  explicit RobotSide(const RobotSideConfig& config);

  // A datagram from `from` arrived at now_ns. Runs the checks in the specification's order and returns the
  // first rule it breaks (counted in rejects()), or kNone when the command was applied: torque() and flags()
  // then reflect it. `joints_within_limits` gates re-arm.
  Reject OnDatagram(std::span<const std::uint8_t> datagram, const UdpAddress& from, std::int64_t now_ns,
                    bool joints_within_limits);

  // The watchdogs' earliest deadline while the drives are on (last valid command + its timeout_us), or
  // INT64_MAX: the caller wakes up then and calls CheckTimeout.
  std::int64_t TimeoutDeadlineNs() const;
  // Latches safe torque off when the drives are on and the last command's timeout has passed.
  void CheckTimeout(std::int64_t now_ns);

  // A sample ends at now_ns: counts it as missed when no valid command arrived during it (latching safe
  // torque off after max_missed_samples of them), checks the timeout, and returns the State header to send
  // (flags, seq, last_command_seq, t_ns; the caller fills in the measurements and tau_applied = torque()).
  State EndSample(std::int64_t now_ns);

  // A joint or velocity limit was hit: safe torque off with the limit flag.
  void LatchLimit();

  // The torque the drives apply now, N m (0 unless enabled and not stopped).
  Eigen::Vector2d torque() const { return drives_on() ? tau_ : Eigen::Vector2d::Zero(); }
  bool drives_on() const { return enabled_ && stop_ == StopCause::kNone; }
  bool safe_torque_off() const { return stop_ != StopCause::kNone; }
  StopCause stop_cause() const { return stop_; }
  // The pendulum is held until the first command with enable = 1.
  bool pendulum_held() const { return held_; }
  bool has_peer() const { return has_peer_; }
  const UdpAddress& peer() const { return peer_; }

  const RejectCounts& rejects() const { return rejects_; }
  long accepted() const { return accepted_; }
  long peer_changes() const { return peer_changes_; }
  long rearms() const { return rearms_; }
  long rearms_refused() const { return rearms_refused_; }  // re-arm while a joint was past its limit
  // Safe-torque-off trips by cause (a trip counts once, when it latches).
  long trips(StopCause cause) const { return trips_[static_cast<int>(cause)]; }

 private:
  void Latch(StopCause cause);

  RobotSideConfig config_;
  bool has_peer_ = false;
  UdpAddress peer_;
  std::int64_t last_valid_ns_ = 0;     // arrival of the last valid command from the peer
  std::uint32_t timeout_us_ = 0;       // of the last valid command
  std::uint32_t last_enable_seq_ = 0;  // seq of the last applied command with enable = 1
  std::uint32_t applied_seq_ = 0;      // seq of the last applied command (any)
  std::uint32_t sent_seq_ = 0;         // seq of the last state sent
  bool enabled_ = false;
  bool held_ = true;
  bool limit_hit_ = false;
  bool command_this_sample_ = false;
  int missed_ = 0;
  StopCause stop_ = StopCause::kNone;
  Eigen::Vector2d tau_ = Eigen::Vector2d::Zero();
  RejectCounts rejects_;
  long accepted_ = 0, peer_changes_ = 0, rearms_ = 0, rearms_refused_ = 0;
  long trips_[4] = {0, 0, 0, 0};
};

}  // namespace scara::link

namespace scara {
template <>
struct EnumNames<link::StopCause> {
  static constexpr std::array<std::pair<link::StopCause, const char*>, 4> kNames{
      {{link::StopCause::kNone, "none"},
       {link::StopCause::kTimeout, "timeout"},
       {link::StopCause::kMissedSamples, "missed_samples"},
       {link::StopCause::kLimit, "limit"}}};
};
}  // namespace scara
