#include "scara/runtime/robot_server.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>

#include "scara/common/error.h"
#include "scara/hw/link_faults.h"
#include "scara/model/arm_kinematics.h"
#include "scara/plant/plant.h"

namespace scara {

namespace {

// The plant and what the robot's drives do to it, on the robot clock (s since the first state).
class RobotPlant {
 public:
  RobotPlant(const PlantParams& params, const Scenario& scenario) : plant_(params), scenario_(scenario) {
    plant_.Reset(scenario.initial, 0.0);
  }
  // Integrates up to time t (s) with `tau`; while the pendulum is held, the hand keeps it (and the arm,
  // whose drives are off) at the initial state instead.
  void MoveTo(double t, bool held, const Eigen::Vector2d& tau) {
    if (t <= plant_.time()) return;
    if (held) {
      plant_.Reset(scenario_.initial, t);
      return;
    }
    Eigen::Vector3d push = Eigen::Vector3d::Zero();
    for (const Push& p : scenario_.pushes) {
      if (plant_.time() >= p.time - 1e-12 && plant_.time() < p.time + p.duration - 1e-12)
        push.head<2>() += p.force_W;
    }
    plant_.SetTipForce(push);
    plant_.Advance(tau, t - plant_.time());
  }
  bool WithinLimits() const {
    const ArmParams& arm = plant_.params().model.arm;
    const State<double>& x = plant_.state();
    for (int j = 0; j < 2; ++j) {
      if (x[j] < arm.joint_min[j] || x[j] > arm.joint_max[j]) return false;
      if (std::fabs(x[4 + j]) > arm.velocity_limit[j]) return false;
    }
    return true;
  }
  Plant& plant() { return plant_; }

 private:
  Plant plant_;
  const Scenario& scenario_;
};

// A datagram held back by an injected delay, and a fixed-capacity queue of them (no allocation in the loop).
struct Datagram {
  static constexpr std::size_t kCapacity = 128;  // longer datagrams are invalid anyway; kept cut (size check)
  std::array<std::uint8_t, kCapacity> bytes{};
  std::size_t size = 0;
  UdpAddress address;
  std::int64_t due = 0;  // monotonic ns
  Datagram() = default;
  Datagram(std::span<const std::uint8_t> b, const UdpAddress& a, std::int64_t due_ns)
      : size(std::min(b.size(), kCapacity)), address(a), due(due_ns) {
    std::copy(b.begin(), b.begin() + static_cast<long>(size), bytes.begin());
  }
  std::span<const std::uint8_t> view() const { return {bytes.data(), size}; }
};

class DelayQueue {
 public:
  bool Push(const Datagram& d) {
    if (count_ == slots_.size()) return false;
    slots_[count_++] = d;
    return true;
  }
  std::int64_t Earliest() const {
    std::int64_t e = std::numeric_limits<std::int64_t>::max();
    for (std::size_t i = 0; i < count_; ++i) e = std::min(e, slots_[i].due);
    return e;
  }
  // The earliest datagram due by `now` (removed; valid until the next call), or nullptr.
  const Datagram* PopDue(std::int64_t now) {
    std::size_t best = count_;
    for (std::size_t i = 0; i < count_; ++i) {
      if (slots_[i].due <= now && (best == count_ || slots_[i].due < slots_[best].due)) best = i;
    }
    if (best == count_) return nullptr;
    popped_ = slots_[best];
    slots_[best] = slots_[--count_];
    return &popped_;
  }

 private:
  std::array<Datagram, 512> slots_{};
  std::size_t count_ = 0;
  Datagram popped_;
};

}  // namespace

RobotServerResult RunRobotServer(const PlantParams& plant_params, const Scenario& scenario,
                                 const RobotServerOptions& options, const std::atomic<bool>& stop) {
  SCARA_THROW_UNLESS(std::isfinite(options.duration) && options.duration > 0,
                     "robot-server: the duration must be > 0 s, got " << options.duration);
  link::RobotSide side(options.link);
  RobotPlant robot(plant_params, scenario);
  UdpSocket socket;
  socket.Bind(options.bind);
  std::optional<LinkFaults> faults;
  if (options.faults) faults.emplace(*options.faults, options.link.sample_period);
  auto incoming = std::make_unique<DelayQueue>(), outgoing = std::make_unique<DelayQueue>();
  if (options.on_listening) options.on_listening(socket.LocalAddress());

  const double T = options.link.sample_period;
  const std::int64_t period_ns = std::llround(T * 1e9);
  const long n_samples = static_cast<long>(std::llround(options.duration / T));
  RobotServerResult result;
  RobotServerSummary& s = result.summary;
  s.scenario = scenario.name;
  s.sample_period = T;
  s.friction_law = robot.plant().friction_law().params();
  result.log.reserve(static_cast<std::size_t>(n_samples) + 1);

  std::array<std::uint8_t, 2048> buffer{};
  // Start-up: nothing is sent until a valid command arrives; its arrival is t0, the robot clock's zero.
  std::int64_t t0 = 0;
  {
    const std::int64_t give_up = MonotonicNs() + std::llround(options.wait_for_controller * 1e9);
    bool started = false;
    while (!started && !stop.load()) {
      const std::int64_t now = MonotonicNs();
      SCARA_THROW_UNLESS(now < give_up, "robot-server: no valid command arrived on udp://"
                                            << socket.LocalAddress().ToString() << " within "
                                            << options.wait_for_controller << " s");
      if (!socket.WaitReadable(std::min(give_up, now + 100'000'000))) continue;
      UdpAddress from;
      long n;
      std::int64_t arrival = 0;
      while (!started && MonotonicNs() < give_up && (n = socket.Receive(buffer, &from, &arrival)) >= 0) {
        const std::size_t size = std::min<std::size_t>(static_cast<std::size_t>(n), buffer.size());
        t0 = arrival;
        started =
            side.OnDatagram({buffer.data(), size}, from, 0, robot.WithinLimits()) == link::Reject::kNone;
      }
    }
    if (!started) return result;  // stopped before any controller came
  }

  auto robot_time_ns = [&](std::int64_t mono) { return mono - t0; };
  // Integrates the plant up to monotonic time `mono` (at most the sample's end `t_end`, s): with the torque
  // held so far, and zero from the instant the last command's timeout expired, if it did before.
  auto advance_to = [&](std::int64_t mono, double t_end) {
    const std::int64_t timeout = side.TimeoutDeadlineNs();
    if (timeout != std::numeric_limits<std::int64_t>::max() && timeout < robot_time_ns(mono)) {
      robot.MoveTo(std::min(static_cast<double>(timeout) * 1e-9, t_end), side.pendulum_held(), side.torque());
      side.CheckTimeout(timeout + 1);
    }
    robot.MoveTo(std::min(static_cast<double>(robot_time_ns(mono)) * 1e-9, t_end), side.pendulum_held(),
                 side.torque());
  };
  int commands = 0;
  // A command reaches the robot's rules at monotonic time `arrival`. The plant is integrated up to the
  // arrival only when the command is accepted (a rejected datagram changes nothing, and costs no
  // integration).
  auto apply = [&](std::span<const std::uint8_t> bytes, const UdpAddress& from, std::int64_t arrival,
                   double t_end) {
    const std::int64_t timeout = side.TimeoutDeadlineNs();
    if (timeout != std::numeric_limits<std::int64_t>::max() && timeout < robot_time_ns(arrival)) {
      advance_to(arrival, t_end);  // the drives stopped at the timeout, before this datagram came
    }
    const Eigen::Vector2d tau_before = side.torque();
    const bool held_before = side.pendulum_held();
    const double t_arrival = std::min(static_cast<double>(robot_time_ns(arrival)) * 1e-9, t_end);
    // The re-arm's limit check on the plant as of its last integration (at most a sample old).
    const bool within_limits = robot.WithinLimits();
    if (side.OnDatagram(bytes, from, robot_time_ns(arrival), within_limits) != link::Reject::kNone) return;
    robot.MoveTo(t_arrival, held_before, tau_before);
    ++commands;
    s.last_command_time = static_cast<double>(robot_time_ns(arrival)) * 1e-9;
    s.max_abs_torque = std::max(s.max_abs_torque, side.torque().cwiseAbs().maxCoeff());
    if (s.release_time < 0 && !side.pendulum_held()) s.release_time = t_arrival;
  };
  // Takes what is in the socket (at most kBatch datagrams, so that a flood cannot hold up the clock), each
  // stamped with its arrival by the kernel, into the incoming queue, with the injected link faults: a
  // stand-in that was itself held up still applies each command at the instant it came.
  constexpr int kBatch = 256;
  auto read_socket = [&] {
    UdpAddress from;
    std::int64_t arrival = 0;
    long n;
    for (int i = 0; i < kBatch && (n = socket.Receive(buffer, &from, &arrival)) >= 0; ++i) {
      const std::size_t size = std::min<std::size_t>(static_cast<std::size_t>(n), buffer.size());
      if (!faults) {
        s.fault_queue_overflows += !incoming->Push(Datagram({buffer.data(), size}, from, arrival));
        continue;
      }
      const LinkFaults::Fate fate = faults->Decide(LinkFaults::Direction::kToRobot,
                                                   static_cast<double>(robot_time_ns(arrival)) * 1e-9, size);
      for (int c = 0; !fate.lost && c < fate.copies; ++c) {
        Datagram d({buffer.data(), size}, from, arrival + std::llround(fate.delay * 1e9));
        if (fate.corrupt) d.bytes[std::min(fate.corrupt_at, d.size - 1)] ^= fate.corrupt_mask;
        s.fault_queue_overflows += !incoming->Push(d);
      }
    }
  };
  // Applies, in order of arrival, the queued commands that arrived by `until` (monotonic ns).
  auto process_due = [&](std::int64_t until, double t_end) {
    for (const Datagram* d; (d = incoming->PopDue(until)) != nullptr;)
      apply(d->view(), d->address, d->due, t_end);
  };
  for (long k = 0;; ++k) {
    const std::int64_t deadline = t0 + k * period_ns;
    const double t_k = static_cast<double>(k) * T;
    // The sample ends: the commands that arrived before its end, then integrate to its end, check the limits,
    // sample the sensors, send the state.
    read_socket();
    process_due(deadline, t_k);
    advance_to(deadline, t_k);
    if (!robot.WithinLimits() && side.drives_on()) side.LatchLimit();
    const Eigen::Vector2d tau_during = robot.plant().applied_torque();
    link::State state = side.EndSample(k * period_ns);
    const Measurement m = robot.plant().Read();
    state.q = {m.q_encoder[0], m.q_encoder[1]};
    state.tilt_E = {m.tilt_E[0], m.tilt_E[1]};
    if (faults) faults->ApplySensors(t_k, state.q, state.tilt_E);
    // A state more than a sample period late is not sent: the next one is due already, and a burst of
    // back-to-back states would only make the controller's answers stale. Its seq is used up, as for a state
    // lost on the way.
    const bool overdue = MonotonicNs() >= deadline + period_ns;
    s.overdue_states += overdue;
    if (side.has_peer() && !overdue) {
      const auto bytes = link::Encode(state);
      if (!faults) {
        socket.SendTo(bytes, side.peer());
      } else {
        const LinkFaults::Fate fate = faults->Decide(LinkFaults::Direction::kToController, t_k, bytes.size());
        for (int c = 0; !fate.lost && c < fate.copies; ++c) {
          Datagram d(bytes, side.peer(), MonotonicNs() + std::llround(fate.delay * 1e9));
          if (fate.corrupt) d.bytes[fate.corrupt_at] ^= fate.corrupt_mask;
          if (fate.delay > 0) {
            s.fault_queue_overflows += !outgoing->Push(d);
          } else {
            socket.SendTo(d.view(), d.address);
          }
        }
      }
    }
    const double lateness = static_cast<double>(MonotonicNs() - deadline) * 1e-9;

    RobotServerLogRow row;
    row.t = t_k;
    row.x_true = robot.plant().state();
    row.q_sensor = Eigen::Vector2d(state.q[0], state.q[1]);
    row.tilt_sensor = Eigen::Vector2d(state.tilt_E[0], state.tilt_E[1]);
    row.tau_applied = k == 0 ? Eigen::Vector2d::Zero() : tau_during;
    row.flags = state.flags;
    row.seq = state.seq;
    row.last_command_seq = state.last_command_seq;
    row.commands = commands;
    row.lateness = lateness;
    result.log.push_back(row);
    ++s.samples;
    s.late_samples += lateness > 0.5 * T;
    s.max_lateness = std::max(s.max_lateness, lateness);
    if (!side.pendulum_held()) {
      s.max_tilt = std::max(s.max_tilt, row.x_true.segment<2>(2).cwiseAbs().maxCoeff());
      double violation = 0;
      InWorkspace(options.workspace,
                  ForwardKinematics<double>(plant_params.model.arm, Vec2<double>(row.x_true.head<2>())), &violation);
      s.max_workspace_violation = std::max(s.max_workspace_violation, violation);
    }
    s.max_abs_torque = std::max(s.max_abs_torque, row.tau_applied.cwiseAbs().maxCoeff());
    if (s.first_stop_time < 0 && side.safe_torque_off()) {
      s.first_stop_time = t_k;
      s.first_stop_cause = ToString(side.stop_cause());
    }
    if (k >= n_samples || stop.load()) break;

    // Until the next deadline: apply each command as it arrives (or, delayed by a fault, when it is due),
    // send the delayed states when they are due, and stop the drives when the last command's timeout expires.
    commands = 0;
    const std::int64_t next = deadline + period_ns;
    const double t_end = t_k + T;
    for (;;) {
      const std::int64_t timeout = side.TimeoutDeadlineNs();
      std::int64_t wake =
          timeout == std::numeric_limits<std::int64_t>::max() ? next : std::min(next, t0 + timeout + 1);
      wake = std::min({wake, incoming->Earliest(), outgoing->Earliest()});
      const bool readable = socket.WaitReadable(wake);
      const std::int64_t now = MonotonicNs();
      for (const Datagram* d; (d = outgoing->PopDue(now)) != nullptr;) socket.SendTo(d->view(), d->address);
      if (readable) read_socket();
      process_due(std::min(now, next - 1), t_end);  // what came after `next` belongs to the next sample
      // Woken by the clock, not by a datagram: a timeout inside the sample stops the drives at its instant.
      if (!readable) advance_to(std::min(now, next - 1), t_end);
      if (MonotonicNs() >= next) break;
    }
  }
  s.commands_accepted = side.accepted();
  s.rejects = side.rejects();
  s.timeout_trips = side.trips(link::StopCause::kTimeout);
  s.missed_sample_trips = side.trips(link::StopCause::kMissedSamples);
  s.limit_trips = side.trips(link::StopCause::kLimit);
  s.peer_changes = side.peer_changes();
  s.rearms = side.rearms();
  s.rearms_refused = side.rearms_refused();
  s.fell = robot.plant().halted();
  if (faults) {
    s.faults_to_robot = faults->counts(LinkFaults::Direction::kToRobot);
    s.faults_to_controller = faults->counts(LinkFaults::Direction::kToController);
    s.faulted_sensor_samples = faults->faulted_sensor_samples();
  }
  s.events = robot.plant().events();
  return result;
}

void WriteRobotServerLogCsv(const std::vector<RobotServerLogRow>& log, std::ostream& out) {
  out << "t,q1,q2,dq1,dq2,alpha,beta,dalpha,dbeta,q1_sensor,q2_sensor,alpha_E_sensor,beta_E_sensor,tau1,tau2,"
         "flags,seq,last_command_seq,commands,lateness\n";
  out << std::setprecision(10);
  const int order[8] = {0, 1, 4, 5, 2, 3, 6, 7};
  for (const RobotServerLogRow& r : log) {
    out << r.t;
    for (int i : order) out << "," << r.x_true[i];
    out << "," << r.q_sensor[0] << "," << r.q_sensor[1] << "," << r.tilt_sensor[0] << "," << r.tilt_sensor[1]
        << "," << r.tau_applied[0] << "," << r.tau_applied[1] << "," << r.flags << "," << r.seq << ","
        << r.last_command_seq << "," << r.commands << "," << r.lateness << "\n";
  }
}

}  // namespace scara
