// The full coupled model: SCARA arm + free-standing 2-dof pendulum, 4 dof, 8 states (docs/model.md).
//
// Generalised coordinates Q = (q1, q2, alpha, beta); state x = (Q, dQ); input the net joint torque acting on
// the links, tau_net = tau - F(q, dq) (joint side, N m). From the Lagrangian
//   L = 1/2 dq^T M_arm(q) dq + 1/2 m |dp|^2 + m c dp . du + 1/2 J |du|^2 - m g c u_z
// the equations of motion are
//   (M_arm + m Jp^T Jp) ddq + m c Jp^T U ddtheta = tau_net - V_arm - Jp^T m (Jdot dq + c u_ddot_bias)
//   m c U^T Jp ddq      + J U^T U ddtheta      = -U^T (J u_ddot_bias + m c Jdot dq + m g c e_z)
// i.e. M(Q) ddQ = rhs with M symmetric positive definite. The pendulum's reaction on the arm is the term
// -Jp^T (horizontal part of the pivot force).
//
// As in Pinocchio's Model/Data, a CoupledModel is constant after construction and shared by the plant, the
// controllers and the NMPC; the intermediate terms of one evaluation live in a CoupledData workspace that the
// caller owns, so one evaluation serves the accelerations, the contact force and the pivot position.
#pragma once

#include "scara/model/arm_dynamics.h"
#include "scara/model/arm_kinematics.h"
#include "scara/model/pendulum.h"
#include "scara/model/scalar.h"
#include "scara/params/params.h"

namespace scara {

// The terms of M(Q) ddQ = rhs_without_torque + (tau_net, 0, 0) at one state.
template <typename T>
struct CoupledData {
  ArmTrig<T> trig;             // sines and cosines of q
  Mat2<T> Jp;                  // pivot Jacobian, m/rad
  Vec2<T> jdot_dq;             // (d/dt Jp) dq, m/s^2
  TiltKinematics<T> tilt;      // u, U, du, u_ddot_bias
  Mat4<T> M;                   // mass matrix
  Vec4<T> rhs_without_torque;  // generalised forces without the joint torques
};

class CoupledModel {
 public:
  // Validates `params` (scara::Error on physically impossible values).
  explicit CoupledModel(const ModelParams& params, RotorInertia rotor = RotorInertia::kIncluded);

  const ModelParams& params() const { return params_; }
  RotorInertia rotor_inertia() const { return rotor_; }

  // Fills `data` with the terms of the equations of motion at x.
  template <typename T>
  void Compute(const State<T>& x, CoupledData<T>* data) const;

  // Solves M ddQ = b with the mass matrix in `data` (by its 2x2 block structure).
  template <typename T>
  static Vec4<T> SolveMassMatrix(const CoupledData<T>& data, const Vec4<T>& b);

  // ddQ from computed terms and the net joint torque tau_net (N m).
  template <typename T>
  static Vec4<T> Accelerations(const CoupledData<T>& data, const Vec2<T>& tau_net);

  // ddQ = (ddq1, ddq2, ddalpha, ddbeta) at x for the net joint torque tau_net (N m).
  template <typename T>
  Vec4<T> Accelerations(const State<T>& x, const Vec2<T>& tau_net) const;

  // dx/dt = (dQ, ddQ).
  template <typename T>
  State<T> Derivative(const State<T>& x, const Vec2<T>& tau_net) const;

  // M(Q), kg m^2 (pendulum rows in kg m^2 per rad as well).
  template <typename T>
  Mat4<T> MassMatrix(const State<T>& x) const;

  // The force the pivot exerts on the pendulum in the world frame (N), given the accelerations ddQ:
  // m (ddp + c u_ddot + g e_z). The arm feels the opposite of its horizontal part.
  template <typename T>
  Vec3<T> PivotForce(const CoupledData<T>& data, const Vec4<T>& ddQ) const;
  // Its component against gravity: what the notch pushes with. The pendulum jumps out of the notch when it
  // would turn negative.
  template <typename T>
  T NormalForce(const CoupledData<T>& data, const Vec4<T>& ddQ) const;

  double KineticEnergy(const State<double>& x) const;    // J
  double PotentialEnergy(const State<double>& x) const;  // J, zero with the pendulum's COM at pivot height
  double Energy(const State<double>& x) const { return KineticEnergy(x) + PotentialEnergy(x); }

 private:
  ModelParams params_;
  RotorInertia rotor_;
};

#define SCARA_DECL_CM_COMPUTE(T) \
  template void CoupledModel::Compute<T>(const State<T>&, CoupledData<T>*) const
#define SCARA_DECL_CM_SOLVE(T) \
  template Vec4<T> CoupledModel::SolveMassMatrix<T>(const CoupledData<T>&, const Vec4<T>&)
#define SCARA_DECL_CM_ACCD(T) \
  template Vec4<T> CoupledModel::Accelerations<T>(const CoupledData<T>&, const Vec2<T>&)
#define SCARA_DECL_CM_ACC(T) \
  template Vec4<T> CoupledModel::Accelerations<T>(const State<T>&, const Vec2<T>&) const
#define SCARA_DECL_CM_DER(T) \
  template State<T> CoupledModel::Derivative<T>(const State<T>&, const Vec2<T>&) const
#define SCARA_DECL_CM_M(T) template Mat4<T> CoupledModel::MassMatrix<T>(const State<T>&) const
#define SCARA_DECL_CM_PF(T) \
  template Vec3<T> CoupledModel::PivotForce<T>(const CoupledData<T>&, const Vec4<T>&) const
#define SCARA_DECL_CM_NF(T) \
  template T CoupledModel::NormalForce<T>(const CoupledData<T>&, const Vec4<T>&) const
SCARA_EXTERN_TEMPLATES(SCARA_DECL_CM_COMPUTE);
extern SCARA_DECL_CM_COMPUTE(::scara::StateAutoDiff);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_CM_SOLVE);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_CM_ACCD);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_CM_ACC);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_CM_DER);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_CM_M);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_CM_PF);
SCARA_EXTERN_TEMPLATES(SCARA_DECL_CM_NF);

}  // namespace scara
