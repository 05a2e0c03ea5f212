#include "scara/model/coupled_model.h"

#include "scara/model/arm_kinematics.h"
#include "scara/model/linear_solve.h"
#include "scara/model/pendulum.h"

namespace scara {

CoupledModel::CoupledModel(const ModelParams& params, RotorInertia rotor) : params_(params), rotor_(rotor) {
  Validate(params_, "CoupledModel");
}

namespace {

// The blocks of M(Q) ddQ = rhs, shared by the mass matrix, the accelerations and the energy.
template <typename T>
struct Terms {
  Mat4<T> M;
  Vec4<T> rhs_without_torque;  // rhs for tau_net = 0
  Vec3<T> jdot_dq;             // (d/dt Jp) dq, m/s^2
  Mat2<T> Jp;
  TiltKinematics<T> tilt;
};

template <typename T>
Terms<T> ComputeTerms(const ModelParams& p, RotorInertia rotor, const State<T>& x) {
  const Vec2<T> q = x.template segment<2>(0), theta = x.template segment<2>(2);
  const Vec2<T> dq = x.template segment<2>(4), dtheta = x.template segment<2>(6);
  const double m = p.pendulum.mass, mc = p.pendulum.mass * p.pendulum.com, J = p.pendulum.inertia;
  Terms<T> t;
  t.Jp = Jacobian(p.arm, q);
  const Vec2<T> jd = JacobianDotTimesQdot(p.arm, q, dq);
  t.jdot_dq = Vec3<T>(jd[0], jd[1], T(0));
  t.tilt = ComputeTiltKinematics(theta, dtheta);
  const Eigen::Matrix<T, 2, 2> Uh = t.tilt.U.template topRows<2>();  // horizontal rows of U

  t.M.template topLeftCorner<2, 2>() = ArmMassMatrix(p.arm, q, rotor) + T(m) * t.Jp.transpose() * t.Jp;
  t.M.template topRightCorner<2, 2>() = T(mc) * t.Jp.transpose() * Uh;
  t.M.template bottomLeftCorner<2, 2>() = t.M.template topRightCorner<2, 2>().transpose();
  t.M.template bottomRightCorner<2, 2>() = T(J) * t.tilt.U.transpose() * t.tilt.U;

  const Vec2<T> bias_h = t.tilt.u_ddot_bias.template head<2>();
  t.rhs_without_torque.template head<2>() =
      -ArmCoriolis(p.arm, q, dq) - t.Jp.transpose() * (T(m) * jd + T(mc) * bias_h);
  const Vec3<T> f = T(J) * t.tilt.u_ddot_bias + T(mc) * t.jdot_dq + Vec3<T>(T(0), T(0), T(mc * p.gravity));
  t.rhs_without_torque.template tail<2>() = -(t.tilt.U.transpose() * f);
  return t;
}

}  // namespace

template <typename T>
Mat4<T> CoupledModel::MassMatrix(const State<T>& x) const {
  return ComputeTerms(params_, rotor_, x).M;
}

template <typename T>
void CoupledModel::EquationsOfMotion(const State<T>& x, Mat4<T>* M, Vec4<T>* rhs_without_torque) const {
  const Terms<T> t = ComputeTerms(params_, rotor_, x);
  *M = t.M;
  *rhs_without_torque = t.rhs_without_torque;
}

template <typename T>
Vec4<T> CoupledModel::Accelerations(const State<T>& x, const Vec2<T>& tau_net) const {
  const Terms<T> t = ComputeTerms(params_, rotor_, x);
  Vec4<T> rhs = t.rhs_without_torque;
  rhs.template head<2>() += tau_net;
  return SolveSymmetricPositiveDefinite<T, 4>(t.M, rhs);
}

template <typename T>
State<T> CoupledModel::Derivative(const State<T>& x, const Vec2<T>& tau_net) const {
  State<T> dx;
  dx.template head<4>() = x.template tail<4>();
  dx.template tail<4>() = Accelerations(x, tau_net);
  return dx;
}

template <typename T>
Vec3<T> CoupledModel::PivotForce(const State<T>& x, const Vec4<T>& ddQ) const {
  const Vec2<T> q = x.template segment<2>(0);
  const Vec2<T> dq = x.template segment<2>(4);
  const Vec2<T> ddp = Jacobian(params_.arm, q) * ddQ.template head<2>() + JacobianDotTimesQdot(params_.arm, q, dq);
  const TiltKinematics<T> k = ComputeTiltKinematics<T>(x.template segment<2>(2), x.template segment<2>(6));
  const Vec3<T> u_ddot = k.U * ddQ.template tail<2>() + k.u_ddot_bias;
  const PendulumParams& pp = params_.pendulum;
  return T(pp.mass) * (Vec3<T>(ddp[0], ddp[1], T(params_.gravity)) + T(pp.com) * u_ddot);
}

double CoupledModel::KineticEnergy(const State<double>& x) const {
  const Vec4<double> v = x.tail<4>();
  return 0.5 * v.dot(MassMatrix(x) * v);
}

double CoupledModel::PotentialEnergy(const State<double>& x) const {
  const Vec3<double> u = TiltDirection<double>(x.segment<2>(2));
  return params_.pendulum.mass * params_.gravity * params_.pendulum.com * u.z();
}

SCARA_INSTANTIATE(SCARA_DECL_CM_EOM);
SCARA_INSTANTIATE(SCARA_DECL_CM_M);
SCARA_INSTANTIATE(SCARA_DECL_CM_ACC);
SCARA_INSTANTIATE(SCARA_DECL_CM_DER);
SCARA_INSTANTIATE(SCARA_DECL_CM_PF);

}  // namespace scara
