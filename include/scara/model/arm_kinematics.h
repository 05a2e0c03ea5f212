// Kinematics of the two-joint SCARA arm in the horizontal plane (paper eqs. 9-11).
//
// World frame W: origin on joint 1's axis at the height of the pivot, z up. q1 is measured from the x axis,
// q2 from link 1; both positive counter-clockwise seen from above. The pivot (end effector) is at
//   p_pivot_W = (l1 cos q1 + l2 cos(q1 + q2),  l1 sin q1 + l2 sin(q1 + q2)).
#pragma once

#include <cmath>

#include "scara/common/error.h"
#include "scara/model/scalar.h"
#include "scara/params/params.h"

namespace scara {

// Which of the two inverse-kinematics solutions: q2 > 0 (elbow left, counter-clockwise) or q2 < 0.
enum class Elbow { kPositive, kNegative };

// The sines and cosines every kinematic and dynamic term of the arm is made of, computed once per q.
template <typename T>
struct ArmTrig {
  ArmTrig() = default;
  explicit ArmTrig(const Vec2<T>& q) {
    using std::cos;
    using std::sin;
    s1 = sin(q[0]);
    c1 = cos(q[0]);
    s2 = sin(q[1]);
    c2 = cos(q[1]);
    s12 = s1 * c2 + c1 * s2;  // sin(q1 + q2)
    c12 = c1 * c2 - s1 * s2;  // cos(q1 + q2)
  }
  T s1, c1, s2, c2, s12, c12;
};

// Pivot position (x, y) in the world frame, m (eqs. 9-10).
template <typename T>
Vec2<T> ForwardKinematics(const ArmParams& arm, const ArmTrig<T>& t) {
  const T l1(arm.link[0].length), l2(arm.link[1].length);
  return Vec2<T>(l1 * t.c1 + l2 * t.c12, l1 * t.s1 + l2 * t.s12);
}
template <typename T>
Vec2<T> ForwardKinematics(const ArmParams& arm, const Vec2<T>& q) {
  return ForwardKinematics(arm, ArmTrig<T>(q));
}

// d p_pivot_W / d q, m/rad.
template <typename T>
Mat2<T> Jacobian(const ArmParams& arm, const ArmTrig<T>& t) {
  const T l1(arm.link[0].length), l2(arm.link[1].length);
  Mat2<T> J;
  J << -l1 * t.s1 - l2 * t.s12, -l2 * t.s12,  //
      l1 * t.c1 + l2 * t.c12, l2 * t.c12;
  return J;
}
template <typename T>
Mat2<T> Jacobian(const ArmParams& arm, const Vec2<T>& q) {
  return Jacobian(arm, ArmTrig<T>(q));
}

// (d/dt J) dq: the velocity part of the pivot acceleration, m/s^2.
template <typename T>
Vec2<T> JacobianDotTimesQdot(const ArmParams& arm, const ArmTrig<T>& t, const Vec2<T>& dq) {
  const T l1(arm.link[0].length), l2(arm.link[1].length);
  const T w1 = dq[0], w12 = dq[0] + dq[1];
  return Vec2<T>(-l1 * t.c1 * w1 * w1 - l2 * t.c12 * w12 * w12,
                 -l1 * t.s1 * w1 * w1 - l2 * t.s12 * w12 * w12);
}
template <typename T>
Vec2<T> JacobianDotTimesQdot(const ArmParams& arm, const Vec2<T>& q, const Vec2<T>& dq) {
  return JacobianDotTimesQdot(arm, ArmTrig<T>(q), dq);
}

// Eq. 11: the joint accelerations that give the pivot acceleration ddp (m/s^2), ddq = J^-1 (ddp - Jdot dq).
// Throws scara::Error at the elbow singularity (sin q2 = 0), where no such ddq exists in general.
template <typename T>
Vec2<T> InverseAccelerationKinematics(const ArmParams& arm, const Vec2<T>& q, const Vec2<T>& dq,
                                      const Vec2<T>& ddp) {
  using std::abs;
  using std::sin;
  const Mat2<T> J = Jacobian(arm, q);
  const T det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);  // = l1 l2 sin q2
  SCARA_THROW_UNLESS(abs(sin(q[1])) > T(1e-9),
                     "InverseAccelerationKinematics: the arm is stretched or folded (sin q2 = 0), no unique "
                     "joint acceleration exists");
  const Vec2<T> rhs = ddp - JacobianDotTimesQdot(arm, q, dq);
  return Vec2<T>((J(1, 1) * rhs[0] - J(0, 1) * rhs[1]) / det, (-J(1, 0) * rhs[0] + J(0, 0) * rhs[1]) / det);
}

// Joint angles (rad) that put the pivot at p_pivot_W (m), with the chosen elbow; q1 in (-pi, pi]. Throws
// scara::Error when the point is outside the reach annulus |l1 - l2| <= |p| <= l1 + l2.
template <typename T>
Vec2<T> InverseKinematics(const ArmParams& arm, const Vec2<T>& p_pivot_W, Elbow elbow) {
  using ceres::isfinite;
  using std::atan2;
  using std::isfinite;
  using std::sqrt;
  const double l1 = arm.link[0].length, l2 = arm.link[1].length;
  const T r2 = p_pivot_W.squaredNorm();
  const T r = sqrt(r2);
  SCARA_THROW_UNLESS(isfinite(p_pivot_W[0]) && isfinite(p_pivot_W[1]),
                     "InverseKinematics: the target is not finite");
  SCARA_THROW_UNLESS(r <= T(l1 + l2 + 1e-12) && r >= T(std::fabs(l1 - l2) - 1e-12),
                     "InverseKinematics: the pivot target at distance "
                         << r << " m is outside the reach [" << std::fabs(l1 - l2) << ", " << l1 + l2
                         << "] m");
  T c2 = (r2 - T(l1 * l1 + l2 * l2)) / T(2 * l1 * l2);
  if (c2 > T(1)) c2 = T(1);
  if (c2 < T(-1)) c2 = T(-1);
  const T s2 = T(elbow == Elbow::kPositive ? 1.0 : -1.0) * sqrt(T(1) - c2 * c2);
  const T q2 = atan2(s2, c2);
  T q1 = atan2(p_pivot_W[1], p_pivot_W[0]) - atan2(T(l2) * s2, T(l1) + T(l2) * c2);
  if (q1 > T(M_PI)) q1 -= T(2 * M_PI);
  if (q1 <= T(-M_PI)) q1 += T(2 * M_PI);
  return Vec2<T>(q1, q2);
}

#define SCARA_DECL_IKA(T)                                                                             \
  template Vec2<T> InverseAccelerationKinematics<T>(const ArmParams&, const Vec2<T>&, const Vec2<T>&, \
                                                    const Vec2<T>&)
#define SCARA_DECL_IK(T) template Vec2<T> InverseKinematics<T>(const ArmParams&, const Vec2<T>&, Elbow)
SCARA_EXTERN_TEMPLATES(SCARA_DECL_IKA);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_IK);

}  // namespace scara
