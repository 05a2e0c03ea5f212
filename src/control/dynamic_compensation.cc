#include "scara/control/dynamic_compensation.h"

#include <Eigen/Cholesky>

#include "scara/common/error.h"
#include "scara/model/arm_dynamics.h"

namespace scara {

RigidBodyCompensation::RigidBodyCompensation(const ModelParams& nominal, Payload payload)
    : model_(nominal), payload_(payload) {}

Eigen::Vector2d RigidBodyCompensation::Torque(const State<double>& x, const Eigen::Vector2d& ddq) const {
  if (payload_ == Payload::kArmOnly) {
    const ArmParams& arm = model_.params().arm;
    const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
    return ArmMassMatrix<double>(arm, q) * ddq + ArmCoriolis<double>(arm, q, dq);
  }
  CoupledData<double> d;
  model_.Compute<double>(x, &d);
  const Mat4<double>& M = d.M;
  // Pendulum rows: C ddtheta = r2 - B^T ddq.
  const Eigen::Matrix2d C = M.bottomRightCorner<2, 2>();
  const Eigen::Vector2d ddtheta =
      C.ldlt().solve(d.rhs_without_torque.tail<2>() - M.bottomLeftCorner<2, 2>() * ddq);
  // Arm rows: A ddq + B ddtheta = r1 + tau.
  return M.topLeftCorner<2, 2>() * ddq + M.topRightCorner<2, 2>() * ddtheta - d.rhs_without_torque.head<2>();
}

FrictionCompensation::FrictionCompensation(std::shared_ptr<const FrictionModel> model)
    : model_(std::move(model)) {
  SCARA_THROW_UNLESS(model_ != nullptr, "FrictionCompensation: needs a friction model (NoFriction for none)");
}

Eigen::Vector2d FrictionCompensation::Apply(const Eigen::Vector2d& q, const Eigen::Vector2d& dq,
                                            const Eigen::Vector2d& tau) const {
  return tau + model_->Torque(q, dq);
}

ArmTrackingController::ArmTrackingController(const ModelParams& nominal, const FrictionModel& friction,
                                             double friction_lookahead, double bandwidth)
    : rigid_(nominal, RigidBodyCompensation::Payload::kArmOnly),
      friction_(friction),
      lookahead_(friction_lookahead),
      kp_(bandwidth * bandwidth),
      kd_(2 * bandwidth) {
  SCARA_THROW_UNLESS(bandwidth > 0, "ArmTrackingController: the bandwidth must be > 0 rad/s, got " << bandwidth);
}

ArmTrackingController::Output ArmTrackingController::Compute(const Eigen::Vector2d& q, const Eigen::Vector2d& dq,
                                                             const Eigen::Vector2d& q_ref,
                                                             const Eigen::Vector2d& dq_ref,
                                                             const Eigen::Vector2d& ddq_ref) const {
  Output out;
  out.ddq_desired = ddq_ref + kd_ * (dq_ref - dq) + kp_ * (q_ref - q);
  State<double> x = State<double>::Zero();
  x.head<2>() = q;
  x.segment<2>(4) = dq;
  out.tau = rigid_.Torque(x, out.ddq_desired) + friction_.Torque(q, dq + out.ddq_desired * lookahead_);
  return out;
}

std::shared_ptr<const FrictionModel> MakeFrictionCompensationModel(const FrictionPolygonParams& p) {
  if (!p.enabled) return std::make_shared<NoFriction>();
  std::array<PolygonFriction::Joint, 2> joints;
  for (int j = 0; j < 2; ++j) {
    joints[j].velocity = p.velocity[j];
    joints[j].torque = p.torque[j];
  }
  return std::make_shared<PolygonFriction>(joints, "control.friction_compensation");
}

}  // namespace scara
