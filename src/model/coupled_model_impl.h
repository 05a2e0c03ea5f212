// The definitions of CoupledModel's templates, private to src/model/: coupled_model.cc instantiates them for
// double and AutoDiff, second_order_instantiations.cc for SecondOrderAutoDiff (in a translation unit of its
// own: instantiating the large second-order code beside the Jet code made GCC inline less of the latter,
// and the Jet derivative 25 % slower).
#pragma once

#include "scara/model/coupled_model.h"

namespace scara {

template <typename T>
void CoupledModel::Compute(const State<T>& x, CoupledData<T>* d) const {
  const ModelParams& p = params_;
  const Vec2<T> q = x.template segment<2>(0), theta = x.template segment<2>(2);
  const Vec2<T> dq = x.template segment<2>(4), dtheta = x.template segment<2>(6);
  const T m(p.pendulum.mass), mc(p.pendulum.mass * p.pendulum.com), J(p.pendulum.inertia);
  d->trig = ArmTrig<T>(q);
  d->Jp = Jacobian(p.arm, d->trig);
  d->jdot_dq = JacobianDotTimesQdot(p.arm, d->trig, dq);
  d->tilt = ComputeTiltKinematics(theta, dtheta);
  const Mat2<T>& Jp = d->Jp;
  const Eigen::Matrix<T, 3, 2>& U = d->tilt.U;
  const Vec3<T>& bias = d->tilt.u_ddot_bias;

  // The blocks written out entry by entry (symmetric ones once): this runs 40 000 times per simulated second.
  const Mat2<T> Ma = ArmMassMatrix(p.arm, d->trig, rotor_);
  Mat4<T>& M = d->M;
  M(0, 0) = Ma(0, 0) + m * (Jp(0, 0) * Jp(0, 0) + Jp(1, 0) * Jp(1, 0));
  M(0, 1) = Ma(0, 1) + m * (Jp(0, 0) * Jp(0, 1) + Jp(1, 0) * Jp(1, 1));
  M(1, 1) = Ma(1, 1) + m * (Jp(0, 1) * Jp(0, 1) + Jp(1, 1) * Jp(1, 1));
  for (int i = 0; i < 2; ++i) {  // m c Jp^T U_h
    for (int k = 0; k < 2; ++k) {
      M(i, 2 + k) = mc * (Jp(0, i) * U(0, k) + Jp(1, i) * U(1, k));
      M(2 + k, i) = M(i, 2 + k);
    }
  }
  M(2, 2) = J * (U(0, 0) * U(0, 0) + U(1, 0) * U(1, 0) + U(2, 0) * U(2, 0));
  M(2, 3) = J * (U(0, 0) * U(0, 1) + U(1, 0) * U(1, 1) + U(2, 0) * U(2, 1));
  M(3, 3) = J * (U(0, 1) * U(0, 1) + U(1, 1) * U(1, 1) + U(2, 1) * U(2, 1));
  M(1, 0) = M(0, 1);
  M(3, 2) = M(2, 3);

  const Vec2<T> V = ArmCoriolis(p.arm, d->trig, dq);
  // Arm rows: -V - Jp^T (m Jdot dq + m c b_h).
  const T gx = m * d->jdot_dq[0] + mc * bias[0], gy = m * d->jdot_dq[1] + mc * bias[1];
  d->rhs_without_torque[0] = -V[0] - (Jp(0, 0) * gx + Jp(1, 0) * gy);
  d->rhs_without_torque[1] = -V[1] - (Jp(0, 1) * gx + Jp(1, 1) * gy);
  // Pendulum rows: -U^T (J b + m c (Jdot dq, 0) + m g c e_z).
  const T fx = J * bias[0] + mc * d->jdot_dq[0];
  const T fy = J * bias[1] + mc * d->jdot_dq[1];
  const T fz = J * bias[2] + mc * T(p.gravity);
  d->rhs_without_torque[2] = -(U(0, 0) * fx + U(1, 0) * fy + U(2, 0) * fz);
  d->rhs_without_torque[3] = -(U(0, 1) * fx + U(1, 1) * fy + U(2, 1) * fz);
}

template <typename T>
Vec4<T> CoupledModel::SolveMassMatrix(const CoupledData<T>& d, const Vec4<T>& b) {
  // M = [A B; B^T C] with C = J U^T U. Eliminating the pendulum rows with the adjugate of C keeps the two
  // divisions independent of each other (they overlap in the pipeline):
  //   S' = det(C) A - B adj(C) B^T = det(C) (A - B C^-1 B^T),   r' = det(C) b1 - B adj(C) b2,
  //   x1 = S'^-1 r',   x2 = adj(C) (b2 - B^T x1) / det(C).
  const Mat4<T>& M = d.M;
  const T c00 = M(2, 2), c01 = M(2, 3), c11 = M(3, 3);
  const T det_c = c00 * c11 - c01 * c01;
  const T inv_det_c = T(1) / det_c;
  // B adj(C), with B = M(0:2, 2:4).
  const T e00 = M(0, 2) * c11 - M(0, 3) * c01, e01 = -M(0, 2) * c01 + M(0, 3) * c00;
  const T e10 = M(1, 2) * c11 - M(1, 3) * c01, e11 = -M(1, 2) * c01 + M(1, 3) * c00;
  const T s00 = det_c * M(0, 0) - (e00 * M(0, 2) + e01 * M(0, 3));
  const T s01 = det_c * M(0, 1) - (e00 * M(1, 2) + e01 * M(1, 3));
  const T s11 = det_c * M(1, 1) - (e10 * M(1, 2) + e11 * M(1, 3));
  const T r0 = det_c * b[0] - (e00 * b[2] + e01 * b[3]);
  const T r1 = det_c * b[1] - (e10 * b[2] + e11 * b[3]);
  const T inv_det_s = T(1) / (s00 * s11 - s01 * s01);
  Vec4<T> x;
  x[0] = (s11 * r0 - s01 * r1) * inv_det_s;
  x[1] = (s00 * r1 - s01 * r0) * inv_det_s;
  const T y0 = b[2] - (M(0, 2) * x[0] + M(1, 2) * x[1]);
  const T y1 = b[3] - (M(0, 3) * x[0] + M(1, 3) * x[1]);
  x[2] = (c11 * y0 - c01 * y1) * inv_det_c;
  x[3] = (c00 * y1 - c01 * y0) * inv_det_c;
  return x;
}

template <typename T>
Vec4<T> CoupledModel::Accelerations(const CoupledData<T>& d, const Vec2<T>& tau_net) {
  Vec4<T> rhs = d.rhs_without_torque;
  rhs.template head<2>() += tau_net;
  return SolveMassMatrix(d, rhs);
}

template <typename T>
Vec4<T> CoupledModel::Accelerations(const State<T>& x, const Vec2<T>& tau_net) const {
  CoupledData<T> d;
  Compute(x, &d);
  return Accelerations(d, tau_net);
}

template <typename T>
State<T> CoupledModel::Derivative(const State<T>& x, const Vec2<T>& tau_net) const {
  State<T> dx;
  dx.template head<4>() = x.template tail<4>();
  dx.template tail<4>() = Accelerations(x, tau_net);
  return dx;
}

template <typename T>
Mat4<T> CoupledModel::MassMatrix(const State<T>& x) const {
  CoupledData<T> d;
  Compute(x, &d);
  return d.M;
}

template <typename T>
Vec3<T> CoupledModel::PivotForce(const CoupledData<T>& d, const Vec4<T>& ddQ) const {
  const Vec2<T> ddp = d.Jp * ddQ.template head<2>() + d.jdot_dq;
  const Vec3<T> u_ddot = d.tilt.U * ddQ.template tail<2>() + d.tilt.u_ddot_bias;
  const PendulumParams& pp = params_.pendulum;
  return T(pp.mass) * (Vec3<T>(ddp[0], ddp[1], T(params_.gravity)) + T(pp.com) * u_ddot);
}

template <typename T>
T CoupledModel::NormalForce(const CoupledData<T>& d, const Vec4<T>& ddQ) const {
  // The z component of PivotForce (the pivot does not move vertically, so only u_ddot_z enters), taken
  // along the upward normal -g/|g| e_z: with gravity flipped (a test device that makes the upright pendulum
  // hang stably) the support is a hook above the pendulum and this is its pull.
  const T u_ddot_z = d.tilt.U.row(2).dot(ddQ.template tail<2>()) + d.tilt.u_ddot_bias.z();
  const PendulumParams& pp = params_.pendulum;
  const T fz = T(pp.mass) * (T(params_.gravity) + T(pp.com) * u_ddot_z);
  return params_.gravity >= 0 ? fz : -fz;
}

}  // namespace scara
