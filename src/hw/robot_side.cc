#include "scara/hw/robot_side.h"

#include <cmath>
#include <limits>

#include "scara/common/error.h"

namespace scara::link {

RobotSide::RobotSide(const RobotSideConfig& config)
    : config_(config) {
  SCARA_THROW_UNLESS(std::isfinite(config.sample_period) && config.sample_period > 0,
                     "RobotSide: the sample period must be > 0 s, got " << config.sample_period);
  SCARA_THROW_UNLESS(config.max_missed_samples >= 1,
                     "RobotSide: max_missed_samples must be >= 1, got " << config.max_missed_samples);
  SCARA_THROW_UNLESS((config.torque_limit.array() > 0).all(), "RobotSide: the torque limits must be > 0");
}

Reject RobotSide::OnDatagram(std::span<const std::uint8_t> datagram, const UdpAddress& from,
                             std::int64_t now_ns, bool joints_within_limits) {
  Command c;
  Reject r = DecodeCommand(datagram, &c);
  if (r == Reject::kNone && has_peer_ && !(from == peer_)) {
    // Another source may take over only from a robot whose drives are off, after the peer fell silent.
    const bool drives_off = !enabled_ || stop_ != StopCause::kNone;
    const bool peer_silent = now_ns - last_valid_ns_ > std::llround(config_.peer_release * 1e9);
    if (!(drives_off && peer_silent)) r = Reject::kForeign;
  }
  if (r == Reject::kNone) {
    const std::uint32_t min_timeout_us =
        static_cast<std::uint32_t>(std::ceil(config_.sample_period * 1e6 - 1e-6));
    r = CheckCommandValues(c, min_timeout_us);
  }
  const bool enable = (c.flags & kEnable) != 0;
  if (r == Reject::kNone && enable) {
    if (c.seq <= last_enable_seq_) {
      r = Reject::kOldSeq;
    } else if (c.seq > sent_seq_ || sent_seq_ - c.seq > 2) {
      r = Reject::kStale;  // answers a state more than 2 samples old, or one not sent yet
    }
  }
  if (r != Reject::kNone) {
    rejects_.Count(r);
    return r;
  }
  if (!has_peer_ || !(from == peer_)) {
    peer_changes_ += has_peer_;
    has_peer_ = true;
    peer_ = from;
  }
  ++accepted_;
  last_valid_ns_ = now_ns;
  timeout_us_ = c.timeout_us;
  applied_seq_ = c.seq;
  command_this_sample_ = true;
  missed_ = 0;
  if ((c.flags & kRearm) != 0 && stop_ != StopCause::kNone) {
    if (joints_within_limits) {
      stop_ = StopCause::kNone;
      limit_hit_ = false;
      ++rearms_;
    } else {
      ++rearms_refused_;
    }
  }
  enabled_ = enable;
  if (enable) {
    last_enable_seq_ = c.seq;
    held_ = false;
    tau_ = Eigen::Vector2d(c.tau[0], c.tau[1]).cwiseMax(-config_.torque_limit).cwiseMin(config_.torque_limit);
  } else {
    tau_.setZero();
  }
  return Reject::kNone;
}

std::int64_t RobotSide::TimeoutDeadlineNs() const {
  if (!drives_on()) return std::numeric_limits<std::int64_t>::max();
  return last_valid_ns_ + static_cast<std::int64_t>(timeout_us_) * 1000;
}

void RobotSide::CheckTimeout(std::int64_t now_ns) {
  if (drives_on() && now_ns > TimeoutDeadlineNs()) Latch(StopCause::kTimeout);
}

State RobotSide::EndSample(std::int64_t now_ns) {
  CheckTimeout(now_ns);
  if (has_peer_ && !command_this_sample_ && drives_on() && ++missed_ >= config_.max_missed_samples) {
    Latch(StopCause::kMissedSamples);
  }
  command_this_sample_ = false;
  State s;
  s.flags = static_cast<std::uint16_t>((drives_on() ? kTorqueEnabled : 0) |
                                       (safe_torque_off() ? kSafeTorqueOff : 0) |
                                       (held_ ? kPendulumHeld : 0) | (limit_hit_ ? kLimitHit : 0));
  s.seq = ++sent_seq_;
  s.last_command_seq = applied_seq_;
  s.t_ns = static_cast<std::uint64_t>(now_ns);
  const Eigen::Vector2d tau = torque();
  s.tau_applied = {tau[0], tau[1]};
  return s;
}

void RobotSide::LatchLimit() {
  limit_hit_ = true;
  Latch(StopCause::kLimit);
}

void RobotSide::Latch(StopCause cause) {
  if (stop_ != StopCause::kNone) return;
  stop_ = cause;
  ++trips_[static_cast<int>(cause)];
  missed_ = 0;
}

}  // namespace scara::link
