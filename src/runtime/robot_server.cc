#include "scara/runtime/robot_server.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <ostream>

#include "scara/common/error.h"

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
      if (plant_.time() >= p.time - 1e-12 && plant_.time() < p.time + p.duration - 1e-12) push.head<2>() += p.force_W;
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

}  // namespace

RobotServerResult RunRobotServer(const PlantParams& plant_params, const Scenario& scenario,
                                 const RobotServerOptions& options, const std::atomic<bool>& stop) {
  SCARA_THROW_UNLESS(std::isfinite(options.duration) && options.duration > 0,
                     "robot-server: the duration must be > 0 s, got " << options.duration);
  link::RobotSide side(options.link);
  RobotPlant robot(plant_params, scenario);
  UdpSocket socket;
  socket.Bind(options.bind);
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
      while (!started && (n = socket.Receive(buffer, &from)) >= 0) {
        const std::size_t size = std::min<std::size_t>(static_cast<std::size_t>(n), buffer.size());
        t0 = MonotonicNs();
        started = side.OnDatagram({buffer.data(), size}, from, 0, robot.WithinLimits()) == link::Reject::kNone;
      }
    }
    if (!started) return result;  // stopped before any controller came
  }

  auto robot_time_ns = [&](std::int64_t mono) { return mono - t0; };
  int commands = 0;
  for (long k = 0;; ++k) {
    const std::int64_t deadline = t0 + k * period_ns;
    const double t_k = static_cast<double>(k) * T;
    // The sample ends: integrate to its end, check the limits, sample the sensors, send the state.
    robot.MoveTo(t_k, side.pendulum_held(), side.torque());
    if (!robot.WithinLimits() && side.drives_on()) side.LatchLimit();
    const Eigen::Vector2d tau_during = robot.plant().applied_torque();
    link::State state = side.EndSample(k * period_ns);
    const Measurement m = robot.plant().Read();
    state.q = {m.q_encoder[0], m.q_encoder[1]};
    state.tilt_E = {m.tilt_E[0], m.tilt_E[1]};
    if (side.has_peer()) socket.SendTo(link::Encode(state), side.peer());
    const double lateness = static_cast<double>(MonotonicNs() - deadline) * 1e-9;

    RobotServerLogRow row;
    row.t = t_k;
    row.x_true = robot.plant().state();
    row.q_sensor = m.q_encoder;
    row.tilt_sensor = m.tilt_E;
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
    if (!side.pendulum_held()) s.max_tilt = std::max(s.max_tilt, row.x_true.segment<2>(2).cwiseAbs().maxCoeff());
    s.max_abs_torque = std::max(s.max_abs_torque, row.tau_applied.cwiseAbs().maxCoeff());
    if (s.first_stop_time < 0 && side.safe_torque_off()) {
      s.first_stop_time = t_k;
      s.first_stop_cause = ToString(side.stop_cause());
    }
    if (k >= n_samples || stop.load()) break;

    // Until the next deadline: apply each command as it arrives, and the timeout when it expires.
    commands = 0;
    const std::int64_t next = deadline + period_ns;
    for (;;) {
      const std::int64_t timeout = side.TimeoutDeadlineNs();
      const std::int64_t wake =
          timeout == std::numeric_limits<std::int64_t>::max() ? next : std::min(next, t0 + timeout + 1);
      const bool readable = socket.WaitReadable(wake);
      const std::int64_t now = MonotonicNs();
      if (readable) {
        UdpAddress from;
        long n;
        while ((n = socket.Receive(buffer, &from)) >= 0) {
          const std::int64_t arrival = MonotonicNs();
          const double t_arrival = std::min(static_cast<double>(robot_time_ns(arrival)) * 1e-9, t_k + T);
          const bool was_held = side.pendulum_held();
          side.CheckTimeout(robot_time_ns(arrival));
          robot.MoveTo(t_arrival, was_held, side.torque());
          const std::size_t size = std::min<std::size_t>(static_cast<std::size_t>(n), buffer.size());
          if (side.OnDatagram({buffer.data(), size}, from, robot_time_ns(arrival), robot.WithinLimits()) ==
              link::Reject::kNone) {
            ++commands;
            s.last_command_time = static_cast<double>(robot_time_ns(arrival)) * 1e-9;
            if (s.release_time < 0 && !side.pendulum_held()) s.release_time = t_arrival;
          }
        }
      } else if (now < next) {
        // The timeout expired inside the sample: the drives stop at that instant.
        const double t_now = std::min(static_cast<double>(robot_time_ns(now)) * 1e-9, t_k + T);
        robot.MoveTo(t_now, side.pendulum_held(), side.torque());
        side.CheckTimeout(robot_time_ns(now));
      }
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
