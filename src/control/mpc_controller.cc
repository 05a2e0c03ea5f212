#include "scara/control/mpc_controller.h"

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
  const NmpcSolution& s = solver_->Solve(x, setpoint.p_pivot_W, since_usable_);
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

}  // namespace scara
