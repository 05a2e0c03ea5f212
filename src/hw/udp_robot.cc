#include "scara/hw/udp_robot.h"

#include <array>
#include <cmath>
#include <sstream>

namespace scara {

UdpRobot::UdpRobot(const UdpRobotOptions& options) : options_(options) {
  SCARA_THROW_UNLESS(std::isfinite(options.sample_period) && options.sample_period > 0,
                     "UdpRobot: the sample period must be > 0 s, got " << options.sample_period);
  SCARA_THROW_UNLESS(options.watchdog_samples >= 1,
                     "UdpRobot: watchdog_samples must be >= 1, got " << options.watchdog_samples);
  SCARA_THROW_UNLESS(
      options.timeout_us >= options.sample_period * 1e6 && options.timeout_us <= link::kMaxTimeoutUs,
      "UdpRobot: timeout_us must lie in [one sample period, " << link::kMaxTimeoutUs << "] us, got "
                                                              << options.timeout_us);
}

void UdpRobot::Send(std::uint16_t flags, const Eigen::Vector2d& tau) {
  link::Command c;
  c.flags = flags;
  c.seq = have_state_ ? last_.seq : 0;
  enabled_answer_seq_ = (flags & link::kEnable) != 0 ? c.seq : 0;
  c.timeout_us = options_.timeout_us;
  c.tau = {tau[0], tau[1]};
  if (socket_.SendTo(link::Encode(c), options_.robot))
    ++stats_.commands_sent;
  else
    ++stats_.send_failures;
}

bool UdpRobot::Drain(std::int64_t deadline_ns) {
  std::array<std::uint8_t, 512> buffer{};
  bool fresh = false;
  UdpAddress from;
  std::int64_t arrival = 0;
  long n;
  // A first batch whatever the time (states that came while this process was held up are still states), then
  // until the deadline: a flood of datagrams must not hold the loop past its watchdog.
  constexpr int kBatch = 64;
  for (int i = 0;
       (i < kBatch || MonotonicNs() < deadline_ns) && (n = socket_.Receive(buffer, &from, &arrival)) >= 0;
       ++i) {
    const std::size_t size = std::min<std::size_t>(static_cast<std::size_t>(n), buffer.size());
    link::State s;
    link::Reject r =
        from == options_.robot ? link::DecodeState({buffer.data(), size}, &s) : link::Reject::kForeign;
    if (r == link::Reject::kNone && have_state_ && s.seq <= last_.seq) r = link::Reject::kOldSeq;
    if (r != link::Reject::kNone) {
      stats_.rejects.Count(r);
      continue;
    }
    if (fresh) ++stats_.states_superseded;  // the previous fresh one of this drain is never answered
    if (!fresh) first_fresh_arrival_ns_ = arrival;
    if (have_state_ && s.seq > last_.seq + 1) stats_.states_missed += s.seq - last_.seq - 1;
    if (have_state_ && s.t_ns > last_.t_ns) {
      // The robot's clock against the configured period: a robot at another rate would feed the estimator
      // the wrong sample period.
      const double period =
          static_cast<double>(s.t_ns - last_.t_ns) * 1e-9 / static_cast<double>(s.seq - last_.seq);
      if (std::fabs(period / options_.sample_period - 1.0) > 0.2) {
        ++period_mismatches_;
      } else {
        period_mismatches_ = 0;
      }
    }
    last_ = s;
    have_state_ = true;
    fresh = true;
    last_valid_ns_ = arrival;
  }
  return fresh;
}

void UdpRobot::Connect(bool rearm) {
  const std::int64_t give_up = MonotonicNs() + std::llround(options_.connect_timeout * 1e9);
  const std::int64_t period_ns = std::llround(options_.sample_period * 1e9);
  have_state_ = false;
  std::int64_t next_send = MonotonicNs();
  while (!have_state_) {
    const std::int64_t now = MonotonicNs();
    if (now >= give_up) {
      std::ostringstream what;
      what << "no state from the robot at udp://" << options_.robot.ToString() << " within "
           << options_.connect_timeout
           << " s (no robot-server there, or the robot serves another controller: it takes a new one only "
              "with "
              "its drives off after 1 s of silence)";
      throw RobotLinkLost(what.str());
    }
    if (now >= next_send) {  // enable = 0 once per sample period, whatever else arrives
      Send(rearm ? link::kRearm : 0, Eigen::Vector2d::Zero());
      next_send += period_ns;
    }
    if (socket_.WaitReadable(std::min(give_up, next_send))) Drain(give_up);
  }
  // The state that answered start-up is not a sample of the run: Read() waits for the next.
  RestartCounts();
}

void UdpRobot::RestartCounts() {
  stats_.states_accepted = 0;
  stats_.states_missed = 0;
  stats_.states_superseded = 0;
}

void UdpRobot::DiscardPending() {
  SCARA_THROW_UNLESS(have_state_, "UdpRobot::DiscardPending: not connected (no state yet)");
  // Batches until nothing new is queued, a bounded number of them: the robot sends one state per period.
  for (int i = 0; i < 16 && Drain(MonotonicNs()); ++i) {
  }
  RestartCounts();
}

Measurement UdpRobot::last_measurement() const {
  SCARA_THROW_UNLESS(have_state_, "UdpRobot::last_measurement: not connected (no state yet)");
  return ToMeasurement(last_);
}

Measurement UdpRobot::ToMeasurement(const link::State& s) {
  Measurement m;
  m.t = static_cast<double>(s.t_ns) * 1e-9;
  m.q_encoder = Eigen::Vector2d(s.q[0], s.q[1]);
  m.tilt_E = Eigen::Vector2d(s.tilt_E[0], s.tilt_E[1]);
  return m;
}

Measurement UdpRobot::Read() {
  const std::int64_t period_ns = std::llround(options_.sample_period * 1e9);
  const std::int64_t lost_at = last_valid_ns_ + options_.watchdog_samples * period_ns;
  auto lost = [&] {
    TorqueOff();
    return RobotLinkLost("no valid state from the robot at udp://" + options_.robot.ToString() + " for " +
                         std::to_string(options_.watchdog_samples) + " sample periods (controller watchdog)");
  };
  bool fresh = Drain(lost_at);
  while (!fresh) {
    // Checked on every pass: a flood of invalid datagrams must not keep the watchdog from firing.
    if (MonotonicNs() >= lost_at && !(fresh = Drain(lost_at))) throw lost();
    if (!fresh && socket_.WaitReadable(lost_at)) fresh = Drain(lost_at);
  }
  // By the kernel's arrival stamps: a state that came only after the watchdog's time means the robot was
  // silent that long, even if this process looks only now.
  if (first_fresh_arrival_ns_ > lost_at) throw lost();
  SCARA_THROW_UNLESS(period_mismatches_ < 3,
                     "the robot at udp://" << options_.robot.ToString()
                                           << " runs at another sample period than control.sample_period = "
                                           << options_.sample_period << " s (its states' clock)");
  ++stats_.states_accepted;
  previous_applied_ = enabled_answer_seq_ != 0 && last_.seq == enabled_answer_seq_ + 1 &&
                      last_.last_command_seq == enabled_answer_seq_;
  stats_.last_flags = last_.flags;
  stats_.last_seq = last_.seq;
  tau_applied_ = Eigen::Vector2d(last_.tau_applied[0], last_.tau_applied[1]);
  return ToMeasurement(last_);
}

void UdpRobot::Write(const Eigen::Vector2d& tau_joint) {
  SCARA_THROW_UNLESS(tau_joint.allFinite(), "UdpRobot::Write: the torque is not finite");
  if (socket_.Readable()) ++stats_.answered_late;  // a newer datagram (most likely the next state) is there
  Send(link::kEnable, tau_joint);
}

void UdpRobot::TorqueOff() { Send(0, Eigen::Vector2d::Zero()); }

}  // namespace scara
