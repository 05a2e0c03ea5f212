#include "scara/runtime/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <thread>

#include "scara/common/statistics.h"
#include "scara/control/supervisor.h"
#include "scara/estimation/estimator.h"
#include "scara/hw/simulated_robot.h"
#include "scara/model/arm_kinematics.h"

namespace scara {

std::string BalanceCriterion::Describe() const {
  std::ostringstream out;
  out << "upright within " << max_tilt << " rad, pivot within " << max_pivot_error
      << " m of x0 over the last " << window << " s";
  return out.str();
}

ControlStep ComputeControlStep(Controller& controller, const StateEstimate& estimate,
                               const Setpoint& setpoint, const FrictionCompensation& friction_compensation,
                               Supervisor& supervisor, double friction_lookahead) {
  ControlStep step;
  step.out = controller.Compute(estimate, setpoint);
  // Friction opposes the motion the joint is about to make: F~ is evaluated at the velocity the controller
  // asks for a moment ahead, dq + ddq_s * control.friction_lookahead (near rest the measured rate alone would
  // let encoder noise pick the direction of the compensation).
  const Eigen::Vector2d dq_friction = estimate.dq + step.out.ddq_desired * friction_lookahead;
  step.tau = supervisor.Limit(friction_compensation.Apply(estimate.q, dq_friction, step.out.tau_rigid_body));
  return step;
}

ClosedLoopResult RunClosedLoop(const RobotFile& robot, const PlantParams& plant_params,
                               const Scenario& scenario, Controller& controller,
                               const FrictionCompensation& friction_compensation,
                               const BalanceCriterion& criterion, bool safe_stop_armed) {
  const PlantParams pp = ScenarioPlant(scenario, plant_params);
  Plant plant(pp);
  plant.Reset(scenario.initial);
  const ControlParams& c = robot.control;
  SimulatedRobot hw(plant, c.sample_period, c.computation_delay);
  Estimator estimator(c.estimation, robot.model, c.sample_period);
  Supervisor supervisor(robot.model.arm);
  SafeStop safe_stop(c.safe_stop, robot.model.arm, robot.workspace);
  controller.Reset();
  const Setpoint setpoint{scenario.setpoint_W};

  ClosedLoopResult result;
  RunSummary& s = result.summary;
  s.controller = controller.Name();
  s.scenario = scenario.name;
  s.criterion = criterion;
  const long n = static_cast<long>(std::llround(scenario.duration / c.sample_period));
  result.log.reserve(n + 1);
  Eigen::Vector2d last_pivot_acceleration = Eigen::Vector2d::Zero();
  std::size_t events_seen = 0;
  double tilt_sq_sum = 0, pivot_sq_sum = 0;
  Eigen::Vector2d torque_sq_sum = Eigen::Vector2d::Zero();
  long tilt_samples = 0;
  std::vector<double> compute_times;
  compute_times.reserve(n);
  s.real_time = controller.RequiresRealTime();
  auto wall_start = std::chrono::steady_clock::now();
  for (long k = 0; k <= n && !plant.halted(); ++k) {
    const double t = plant.time();
    if (s.real_time) {
      const auto slot = wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                         std::chrono::duration<double>(k * c.sample_period));
      std::this_thread::sleep_until(slot);
      const double late = std::chrono::duration<double>(std::chrono::steady_clock::now() - slot).count();
      s.max_lateness = std::max(s.max_lateness, late);
      s.overruns += late > c.sample_period;
    }
    // Disturbances act on the plant, outside the controller's view.
    Eigen::Vector3d push = Eigen::Vector3d::Zero();
    for (const Push& p : scenario.pushes) {
      if (t >= p.time - 1e-12 && t < p.time + p.duration - 1e-12) push.head<2>() += p.force_W;
    }
    plant.SetTipForce(push);

    const Measurement m = hw.Read();
    auto start = std::chrono::steady_clock::now();
    const StateEstimate estimate = estimator.Update(m, last_pivot_acceleration);
    if (k == 0) {
      // As on a robot, the controller is started from the first sample's state before its command
      // (Controller::Start); simulated time does not run meanwhile, and a paced loop's clock starts after it.
      const auto before = std::chrono::steady_clock::now();
      controller.SetCommandDelay(c.computation_delay * c.sample_period);
      controller.Start(estimate, setpoint);
      const auto spent = std::chrono::steady_clock::now() - before;
      start += spent;
      wall_start += spent;
    }
    if (safe_stop_armed && !safe_stop.braking()) {
      const StopReason why = safe_stop.Check(m, estimate);
      if (why != StopReason::kNone) {
        safe_stop.Begin(why, t);
        s.stop_reason = why;
        s.stop_time = t;
      }
    }
    if (safe_stop.braking() && safe_stop.Done(estimate)) break;  // at rest: drives off, the run ends
    ControlOutput out;
    Eigen::Vector2d tau;
    if (safe_stop.braking()) {
      tau = supervisor.Limit(safe_stop.BrakingTorque(estimate));
    } else {
      const ControlStep step = ComputeControlStep(controller, estimate, setpoint, friction_compensation,
                                                  supervisor, c.friction_lookahead);
      out = step.out;
      tau = step.tau;
    }
    const double compute = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    last_pivot_acceleration = out.pivot_acceleration_W;

    LogRow row;
    row.t = t;
    row.x_true = plant.state();
    row.x_estimate = estimate.AsState();
    row.pivot_acceleration_W = out.pivot_acceleration_W;
    row.tau_rigid_body = out.tau_rigid_body;
    row.tau = tau;
    row.p_pivot_W = ForwardKinematics<double>(plant.params().model.arm, Vec2<double>(row.x_true.head<2>()));
    row.pivot_error = (row.p_pivot_W - scenario.setpoint_W).norm();
    InWorkspace(robot.workspace, row.p_pivot_W, &row.workspace_violation);
    row.compute_time = compute;
    row.law = out.law;
    if (k < n) hw.Write(tau);  // the last sample only observes
    // The preparation phase for the next sample (simulated time: no deadline but the controller's own).
    if (k < n && !safe_stop.braking()) controller.Prepare(std::numeric_limits<double>::infinity());
    for (; events_seen < plant.events().size(); ++events_seen) {
      if (!row.events.empty()) row.events.push_back(';');
      row.events.append(ToString(plant.events()[events_seen].type));
    }
    compute_times.push_back(compute);
    s.max_tilt = std::max(s.max_tilt, row.x_true.segment<2>(2).cwiseAbs().maxCoeff());
    if (t >= criterion.transient) {
      tilt_sq_sum += row.x_true.segment<2>(2).squaredNorm();
      pivot_sq_sum += row.pivot_error * row.pivot_error;
      torque_sq_sum += tau.cwiseProduct(tau);
      ++tilt_samples;
    }
    s.max_workspace_violation = std::max(s.max_workspace_violation, row.workspace_violation);
    s.max_torque = std::max(s.max_torque, tau.cwiseAbs().maxCoeff());
    s.peak_torque = s.peak_torque.cwiseMax(tau.cwiseAbs());
    if (row.pivot_error > criterion.max_pivot_error)
      s.pivot_settling_time = -1;
    else if (s.pivot_settling_time < 0)
      s.pivot_settling_time = t;
    result.log.push_back(row);
  }
  s.safe_stop_armed = safe_stop_armed;
  s.duration = plant.time();
  s.events = plant.events();
  s.fell = plant.halted();
  if (s.fell) s.fall_time = s.duration;
  s.rms_tilt = tilt_samples > 0 ? std::sqrt(tilt_sq_sum / tilt_samples) : 0;
  s.rms_pivot_error = tilt_samples > 0 ? std::sqrt(pivot_sq_sum / tilt_samples) : 0;
  if (!result.log.empty()) {
    Eigen::Vector2d low = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d high = -low;
    for (auto it = result.log.rbegin();
         it != result.log.rend() && it->t >= s.duration - criterion.limit_cycle_window - 1e-9; ++it) {
      low = low.cwiseMin(it->x_true.segment<2>(2));
      high = high.cwiseMax(it->x_true.segment<2>(2));
    }
    s.limit_cycle_amplitude = 0.5 * (high - low);
  }
  if (tilt_samples > 0) s.rms_torque = (torque_sq_sum / tilt_samples).cwiseSqrt();
  s.final_pivot_error = result.log.empty() ? 0.0 : result.log.back().pivot_error;
  s.saturated_samples = supervisor.saturated_samples();
  s.compute_median = Quantile(compute_times, 0.5);
  s.compute_p99 = Quantile(compute_times, 0.99);
  s.compute_max = compute_times.empty() ? 0 : *std::max_element(compute_times.begin(), compute_times.end());
  bool settled = !s.fell && s.duration >= scenario.duration - 1e-9;
  for (auto it = result.log.rbegin();
       settled && it != result.log.rend() && it->t >= s.duration - criterion.window; ++it) {
    settled = it->x_true.segment<2>(2).cwiseAbs().maxCoeff() < criterion.max_tilt &&
              it->pivot_error < criterion.max_pivot_error;
  }
  s.balanced = settled;
  controller.Finish();
  s.solver_statistics = controller.SolverStatistics();
  return result;
}

void WriteLogCsv(const std::vector<LogRow>& log, std::ostream& out, int every) {
  SCARA_THROW_UNLESS(every >= 1, "log.csv: every must be >= 1 sample, got " << every);
  out << "t,q1,q2,dq1,dq2,alpha,beta,dalpha,dbeta,est_q1,est_q2,est_dq1,est_dq2,est_alpha,est_beta,est_"
         "dalpha,"
         "est_dbeta,ddx_s,ddy_s,tau_rb1,tau_rb2,tau1,tau2,pivot_x,pivot_y,pivot_error,workspace_violation,"
         "compute_time,events,law\n";
  out << std::setprecision(10);
  const int order[8] = {0, 1, 4, 5, 2, 3, 6, 7};
  for (std::size_t i = 0; i < log.size(); i += static_cast<std::size_t>(every)) {
    const LogRow& r = log[i];
    out << r.t;
    for (int i : order) out << "," << r.x_true[i];
    for (int i : order) out << "," << r.x_estimate[i];
    out << "," << r.pivot_acceleration_W.x() << "," << r.pivot_acceleration_W.y() << ","
        << r.tau_rigid_body[0] << "," << r.tau_rigid_body[1] << "," << r.tau[0] << "," << r.tau[1] << ","
        << r.p_pivot_W.x() << "," << r.p_pivot_W.y() << "," << r.pivot_error << "," << r.workspace_violation
        << "," << r.compute_time << "," << r.events << "," << ToString(r.law) << "\n";
  }
}

}  // namespace scara
