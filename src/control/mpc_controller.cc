#include "scara/control/mpc_controller.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "scara/common/statistics.h"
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
}

ControlOutput MpcController::Compute(const StateEstimate& estimate, const Setpoint& setpoint) {
  const State<double> x = estimate.AsState();
  const NmpcSolution& s = solver_->Solve(x, setpoint.p_pivot_W, since_usable_, robot_.control.mpc.warm_start);
  MpcSolveRecord rec;
  rec.status = s.status;
  rec.iterations = s.iterations;
  rec.solve_time = s.solve_time;
  rec.callback_time = s.callback_time;
  rec.warm_started = s.warm_started;
  rec.applied = Usable(s.status);
  records_.push_back(rec);
  since_usable_ = rec.applied ? robot_.control.sample_period : since_usable_ + robot_.control.sample_period;
  if (!rec.applied) {
    ++fallbacks_;
    return fallback_.Compute(estimate, setpoint);
  }
  ControlOutput out;
  out.tau_rigid_body = s.u0();
  const Vec4<double> ddQ = ocp_->model().Accelerations<double>(x, Vec2<double>(out.tau_rigid_body));
  out.ddq_desired = ddQ.head<2>();
  const ArmParams& arm = robot_.model.arm;
  const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
  out.pivot_acceleration_W = Jacobian<double>(arm, q) * out.ddq_desired + JacobianDotTimesQdot<double>(arm, q, dq);
  return out;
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
  return ToJson(Summarize(records_), robot_.control.sample_period);
}

}  // namespace scara
