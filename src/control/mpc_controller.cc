#include "scara/control/mpc_controller.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "scara/common/statistics.h"
#include "scara/control/riccati.h"
#include "scara/model/arm_kinematics.h"

namespace scara {

MpcController::MpcController(const RobotFile& robot)
    : robot_(robot),
      ocp_(std::make_unique<OptimalControlProblem>(robot.model, robot.workspace, robot.control.mpc)),
      solver_(std::make_unique<NmpcSolver>(*ocp_)),
      fallback_(robot.model, robot.control.lqr, robot.control.sample_period) {}

void MpcController::Reset() {
  solver_->Reset();
  since_usable_ = 0;
  fallbacks_ = 0;
  records_.clear();
  time_ = 0;
  next_solve_ = 0;
  active_ = Plan{};
  pending_ = Plan{};
}

void MpcController::RecordSolve(const NmpcSolution& s) {
  MpcSolveRecord rec;
  rec.status = s.status;
  rec.iterations = s.iterations;
  rec.solve_time = s.solve_time;
  rec.callback_time = s.callback_time;
  rec.warm_started = s.warm_started;
  rec.applied = Usable(s.status);
  records_.push_back(rec);
}

ControlOutput MpcController::FromTorque(const State<double>& x, const Eigen::Vector2d& tau) const {
  ControlOutput out;
  out.tau_rigid_body = tau;
  const Vec4<double> ddQ = ocp_->model().Accelerations<double>(x, Vec2<double>(tau));
  out.ddq_desired = ddQ.head<2>();
  const ArmParams& arm = robot_.model.arm;
  const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
  out.pivot_acceleration_W = Jacobian<double>(arm, q) * out.ddq_desired + JacobianDotTimesQdot<double>(arm, q, dq);
  return out;
}

ControlOutput MpcController::Compute(const StateEstimate& estimate, const Setpoint& setpoint) {
  if (robot_.control.mpc.mode == MpcParams::Mode::kAsynchronous) return ComputeAsynchronous(estimate, setpoint);
  const State<double> x = estimate.AsState();
  const NmpcSolution& s = solver_->Solve(x, setpoint.p_pivot_W, since_usable_, robot_.control.mpc.warm_start);
  RecordSolve(s);
  const bool applied = Usable(s.status);
  since_usable_ = applied ? robot_.control.sample_period : since_usable_ + robot_.control.sample_period;
  if (!applied) {
    ++fallbacks_;
    return fallback_.Compute(estimate, setpoint);
  }
  return FromTorque(x, s.u0());
}

const Eigen::Matrix<double, kControlSize, kStateSize>& MpcController::FeedbackGain(const Eigen::Vector2d& p0,
                                                                                  Elbow elbow) {
  if (p0 == K_p0_ && elbow == K_elbow_) return K_;
  // The coupled model linearised at the upright rest over p0, discretised at the sample period, with the
  // stage cost's Hessian there (scaled from one interval to one sample) as Q and R.
  const double T = robot_.control.sample_period;
  const EquilibriumLinearization lin = ocp_->Linearize(p0, elbow);
  const Eigen::Matrix<double, kStageVars, kStageVars> H = (T / ocp_->interval()) * lin.H;
  const DiscreteLqr lqr =
      SolveDiscreteLqr(DiscretizeZeroOrderHold(lin.A, lin.B, T), H.topLeftCorner<kStateSize, kStateSize>(),
                       H.bottomRightCorner<kControlSize, kControlSize>());
  K_ = lqr.K;
  K_p0_ = p0;
  K_elbow_ = elbow;
  return K_;
}

ControlOutput MpcController::ComputeAsynchronous(const StateEstimate& estimate, const Setpoint& setpoint) {
  const double T = robot_.control.sample_period;
  const MpcParams& m = robot_.control.mpc;
  const State<double> x = estimate.AsState();
  const double now = time_;
  time_ += T;
  if (pending_.valid && now >= pending_.t0 + m.solver_period - 1e-9) {
    active_ = pending_;
    pending_.valid = false;
  }
  if (now >= next_solve_ - 1e-9) {
    const NmpcSolution& s = solver_->Solve(x, setpoint.p_pivot_W, since_usable_, m.warm_start);
    RecordSolve(s);
    if (Usable(s.status)) {
      pending_ = Plan{true, now, s.z};
      since_usable_ = m.solver_period;
    } else {
      since_usable_ += m.solver_period;
    }
    next_solve_ = now + m.solver_period;
  }
  // The active plan at the current time: node j and the time into its interval.
  const double into = now - active_.t0;
  const int j = active_.valid ? static_cast<int>(std::floor(into / ocp_->interval() + 1e-9)) : -1;
  if (!active_.valid || j < 0 || j >= ocp_->horizon()) {
    ++fallbacks_;
    return fallback_.Compute(estimate, setpoint);
  }
  const Vec2<double> u_plan = active_.z.segment<kControlSize>(ocp_->control_index(j));
  const State<double> x_plan = ocp_->Integrate(active_.z.segment<kStateSize>(ocp_->state_index(j)), u_plan,
                                               std::max(0.0, into - j * ocp_->interval()));
  const Elbow elbow = x[1] >= 0 ? Elbow::kPositive : Elbow::kNegative;
  const Eigen::Vector2d tau = u_plan + FeedbackGain(setpoint.p_pivot_W, elbow) * (x_plan - x);
  return FromTorque(x, tau.cwiseMax(ocp_->control_lower()).cwiseMin(ocp_->control_upper()));
}

MpcStatistics Summarize(const std::vector<MpcSolveRecord>& records) {
  MpcStatistics s;
  std::vector<double> times, iterations, share;
  for (const MpcSolveRecord& r : records) {
    ++s.solves;
    s.applied += r.applied;
    s.fallbacks += !r.applied;
    s.warm += r.warm_started;
    s.deadline_misses += r.status == SolveStatus::kDeadline;
    s.failures += !Usable(r.status) && r.status != SolveStatus::kDeadline;
    times.push_back(r.solve_time);
    iterations.push_back(r.iterations);
    if (r.solve_time > 0) share.push_back(r.callback_time / r.solve_time);
  }
  s.time_median = Quantile(times, 0.5);
  s.time_p90 = Quantile(times, 0.9);
  s.time_p99 = Quantile(times, 0.99);
  s.time_p999 = Quantile(times, 0.999);
  s.time_max = Quantile(times, 1.0);
  s.iterations_median = Quantile(iterations, 0.5);
  s.iterations_p99 = Quantile(iterations, 0.99);
  s.iterations_max = Quantile(iterations, 1.0);
  s.callback_share_median = Quantile(share, 0.5);
  return s;
}

std::string ToJson(const MpcStatistics& s, double T) {
  std::ostringstream o;
  o << std::setprecision(6) << "{\"solves\": " << s.solves << ", \"applied\": " << s.applied
    << ", \"fallbacks\": " << s.fallbacks << ", \"warm_started\": " << s.warm
    << ", \"deadline_misses\": " << s.deadline_misses << ", \"failures\": " << s.failures
    << ", \"solve_time_s\": {\"median\": " << s.time_median << ", \"p90\": " << s.time_p90
    << ", \"p99\": " << s.time_p99 << ", \"p99.9\": " << s.time_p999 << ", \"max\": " << s.time_max
    << "}, \"solve_time_over_sample_period\": {\"median\": " << s.time_median / T << ", \"p99\": "
    << s.time_p99 / T << ", \"max\": " << s.time_max / T << "}, \"iterations\": {\"median\": "
    << s.iterations_median << ", \"p99\": " << s.iterations_p99 << ", \"max\": " << s.iterations_max
    << "}, \"callback_share_median\": " << s.callback_share_median << "}";
  return o.str();
}

std::string MpcController::StatisticsJson() const {
  std::string json = ToJson(Summarize(records_), robot_.control.sample_period);
  // Samples that got the LQR's command: in the asynchronous mode not the same as the unusable solves.
  json.insert(json.size() - 1, ", \"mode\": \"" +
                                   std::string(robot_.control.mpc.mode == MpcParams::Mode::kAsynchronous
                                                   ? "asynchronous"
                                                   : "synchronous") +
                                   "\", \"fallback_samples\": " + std::to_string(fallbacks_));
  return json;
}

}  // namespace scara
