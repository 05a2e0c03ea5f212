#include "scara/control/lqr_controller.h"

#include "scara/model/arm_kinematics.h"

namespace scara {

LqrController::LqrController(const ModelParams& nominal, const LqrParams& weights, double sample_period)
    : nominal_(nominal),
      weights_(weights),
      sample_period_(sample_period),
      plane_(PlanarPendulumModel(nominal.pendulum, nominal.gravity)),
      discrete_(DiscretizeZeroOrderHold(plane_.A, plane_.B, sample_period)),
      lqr_(SolveDiscreteLqr(discrete_, weights.q.asDiagonal().toDenseMatrix(),
                            Eigen::MatrixXd::Constant(1, 1, weights.r))),
      compensation_(nominal) {}

LqrDesign LqrController::Design() const {
  LqrDesign d;
  d.sample_period = sample_period_;
  d.A = plane_.A;
  d.B = plane_.B;
  d.q = weights_.q;
  d.r = weights_.r;
  d.K = gain();
  d.closed_loop_pole_moduli = lqr_.closed_loop_pole_moduli;
  return d;
}

Eigen::Vector2d LqrController::PivotAcceleration(const StateEstimate& e, const Setpoint& sp) const {
  const Eigen::RowVector4d K = gain();
  const Eigen::Vector4d x_yz(e.theta_W[0], e.dtheta_W[0], e.p_pivot_W.y() - sp.p_pivot_W.y(),
                             e.v_pivot_W.y());
  const Eigen::Vector4d x_xz(e.theta_W[1], e.dtheta_W[1], e.p_pivot_W.x() - sp.p_pivot_W.x(),
                             e.v_pivot_W.x());
  return Eigen::Vector2d(-K.dot(x_xz), -K.dot(x_yz));
}

ControlOutput LqrController::Compute(const StateEstimate& e, const Setpoint& sp) {
  ControlOutput out;
  out.pivot_acceleration_W = PivotAcceleration(e, sp);
  out.ddq_desired = InverseAccelerationKinematics<double>(nominal_.arm, e.q, e.dq, out.pivot_acceleration_W);
  out.tau_rigid_body = compensation_.Torque(e.AsState(), out.ddq_desired);
  out.law = ControlLaw::kLqr;
  return out;
}

}  // namespace scara
