// The free-standing pendulum on the moving pivot, and its planar linearised models (paper eqs. 5-8, 15).
//
// Conventions (docs/model.md): u is the unit vector from the pivot to the tip, in the world frame (z up).
// The paper's projection angles are
//   beta  = atan2(u_x, u_z)   (the projection onto the xz-plane, positive when the tip leans toward +x)
//   alpha = atan2(u_y, u_z)   (the projection onto the yz-plane, positive when the tip leans toward +y)
// so u = (tan beta, tan alpha, 1) / sqrt(1 + tan^2 alpha + tan^2 beta) on the upper hemisphere u_z > 0.
// The pendulum is slender and axisymmetric: it has the inertia J about any transverse axis through the pivot
// and none about its own axis, so its attitude is u alone (2 dof).
#pragma once

#include <cmath>

#include "scara/model/scalar.h"
#include "scara/params/params.h"

namespace scara {

// u and its time derivatives as functions of theta = (alpha, beta): u_dot = U theta_dot and
// u_ddot = U theta_ddot + u_ddot_bias.
template <typename T>
struct TiltKinematics {
  Vec3<T> u;                 // unit vector pivot -> tip
  Eigen::Matrix<T, 3, 2> U;  // d u / d (alpha, beta)
  Vec3<T> u_dot;             // 1/s
  Vec3<T> u_ddot_bias;       // 1/s^2, the part of u_ddot quadratic in theta_dot
};

template <typename T>
TiltKinematics<T> ComputeTiltKinematics(const Vec2<T>& theta, const Vec2<T>& theta_dot) {
  // u = w / |w| with w = (tan beta, tan alpha, 1). With P = I - u u^T and s = |w|:
  //   du = P dw / s,   ddu = (P ddw - u (du . dw) - 2 (u . dw) du) / s,
  // and dw = D dtheta, ddw = D ddtheta + (2 tan(beta) sec^2(beta) dbeta^2, 2 tan(alpha) sec^2(alpha)
  // dalpha^2, 0) with D = d w / d theta. P is applied as v - u (u . v) rather than formed.
  using std::sqrt;
  using std::tan;
  const T a = tan(theta[0]);  // tan alpha
  const T b = tan(theta[1]);  // tan beta
  const T da = T(1) + a * a;  // d tan(alpha) / d alpha
  const T db = T(1) + b * b;
  const T s = sqrt(da + b * b);
  const T inv_s = T(1) / s;
  TiltKinematics<T> k;
  k.u = Vec3<T>(b * inv_s, a * inv_s, inv_s);
  // Columns of U = P D / s: D e_alpha = (0, da, 0), D e_beta = (db, 0, 0).
  k.U.col(0) = (Vec3<T>(T(0), da, T(0)) - k.u * (k.u[1] * da)) * inv_s;
  k.U.col(1) = (Vec3<T>(db, T(0), T(0)) - k.u * (k.u[0] * db)) * inv_s;
  const Vec3<T> w_dot(db * theta_dot[1], da * theta_dot[0], T(0));
  const T s_dot = k.u.dot(w_dot);
  k.u_dot = (w_dot - k.u * s_dot) * inv_s;
  const Vec3<T> w_ddot_bias(T(2) * b * db * theta_dot[1] * theta_dot[1],
                            T(2) * a * da * theta_dot[0] * theta_dot[0], T(0));
  k.u_ddot_bias =
      (w_ddot_bias - k.u * (k.u.dot(w_ddot_bias) + k.u_dot.dot(w_dot)) - T(2) * s_dot * k.u_dot) * inv_s;
  return k;
}

// The unit vector pivot -> tip for the projection angles (alpha, beta).
template <typename T>
Vec3<T> TiltDirection(const Vec2<T>& theta) {
  using std::sqrt;
  using std::tan;
  const T a = tan(theta[0]), b = tan(theta[1]);
  return Vec3<T>(b, a, T(1)) / sqrt(T(1) + a * a + b * b);
}

// The projection angles (alpha, beta) of a direction u with u_z > 0.
template <typename T>
Vec2<T> ProjectionAngles(const Vec3<T>& u) {
  using std::atan2;
  return Vec2<T>(atan2(u[1], u[2]), atan2(u[0], u[2]));
}

// The projection angles seen in a frame turned by `yaw` (rad) about z (e.g. the end effector, yaw = q1 + q2),
// from those in the world frame: u_E = Rz(yaw)^T u_W. The inverse is the same call with -yaw.
template <typename T>
Vec2<T> RotateProjectionAngles(const Vec2<T>& theta_W, const T& yaw) {
  using std::cos;
  using std::sin;
  const Vec3<T> u = TiltDirection(theta_W);
  const T c = cos(yaw), s = sin(yaw);
  return ProjectionAngles(Vec3<T>(c * u[0] + s * u[1], -s * u[0] + c * u[1], u[2]));
}

// The full nonlinear 2-dof pendulum on a pivot moving in the horizontal plane with acceleration
// ddp_pivot_W = (x_ddot, y_ddot) (m/s^2): returns (alpha_ddot, beta_ddot), rad/s^2. From Lagrange,
//   U^T (J u_ddot + m c (ddp + g e_z)) = 0.
template <typename T>
Vec2<T> PendulumAcceleration(const PendulumParams& p, double gravity, const Vec2<T>& theta,
                             const Vec2<T>& theta_dot, const Vec2<T>& ddp_pivot_W) {
  const TiltKinematics<T> k = ComputeTiltKinematics(theta, theta_dot);
  const Vec3<T> f =
      T(p.inertia) * k.u_ddot_bias + T(p.mass * p.com) * Vec3<T>(ddp_pivot_W[0], ddp_pivot_W[1], T(gravity));
  const Mat2<T> JUtU = T(p.inertia) * k.U.transpose() * k.U;
  const Vec2<T> rhs = -(k.U.transpose() * f);
  const T det = JUtU(0, 0) * JUtU(1, 1) - JUtU(0, 1) * JUtU(1, 0);
  return Vec2<T>((JUtU(1, 1) * rhs[0] - JUtU(0, 1) * rhs[1]) / det,
                 (-JUtU(1, 0) * rhs[0] + JUtU(0, 0) * rhs[1]) / det);
}

// One planar pendulum (a 1-dof pendulum in a vertical plane) with the pivot accelerating along the plane's
// horizontal axis: angle_ddot = (m c / J) (g sin(angle) - ddp cos(angle)) (the corrected eqs. 5-6).
template <typename T>
T PlanarPendulumAcceleration(const PendulumParams& p, double gravity, const T& angle, const T& ddp) {
  using std::cos;
  using std::sin;
  return T(p.mass * p.com / p.inertia) * (T(gravity) * sin(angle) - ddp * cos(angle));
}

// The 4th-order linear model of one plane (eq. 15), states (angle, angle rate, pivot position, pivot
// velocity) and input the pivot acceleration. With the conventions above it is the same for both planes:
//   yz-plane: X = (alpha, alpha_dot, y, y_dot), input y_ddot;   xz-plane: X = (beta, beta_dot, x, x_dot),
//   input x_ddot. A(1,0) = m c g / J, B(1) = -m c / J (the paper's +m l / (2J) has the opposite angle sign).
struct PlanarLinearModel {
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
};
PlanarLinearModel PlanarPendulumModel(const PendulumParams& p, double gravity);

#define SCARA_DECL_TILTK(T) \
  template TiltKinematics<T> ComputeTiltKinematics<T>(const Vec2<T>&, const Vec2<T>&)
#define SCARA_DECL_PENDACC(T)                                                                             \
  template Vec2<T> PendulumAcceleration<T>(const PendulumParams&, double, const Vec2<T>&, const Vec2<T>&, \
                                           const Vec2<T>&)
SCARA_EXTERN_TEMPLATES(SCARA_DECL_TILTK);
extern SCARA_DECL_TILTK(::scara::StateAutoDiff);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_PENDACC);

}  // namespace scara
