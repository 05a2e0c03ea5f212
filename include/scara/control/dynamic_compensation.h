// Dynamic compensation (paper eq. 13, Fig. 6) and the friction compensation shared by every controller.
//
// RigidBodyCompensation inverts the nominal coupled model: for demanded joint accelerations ddq_s it returns
// the rigid-body torque that produces exactly them at the estimated state, including the pendulum's reaction
// at the pivot (the paper's M~ ddq_s + V~ is the special case of a massless pendulum). FrictionCompensation
// adds the controllers' friction model F~(q, dq) to whatever torque a controller asks for.
#pragma once

#include <memory>

#include "scara/model/coupled_model.h"
#include "scara/model/friction_model.h"

namespace scara {

class RigidBodyCompensation {
 public:
  // kArmOnly is eq. 13 for the arm with the pendulum taken off (identification and Fig. 7 runs): M~ ddq_s + V~.
  enum class Payload { kPendulum, kArmOnly };
  explicit RigidBodyCompensation(const ModelParams& nominal, Payload payload = Payload::kPendulum);
  // tau = A ddq_s + B ddtheta - r_arm with ddtheta from the pendulum rows given ddq_s (N m, joint side).
  Eigen::Vector2d Torque(const State<double>& x, const Eigen::Vector2d& ddq_desired) const;
  const CoupledModel& model() const { return model_; }

 private:
  CoupledModel model_;
  Payload payload_;
};

class FrictionCompensation {
 public:
  explicit FrictionCompensation(std::shared_ptr<const FrictionModel> model);
  // tau + F~(q, dq).
  Eigen::Vector2d Apply(const Eigen::Vector2d& q, const Eigen::Vector2d& dq,
                        const Eigen::Vector2d& tau) const;
  const FrictionModel& model() const { return *model_; }

 private:
  std::shared_ptr<const FrictionModel> model_;
};

// Computed torque for the arm alone (the pendulum taken off), as the identification and Fig. 7 experiments
// drive it along a reference: ddq_s = ddq_ref + 2 w (dq_ref - dq) + w^2 (q_ref - q) (critically damped at w
// rad/s), tau = M~ ddq_s + V~ + F~(q, dq + ddq_s * lookahead). `friction` must outlive the controller.
class ArmTrackingController {
 public:
  ArmTrackingController(const ModelParams& nominal, const FrictionModel& friction, double friction_lookahead,
                        double bandwidth);
  struct Output {
    Eigen::Vector2d ddq_desired;  // rad/s^2
    Eigen::Vector2d tau;          // N m, before the torque limits
  };
  Output Compute(const Eigen::Vector2d& q, const Eigen::Vector2d& dq, const Eigen::Vector2d& q_ref,
                 const Eigen::Vector2d& dq_ref, const Eigen::Vector2d& ddq_ref) const;

 private:
  RigidBodyCompensation rigid_;
  const FrictionModel& friction_;
  double lookahead_, kp_, kd_;
};

// The controllers' friction model from the robot file (none or the polygon).
std::shared_ptr<const FrictionModel> MakeFrictionCompensationModel(const FrictionPolygonParams& params);

}  // namespace scara
