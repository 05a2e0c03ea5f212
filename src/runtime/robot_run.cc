#include "scara/runtime/robot_run.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <ostream>

#include "scara/common/ring_window.h"
#include "scara/common/statistics.h"
#include "scara/estimation/estimator.h"
#include "scara/model/arm_kinematics.h"

namespace scara {

int ExitCode(StopReason reason) {
  switch (reason) {
    case StopReason::kNone:
    case StopReason::kDuration:
    case StopReason::kInterrupted:
      return 0;
    case StopReason::kLinkLost:
      return 3;
    case StopReason::kControllerFault:
      return 5;
    default:
      return 4;
  }
}

namespace {

// The time from a state to its command taking effect at the robot, which applies a command when it arrives:
// the mean over the last 256 answers of the time from when their state was due to the answer (the
// state's lateness and the answer's latency), each at most a sample period (a stall does not move it far),
// in steps of kStep so that it changes rarely (a change costs the synchronous NMPC its prepared start once).
// Fixed storage: nothing is allocated in the loop.
class CommandDelayEstimate {
 public:
  explicit CommandDelayEstimate(double sample_period) : T_(sample_period) {}
  void Add(double since_due_s) {
    const double v = std::clamp(since_due_s, 0.0, T_);
    sum_ += v - window_.Add(v);
  }
  double Delay() const {
    if (window_.empty()) return 0.0;
    return std::min(T_, std::round(std::max(0.0, sum_) / window_.size() / kStep) * kStep);
  }

 private:
  static constexpr double kStep = 1e-4;  // s
  double T_;
  RingWindow<double, 256> window_;
  double sum_ = 0;
};

// How late a state arrived against the robot's sample schedule: its arrival (the kernel's stamp, on the
// controller's clock) less its robot time, against the smallest such difference of the last 256 states,
// which is the transport of a state sent on time (a window, so that a drift between the two clocks is
// followed). A state the robot sent late, or the network held up, has that much less of its period left
// before the next state is due. Fixed storage: nothing is allocated in the loop.
class StateLateness {
 public:
  double Add(std::int64_t arrival_ns, double t_robot_s) {
    const std::int64_t d = arrival_ns - std::llround(t_robot_s * 1e9);
    window_.Add(d);
    return static_cast<double>(d - *std::min_element(window_.begin(), window_.end())) * 1e-9;
  }

 private:
  RingWindow<std::int64_t, 256> window_;
};

}  // namespace

RobotRunResult RunOnRobot(const RobotFile& robot, UdpRobot& robot_link, Controller& controller,
                          const FrictionCompensation& friction_compensation, const RobotRunOptions& options,
                          const RealTimeSetup& realtime) {
  SCARA_THROW_UNLESS(std::isfinite(options.duration) && options.duration > 0,
                     "RunOnRobot: the duration must be > 0 s, got " << options.duration);
  const ControlParams& c = robot.control;
  const double T = c.sample_period;
  SCARA_THROW_UNLESS(std::fabs(robot_link.sample_period() - T) < 1e-12,
                     "RunOnRobot: the link's sample period "
                         << robot_link.sample_period() << " s is not control.sample_period " << T << " s");
  Estimator estimator(c.estimation, robot.model, T);
  Supervisor supervisor(robot.model.arm);
  SafeStop safe_stop(c.safe_stop, robot.model.arm, robot.workspace, c.sample_period);
  // The controller's set-up (an NMPC's priming solve) before start-up: from start-up on the robot streams
  // states, and every one that comes before the controller's first answer goes unanswered.
  controller.Reset();
  robot_link.Connect(options.rearm);
  // The state that answered start-up: the drives are off, and the arm does not move until the first command
  // enables them, so the first sample's state is this one. The set point comes from it (or the options), and
  // the controller may compute for it without a deadline; the states that arrived meanwhile are dropped, not
  // counted.
  Setpoint setpoint;
  {
    Estimator at_start(c.estimation, robot.model, T);
    const StateEstimate start = at_start.Update(robot_link.last_measurement(), Eigen::Vector2d::Zero());
    setpoint.p_pivot_W = options.setpoint_W ? *options.setpoint_W : start.p_pivot_W;
    controller.Start(start, setpoint);
    robot_link.DiscardPending();
  }

  RobotRunResult result;
  RobotRunSummary& s = result.summary;
  s.controller = controller.Name();
  s.robot = "udp://" + robot_link.robot_address().ToString();
  s.sample_period = T;
  s.criterion = options.criterion;
  s.realtime = realtime;
  const std::size_t capacity =
      static_cast<std::size_t>(std::ceil((options.duration + c.safe_stop.max_braking_time + 1.0) / T)) + 16;
  result.log.reserve(capacity);
  std::vector<double> latencies;
  latencies.reserve(capacity);

  Eigen::Vector2d last_pivot_acceleration = Eigen::Vector2d::Zero();
  CommandDelayEstimate command_delay(T);
  StateLateness lateness;
  controller.SetCommandDelay(0.0);
  double last_delay = 0.0;
  double t_first = 0;
  bool first = true;
  std::uint32_t last_seq = 0;
  long late_run = 0;
  for (;;) {
    // Whatever throws inside a sample (the controller, the estimator, a robot at another rate) ends the run
    // with the drives asked off: never with the last torque left on.
    try {
      const Measurement m = robot_link.Read();
      const std::int64_t received = robot_link.receive_time_ns();
      const LinkStatistics& link = robot_link.statistics();
      if (first) t_first = m.t;
      const StateEstimate estimate = estimator.Update(m, last_pivot_acceleration);
      if (first) {
        first = false;
      } else if (link.last_seq > last_seq + 1) {
        late_run += static_cast<long>(link.last_seq - last_seq - 1);
      }
      last_seq = link.last_seq;

      RobotLogRow row;
      row.t = m.t;
      row.lateness = lateness.Add(received, m.t);
      row.seq = link.last_seq;
      row.flags = link.last_flags;
      row.measurement = m;
      row.x_estimate = estimate.AsState();
      row.p_pivot_W = estimate.p_pivot_W;
      row.pivot_error = (estimate.p_pivot_W - setpoint.p_pivot_W).norm();
      row.tau_applied = robot_link.tau_applied();

      // What ends control: the robot's own stop, a trigger, the duration, an interrupt.
      if ((link.last_flags & link::kSafeTorqueOff) != 0 && !safe_stop.braking()) {
        s.stop_reason = StopReason::kRobotStopped;
        s.stop_time = m.t;
        s.message = (link.last_flags & link::kLimitHit) != 0
                        ? "the robot latched safe torque off: a joint or velocity limit"
                        : "the robot latched safe torque off (its watchdog: commands missing or late)";
        if (result.log.empty()) s.message += ", before this run began: run with --rearm to clear it";
        robot_link.TorqueOff();
        row.phase = RunPhase::kOff;
        result.log.push_back(row);
        break;
      }
      if (!safe_stop.braking()) {
        StopReason why = safe_stop.Check(m, estimate);
        if (why == StopReason::kNone && m.t - t_first >= options.duration - 0.5 * T)
          why = StopReason::kDuration;
        if (why == StopReason::kNone && options.interrupt != nullptr && options.interrupt->load())
          why = StopReason::kInterrupted;
        if (why != StopReason::kNone) {
          safe_stop.Begin(why, m.t);
          s.stop_reason = why;
          s.stop_time = m.t;
          s.final_pivot_error = row.pivot_error;
        }
      }
      Eigen::Vector2d tau = Eigen::Vector2d::Zero();
      if (safe_stop.braking()) {
        if (safe_stop.Done(estimate)) {
          robot_link.TorqueOff();
          row.phase = RunPhase::kOff;
          result.log.push_back(row);
          break;
        }
        row.phase = RunPhase::kBraking;
        tau = supervisor.Limit(safe_stop.BrakingTorque(estimate));
        ++s.braking_samples;
      } else {
        // The answer's deadline runs from when the state was due: a state that arrived late, or waited for
        // the loop, leaves the controller's solve that much less, so that the answer still goes out before
        // the next state is due.
        const double waited_s = static_cast<double>(MonotonicNs() - received) * 1e-9;
        controller.SetComputeBudget(std::max(0.0, c.realtime.mpc_max_solve_time - waited_s - row.lateness));
        const double delay = command_delay.Delay();
        if (delay != last_delay) controller.SetCommandDelay(delay);
        last_delay = delay;
        const ControlStep step = ComputeControlStep(controller, estimate, setpoint, friction_compensation,
                                                    supervisor, c.friction_lookahead);
        const ControlOutput& out = step.out;
        tau = step.tau;
        if (!tau.allFinite()) {  // a controller fault: brake instead, from this sample on
          safe_stop.Begin(StopReason::kControllerFault, m.t);
          s.stop_reason = StopReason::kControllerFault;
          s.stop_time = m.t;
          s.message = "the controller's torque was not finite: safe stop";
          tau = supervisor.Limit(safe_stop.BrakingTorque(estimate));
          row.phase = RunPhase::kBraking;
        }
        last_pivot_acceleration = out.pivot_acceleration_W;
        row.pivot_acceleration_W = out.pivot_acceleration_W;
        row.tau_rigid_body = out.tau_rigid_body;
        row.law = out.law;
        ++s.law_samples[static_cast<std::size_t>(out.law)];
        s.max_tilt = std::max(s.max_tilt, estimate.theta_W.cwiseAbs().maxCoeff());
      }
      const long late_before = link.answered_late;
      robot_link.Write(tau);
      row.latency = static_cast<double>(MonotonicNs() - received) * 1e-9;
      if (row.phase == RunPhase::kControl) command_delay.Add(row.lateness + row.latency);
      s.cycle.answered_over_period += row.latency > T;
      // The preparation phase: what is left of the period until the next state is due, less the margin.
      if (!safe_stop.braking())
        controller.Prepare(T - row.lateness - row.latency - c.realtime.mpc_prepare_margin);
      row.late = link.answered_late > late_before;
      row.tau = tau;
      if (row.late) {
        ++late_run;
      } else {
        s.cycle.longest_late_run = std::max(s.cycle.longest_late_run, late_run);
        late_run = 0;
      }
      s.cycle.longest_late_run = std::max(s.cycle.longest_late_run, late_run);
      s.max_torque = std::max(s.max_torque, tau.cwiseAbs().maxCoeff());
      latencies.push_back(row.latency);
      result.log.push_back(row);
    } catch (const RobotLinkLost& e) {
      s.stop_reason = StopReason::kLinkLost;
      s.stop_time = result.log.empty() ? 0.0 : result.log.back().t;
      s.message = e.what();
      break;
    } catch (const std::exception& e) {
      robot_link.TorqueOff();
      s.stop_reason = StopReason::kControllerFault;
      s.stop_time = result.log.empty() ? 0.0 : result.log.back().t;
      s.message = std::string("drives asked off after an error in the loop: ") + e.what();
      break;
    }
  }

  // The drives-off command may be lost like any datagram: answer the next states with enable = 0 until one
  // reports the drives off (at most 10 samples).
  if (s.stop_reason != StopReason::kLinkLost) {
    for (int k = 0; k < 10 && !s.drives_off_confirmed; ++k) {
      try {
        robot_link.Read();
      } catch (const RobotLinkLost&) {
        break;
      }
      robot_link.TorqueOff();
      s.drives_off_confirmed = (robot_link.state_flags() & link::kTorqueEnabled) == 0;
    }
  }
  if (s.message.empty()) {
    s.message =
        std::string("stopped: ") + ToString(s.stop_reason) + ", braked to rest and the drives asked off";
  }
  controller.Finish();
  s.solver_statistics = controller.SolverStatistics();
  s.duration = result.log.empty() ? 0.0 : result.log.back().t - t_first;

  // Balanced: not stopped by a trigger, and upright with the pivot at x0 over the window before the stop.
  const double end = s.stop_time >= 0 ? s.stop_time : (result.log.empty() ? 0.0 : result.log.back().t);
  bool settled = (s.stop_reason == StopReason::kDuration || s.stop_reason == StopReason::kInterrupted) &&
                 end - t_first >= options.criterion.window;
  for (auto it = result.log.rbegin(); settled && it != result.log.rend(); ++it) {
    if (it->t > end || it->phase != RunPhase::kControl) continue;
    if (it->t < end - options.criterion.window) break;
    settled = it->x_estimate.segment<2>(2).cwiseAbs().maxCoeff() < options.criterion.max_tilt &&
              it->pivot_error < options.criterion.max_pivot_error;
  }
  s.balanced = settled;

  CycleStatistics& cs = s.cycle;
  cs.link = robot_link.statistics();
  cs.samples = static_cast<long>(latencies.size());
  cs.answered_late = cs.link.answered_late;
  cs.states_missed = cs.link.states_missed + cs.link.states_superseded;
  if (!latencies.empty()) {
    cs.latency_median = Quantile(latencies, 0.5);
    cs.latency_p99 = Quantile(latencies, 0.99);
    cs.latency_p999 = Quantile(latencies, 0.999);
    cs.latency_max = *std::max_element(latencies.begin(), latencies.end());
  }
  return result;
}

void WriteRobotLogCsv(const std::vector<RobotLogRow>& log, std::ostream& out) {
  out << "t,seq,flags,q1_sensor,q2_sensor,alpha_E_sensor,beta_E_sensor,"
         "est_q1,est_q2,est_dq1,est_dq2,est_alpha,est_beta,est_dalpha,est_dbeta,pivot_x,pivot_y,pivot_error,"
         "ddx_s,ddy_s,tau_rb1,tau_rb2,tau1,tau2,tau_applied1,tau_applied2,lateness,latency,late,law,phase\n";
  out << std::setprecision(10);
  const int order[8] = {0, 1, 4, 5, 2, 3, 6, 7};
  for (const RobotLogRow& r : log) {
    out << r.t << "," << r.seq << "," << r.flags << "," << r.measurement.q_encoder[0] << ","
        << r.measurement.q_encoder[1] << "," << r.measurement.tilt_E[0] << "," << r.measurement.tilt_E[1];
    for (int i : order) out << "," << r.x_estimate[i];
    out << "," << r.p_pivot_W.x() << "," << r.p_pivot_W.y() << "," << r.pivot_error << ","
        << r.pivot_acceleration_W.x() << "," << r.pivot_acceleration_W.y() << "," << r.tau_rigid_body[0]
        << "," << r.tau_rigid_body[1] << "," << r.tau[0] << "," << r.tau[1] << "," << r.tau_applied[0] << ","
        << r.tau_applied[1] << "," << r.lateness << "," << r.latency << "," << (r.late ? 1 : 0) << ","
        << ToString(r.law) << "," << ToString(r.phase) << "\n";
  }
}

}  // namespace scara
