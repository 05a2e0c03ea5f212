// Rigid-body dynamics of the SCARA arm alone (paper eq. 12), derived by Lagrange in docs/model.md:
//   M(q) ddq + V(q, dq) = tau - F(q, dq)
// The arm moves in the horizontal plane, so gravity does no work on it. The rotors' reflected inertia
// n_i^2 Jr_i adds to M_ii (the gyroscopic cross term n_2 Jr_2 of a rotor riding on link 1, 6.8e-4 kg m^2, is
// neglected as in the usual reduced model of geared arms; see docs/model.md section 3).
#pragma once

#include <cmath>

#include "scara/model/arm_kinematics.h"
#include "scara/model/scalar.h"
#include "scara/params/params.h"

namespace scara {

// Whether the motor rotors' reflected inertia is part of the link-side mass matrix. The rigid model includes
// it; a two-mass elastic joint model keeps the rotors on the motor side of the spring instead.
enum class RotorInertia { kIncluded, kExcluded };

// M(q), kg m^2, symmetric positive definite.
template <typename T>
Mat2<T> ArmMassMatrix(const ArmParams& arm, const ArmTrig<T>& t,
                      RotorInertia rotor = RotorInertia::kIncluded) {
  const LinkParams& a = arm.link[0];
  const LinkParams& b = arm.link[1];
  const double h0 = b.mass * a.length * b.com;  // kg m^2
  const T c2 = t.c2;
  const double m22 = b.inertia + b.mass * b.com * b.com;
  const double m11 = a.inertia + a.mass * a.com * a.com + m22 + b.mass * a.length * a.length;
  Mat2<T> M;
  M(0, 0) = T(m11) + T(2 * h0) * c2;
  M(0, 1) = T(m22) + T(h0) * c2;
  M(1, 0) = M(0, 1);
  M(1, 1) = T(m22);
  if (rotor == RotorInertia::kIncluded) {
    const Eigen::Vector2d r = arm.ReflectedRotorInertia();
    M(0, 0) += T(r[0]);
    M(1, 1) += T(r[1]);
  }
  return M;
}
template <typename T>
Mat2<T> ArmMassMatrix(const ArmParams& arm, const Vec2<T>& q, RotorInertia rotor = RotorInertia::kIncluded) {
  return ArmMassMatrix(arm, ArmTrig<T>(q), rotor);
}

// V(q, dq): Coriolis and centrifugal torques, N m.
template <typename T>
Vec2<T> ArmCoriolis(const ArmParams& arm, const ArmTrig<T>& t, const Vec2<T>& dq) {
  const T h = T(arm.link[1].mass * arm.link[0].length * arm.link[1].com) * t.s2;
  return Vec2<T>(-h * (T(2) * dq[0] * dq[1] + dq[1] * dq[1]), h * dq[0] * dq[0]);
}
template <typename T>
Vec2<T> ArmCoriolis(const ArmParams& arm, const Vec2<T>& q, const Vec2<T>& dq) {
  return ArmCoriolis(arm, ArmTrig<T>(q), dq);
}

}  // namespace scara
