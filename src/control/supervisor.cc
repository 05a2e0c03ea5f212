#include "scara/control/supervisor.h"

#include <algorithm>
#include <cmath>

#include "scara/plant/plant.h"

namespace scara {

SafeStop::SafeStop(const SafeStopParams& params, const ArmParams& arm, const WorkspaceParams& workspace,
                   double sample_period)
    : params_(params), arm_(arm), workspace_(workspace), sample_period_(sample_period) {}

StopReason SafeStop::Check(const Measurement& m, const StateEstimate& e) {
  const SafeStopParams& p = params_;
  StopReason r = StopReason::kNone;
  // Sample periods since the previous reading (1 without a period, or for a reading not later than it).
  const double periods =
      have_last_ && sample_period_ > 0 ? std::max(1.0, std::round((m.t - last_.t) / sample_period_)) : 1.0;
  const bool finite = e.q.allFinite() && e.dq.allFinite() && e.theta_W.allFinite() &&
                      e.dtheta_W.allFinite() && e.p_pivot_W.allFinite() && e.v_pivot_W.allFinite() &&
                      m.q_encoder.allFinite() && m.tilt_E.allFinite();
  if (!finite) {
    r = StopReason::kSensorFault;
  } else if (have_last_ && p.max_joint_step &&
             (m.q_encoder - last_.q_encoder).cwiseAbs().maxCoeff() > periods * *p.max_joint_step) {
    r = StopReason::kSensorFault;
  } else if (have_last_ && p.max_tilt_step &&
             (m.tilt_E - last_.tilt_E).cwiseAbs().maxCoeff() > periods * *p.max_tilt_step) {
    r = StopReason::kSensorFault;
  } else if (p.max_tilt && e.theta_W.cwiseAbs().maxCoeff() > *p.max_tilt) {
    r = StopReason::kTilt;
  } else if (p.joint_limit_margin && ((e.q - arm_.joint_min).minCoeff() < *p.joint_limit_margin ||
                                      (arm_.joint_max - e.q).minCoeff() < *p.joint_limit_margin)) {
    r = StopReason::kJointLimit;
  } else if ((arm_.velocity_limit.array() > 0).all() &&
             (e.dq.cwiseAbs() - arm_.velocity_limit).maxCoeff() > 0) {
    r = StopReason::kVelocityLimit;
  } else if (p.workspace_margin) {
    double violation = 0;
    InWorkspace(workspace_, e.p_pivot_W, &violation);
    if (violation > *p.workspace_margin) r = StopReason::kWorkspace;
  }
  last_ = m;
  have_last_ = true;
  return r;
}

void SafeStop::Begin(StopReason reason, double t) {
  if (reason_ != StopReason::kNone || reason == StopReason::kNone) return;
  reason_ = reason;
  start_ = t;
}

Eigen::Vector2d SafeStop::BrakingTorque(const StateEstimate& e) const {
  if (!e.dq.allFinite()) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d tau = -params_.braking_damping.cwiseProduct(e.dq);
  return tau.cwiseMax(-arm_.torque_limit).cwiseMin(arm_.torque_limit);
}

bool SafeStop::Done(const StateEstimate& e) const {
  if (!braking()) return false;
  if (e.t - start_ >= params_.max_braking_time) return true;
  // The joint rates are estimated (a low-pass on differentiated encoder angles, starting from 0): a rate read
  // right after the stop began is not believed to mean rest.
  if (e.t - start_ < kMinBrakingTime - 1e-9) return false;
  return e.dq.allFinite() && e.dq.cwiseAbs().maxCoeff() < params_.rest_velocity;
}

}  // namespace scara
