#include "scara/ident/arm_session.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "scara/model/arm_dynamics.h"

namespace scara {

namespace {

// The safe stop's triggers without the pendulum: the tilt readings are ignored, and the pivot has no
// workspace to keep while the arm is identified.
SafeStopParams ArmOnly(SafeStopParams p) {
  p.max_tilt.reset();
  p.max_tilt_step.reset();
  p.workspace_margin.reset();
  return p;
}

// Minimum-jerk profile s(u) = 10 u^3 - 15 u^4 + 6 u^5 on u in [0, 1]: its peak slope and peak curvature.
constexpr double kPeakSlope = 1.875;
constexpr double kPeakCurvature = 5.773502691896258;  // 10 / sqrt(3)

std::string Pose(const Eigen::Vector2d& q) {
  std::ostringstream s;
  s.precision(4);
  s << "(" << q[0] << ", " << q[1] << ") rad";
  return s.str();
}

}  // namespace

ArmSession::ArmSession(RobotInterface& robot, const RobotFile& robot_file, const ArmSessionParams& params)
    : robot_(robot),
      arm_(robot_file.model.arm),
      params_(params),
      stop_params_(ArmOnly(robot_file.control.safe_stop)),
      safe_stop_(stop_params_, robot_file.model.arm, robot_file.workspace, robot.sample_period()),
      joint_rate_(robot_file.control.estimation.joint_rate_cutoff, robot.sample_period()) {
  SCARA_THROW_UNLESS((params.stiffness.array() > 0).all() && (params.damping.array() > 0).all(),
                     "ArmSession: the position controller's stiffness and damping must be > 0");
  SCARA_THROW_UNLESS(params.move_speed > 0 && params.move_acceleration > 0,
                     "ArmSession: the move speed and acceleration must be > 0, got "
                         << params.move_speed << " rad/s, " << params.move_acceleration << " rad/s^2");
  SCARA_THROW_UNLESS(params.rest_velocity > 0 && params.rest_time >= 0 && params.max_settle_time > 0 &&
                         params.position_tolerance > 0,
                     "ArmSession: the rest velocity, settle time and position tolerance must be > 0");
}

const ArmSample& ArmSession::Read() {
  SCARA_THROW_UNLESS(answered_, "ArmSession: Read() twice without answering the sample (Write)");
  const Measurement m = robot_.Read();
  answered_ = false;
  const double T = robot_.sample_period();
  sample_.previous_command_applied =
      have_sample_ && std::fabs(m.t - sample_.t - T) < 0.5 * T && robot_.previous_command_applied();
  // The joint rates over the robot's own time stamps: a state lost on the link leaves a gap of several sample
  // periods that a fixed period would read as speed.
  sample_.dq = joint_rate_.Update(m.q_encoder, have_sample_ ? m.t - sample_.t : 0.0);
  sample_.t = m.t;
  sample_.q = m.q_encoder;
  sample_.measurement = m;
  have_sample_ = true;
  if (safe_stop_.braking()) return sample_;  // Stop() reads on its own terms
  if (params_.interrupt && params_.interrupt->load()) Stop(StopReason::kInterrupted, "interrupted");
  if (robot_.safe_torque_off()) {
    // The robot's own stop: its drives are off already, so there is nothing to brake.
    robot_.TorqueOff();
    answered_ = true;
    std::ostringstream message;
    message.precision(4);
    message << "identification stopped during " << run_ << " at t = " << m.t
            << " s: robot_stopped, the robot reports safe torque off (its watchdog or a limit); the drives are "
               "off";
    throw IdentificationStopped(StopReason::kRobotStopped, m.t, run_, message.str());
  }
  StateEstimate e;
  e.t = m.t;
  e.q = sample_.q;
  e.dq = sample_.dq;
  const StopReason reason = safe_stop_.Check(m, e);
  if (reason != StopReason::kNone) {
    std::ostringstream why;
    why.precision(4);
    why << "q = " << Pose(sample_.q) << ", dq = (" << sample_.dq[0] << ", " << sample_.dq[1] << ") rad/s";
    Stop(reason, why.str());
  }
  return sample_;
}

void ArmSession::Write(const Eigen::Vector2d& tau) {
  SCARA_THROW_UNLESS(!answered_, "ArmSession: Write() without a sample read (Read)");
  SCARA_THROW_UNLESS(tau.allFinite(), "ArmSession: a non-finite torque for the sample at t = " << sample_.t << " s");
  robot_.Write(tau.cwiseMax(-arm_.torque_limit).cwiseMin(arm_.torque_limit));
  answered_ = true;
}

void ArmSession::TorqueOff() {
  if (answered_) {
    robot_.Read();
    answered_ = false;
  }
  robot_.TorqueOff();
  answered_ = true;
}

Eigen::Vector2d ArmSession::PositionTorque(const ArmSample& s, const Eigen::Vector2d& q_target,
                                           const Eigen::Vector2d& dq_target) const {
  return params_.stiffness.cwiseProduct(q_target - s.q) + params_.damping.cwiseProduct(dq_target - s.dq);
}

double ArmSession::MoveDuration(const Eigen::Vector2d& q_from, const Eigen::Vector2d& q_to) const {
  double d = 0;
  for (int j = 0; j < 2; ++j) {
    const double dist = std::fabs(q_to[j] - q_from[j]);
    // Half the velocity limit at most, so that the rate watch keeps its distance.
    const double speed = std::min(params_.move_speed, 0.5 * arm_.velocity_limit[j]);
    d = std::max({d, kPeakSlope * dist / speed,
                  std::sqrt(kPeakCurvature * dist / params_.move_acceleration)});
  }
  return d + params_.rest_time;
}

void ArmSession::MoveTo(const Eigen::Vector2d& q_target) {
  const double margin = stop_params_.joint_limit_margin.value_or(0.0);
  SCARA_THROW_UNLESS(q_target.allFinite() && (q_target - arm_.joint_min).minCoeff() > margin &&
                         (arm_.joint_max - q_target).minCoeff() > margin,
                     "ArmSession::MoveTo: the target " << Pose(q_target)
                                                       << " must lie inside the joint range less the safe "
                                                          "stop's joint_limit_margin ("
                                                       << margin << " rad)");
  const ArmSample start = Read();
  const Eigen::Vector2d q0 = start.q, delta = q_target - q0;
  const double duration = std::max(MoveDuration(q0, q_target) - params_.rest_time, sample_period());
  const double t0 = start.t;
  for (bool first = true;; first = false) {
    const ArmSample& s = first ? start : Read();
    const double u = std::clamp((s.t - t0) / duration, 0.0, 1.0);
    const double pos = u * u * u * (10 + u * (-15 + 6 * u));
    const double vel = 30 * u * u * (1 - u) * (1 - u) / duration;
    Write(PositionTorque(s, q0 + delta * pos, delta * vel));
    if (u >= 1.0) break;
  }
  if (!WaitForRest(q_target, sample_.t + params_.max_settle_time) ||
      (sample_.q - q_target).cwiseAbs().maxCoeff() > params_.position_tolerance) {
    std::ostringstream why;
    why << "the move to " << Pose(q_target) << " did not come to rest within " << params_.position_tolerance
        << " rad of it in " << params_.max_settle_time << " s (at " << Pose(sample_.q) << ")";
    Read();
    Stop(StopReason::kControllerFault, why.str());
  }
}

void ArmSession::Brake() {
  const double T = sample_period();
  for (;;) {
    const ArmSample& s = Read();
    if (s.dq.cwiseAbs().maxCoeff() < params_.rest_velocity) {
      Write(PositionTorque(s, s.q));
      break;
    }
    const Eigen::Vector2d m = ArmMassMatrix<double>(arm_, Vec2<double>(s.q)).diagonal();
    const Eigen::Vector2d limit = params_.braking_torque_fraction * arm_.torque_limit;
    Write((-0.25 / T * m.cwiseProduct(s.dq)).cwiseMax(-limit).cwiseMin(limit));
  }
  const Eigen::Vector2d q_hold = sample_.q;
  if (!WaitForRest(q_hold, sample_.t + params_.max_settle_time)) {
    Read();
    Stop(StopReason::kControllerFault, "the arm did not come to rest after braking");
  }
}

double ArmSession::StoppingDistance(const ArmSample& s, int joint) const {
  const double m = ArmMassMatrix<double>(arm_, Vec2<double>(s.q))(joint, joint);
  const double deceleration = params_.braking_torque_fraction * arm_.torque_limit[joint] / m;  // rad/s^2
  const double v = std::fabs(s.dq[joint]);
  // The filtered rate lags by about 1 / (2 pi f_c), and the rate loop needs a few samples to saturate.
  const double lag = 5 * sample_period();
  return v * v / (2 * deceleration) + v * lag;
}

bool ArmSession::WaitForRest(const Eigen::Vector2d& q_hold, double deadline) {
  double rest_since = -1;
  for (;;) {
    const ArmSample& s = Read();
    Write(PositionTorque(s, q_hold));
    if (s.dq.cwiseAbs().maxCoeff() < params_.rest_velocity) {
      if (rest_since < 0) rest_since = s.t;
      if (s.t - rest_since >= params_.rest_time - 1e-9) return true;
    } else {
      rest_since = -1;
    }
    if (s.t >= deadline) return false;
  }
}

void ArmSession::Stop(StopReason reason, const std::string& why) {
  const double t = sample_.t;
  safe_stop_.Begin(reason, t);
  for (bool first = true;; first = false) {
    const ArmSample& s = first ? sample_ : Read();
    StateEstimate e;
    e.t = s.t;
    e.dq = s.dq;
    if (!first && safe_stop_.Done(e)) break;
    Write(safe_stop_.BrakingTorque(e));
  }
  robot_.TorqueOff();
  answered_ = true;
  std::ostringstream message;
  message.precision(4);
  message << "identification stopped during " << run_ << " at t = " << t << " s: " << ToString(reason) << ", "
          << why << "; the arm braked to rest and the drives are off";
  throw IdentificationStopped(reason, t, run_, message.str());
}

}  // namespace scara
