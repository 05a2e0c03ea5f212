// Scalar types and fixed-size vector aliases shared by every model.
//
// All kinematics and dynamics are templates on the scalar T. They are explicitly instantiated (in the
// .cc files) for double, for AutoDiff, the ceres::Jet with one derivative per state and control of the
// coupled model, which is what the NMPC differentiates with, and for SecondOrderAutoDiff, which carries the
// Hessian in the same 10 variables too (the NMPC's exact Hessian). Other scalars work too: the definitions
// are in the headers.
#pragma once

#include <ceres/jet.h>
#include <Eigen/Core>

#include "scara/model/second_order_jet.h"

namespace scara {

// Sizes of the coupled arm + pendulum model.
inline constexpr int kNumJoints = 2;    // q1, q2
inline constexpr int kNumDof = 4;       // q1, q2, alpha, beta
inline constexpr int kStateSize = 8;    // the dof and their rates
inline constexpr int kControlSize = 2;  // joint torques

using AutoDiff = ceres::Jet<double, kStateSize + kControlSize>;
// One derivative per state only: the terms of the equations of motion (M, the forces) do not depend on the
// torque, so the NMPC's interval Jacobian differentiates them in the 8 states and the torque's part in double.
using StateAutoDiff = ceres::Jet<double, kStateSize>;
using SecondOrderAutoDiff = SecondOrderJet<kStateSize + kControlSize>;

template <typename T>
using Vec2 = Eigen::Matrix<T, 2, 1>;
template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;
template <typename T>
using Mat2 = Eigen::Matrix<T, 2, 2>;
template <typename T>
using Mat4 = Eigen::Matrix<T, 4, 4>;
// [q1, q2, alpha, beta, dq1, dq2, dalpha, dbeta]: rad and rad/s.
template <typename T>
using State = Eigen::Matrix<T, kStateSize, 1>;

}  // namespace scara

// Declares the explicit instantiations of a function template for the three scalars (the .cc files define
// them with SCARA_INSTANTIATE and SCARA_INSTANTIATE_SECOND_ORDER). DECL is a macro taking the scalar type.
#define SCARA_EXTERN_TEMPLATES(DECL) \
  extern DECL(double);               \
  extern DECL(::scara::AutoDiff);    \
  extern DECL(::scara::SecondOrderAutoDiff)
#define SCARA_INSTANTIATE(DECL) \
  DECL(double);                 \
  DECL(::scara::AutoDiff)
// The SecondOrderAutoDiff instantiations, all in src/model/second_order_instantiations.cc.
#define SCARA_INSTANTIATE_SECOND_ORDER(DECL) DECL(::scara::SecondOrderAutoDiff)
