// The paper's decoupled LQR (section 4.3): per plane the 4th-order model of eq. 15, a discrete-time LQR at
// the sample period; its output, the desired pivot acceleration toward the set point, goes through the
// inverse acceleration kinematics (eq. 11) and the dynamic compensation (eq. 13).
//   yz-plane: X = (alpha, dalpha, y, dy) -> y_ddot_s = K (X0 - X)
//   xz-plane: X = (beta,  dbeta,  x, dx) -> x_ddot_s = K (X0 - X)
// With the conventions of docs/model.md both planes have the same model and therefore the same gain.
#pragma once

#include <Eigen/Core>

#include "scara/control/controller.h"
#include "scara/control/dynamic_compensation.h"
#include "scara/common/riccati.h"
#include "scara/model/pendulum.h"

namespace scara {

// The design of one plane (`scara-balance lqr`; both planes have the same model, weights and gain):
// X' = A X + B u, J = sum X^T diag(q) X + r u^2 at the sample period, u = K (X0 - X).
struct LqrDesign {
  double sample_period = 0;  // s
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d B = Eigen::Vector4d::Zero();
  Eigen::Vector4d q = Eigen::Vector4d::Zero();
  double r = 0;
  Eigen::RowVector4d K = Eigen::RowVector4d::Zero();
  Eigen::Vector4d closed_loop_pole_moduli = Eigen::Vector4d::Zero();  // |eig(Phi - Gamma K)|
};

class LqrController final : public Controller {
 public:
  LqrController(const ModelParams& nominal, const LqrParams& weights, double sample_period);

  std::string Name() const override { return "lqr"; }
  ControlOutput Compute(const StateEstimate& estimate, const Setpoint& setpoint) override;

  // The pivot acceleration (m/s^2) of the two planes: (x_ddot_s, y_ddot_s).
  Eigen::Vector2d PivotAcceleration(const StateEstimate& estimate, const Setpoint& setpoint) const;

  const PlanarLinearModel& plane_model() const { return plane_; }
  const DiscreteSystem& discrete_model() const { return discrete_; }
  const DiscreteLqr& lqr() const { return lqr_; }
  // K (1 x 4) of u = K (X0 - X).
  Eigen::RowVector4d gain() const { return lqr_.K.row(0); }
  const LqrParams& weights() const { return weights_; }
  double sample_period() const { return sample_period_; }
  LqrDesign Design() const;

 private:
  ModelParams nominal_;
  LqrParams weights_;
  double sample_period_;
  PlanarLinearModel plane_;
  DiscreteSystem discrete_;
  DiscreteLqr lqr_;
  RigidBodyCompensation compensation_;
};

}  // namespace scara
