#include "scara/estimation/estimator.h"

#include <cmath>
#include <numbers>

#include <unsupported/Eigen/MatrixFunctions>

#include "scara/common/error.h"
#include "scara/model/arm_kinematics.h"
#include "scara/model/pendulum.h"

namespace scara {

State<double> StateEstimate::AsState() const {
  State<double> x;
  x << q, theta_W, dq, dtheta_W;
  return x;
}

FilteredDifference::FilteredDifference(double cutoff_hz, double sample_period)
    : cutoff_hz_(cutoff_hz),
      gain_(1 - std::exp(-2 * std::numbers::pi * cutoff_hz * sample_period)),
      sample_period_(sample_period) {}

Eigen::Vector2d FilteredDifference::Update(const Eigen::Vector2d& value, double dt) {
  if (!initialised_ || !(dt > 0)) {
    if (!initialised_) rate_.setZero();
    initialised_ = true;
    last_ = value;
    return rate_;
  }
  const double gain = 1 - std::exp(-2 * std::numbers::pi * cutoff_hz_ * dt);
  rate_ += gain * ((value - last_) / dt - rate_);
  last_ = value;
  return rate_;
}

Eigen::Vector2d FilteredDifference::Update(const Eigen::Vector2d& value) {
  if (!initialised_) {
    initialised_ = true;
    last_ = value;
    rate_.setZero();
    return rate_;
  }
  const Eigen::Vector2d raw = (value - last_) / sample_period_;
  last_ = value;
  rate_ += gain_ * (raw - rate_);
  return rate_;
}

PlaneKalmanFilter::PlaneKalmanFilter(const PendulumParams& pendulum, double gravity, double T,
                                     double process_noise, double measurement_noise) {
  const PlanarLinearModel lin = PlanarPendulumModel(pendulum, gravity);
  // Zero-order-hold discretisation of (angle, rate) with the pivot acceleration as input.
  Eigen::Matrix3d aug = Eigen::Matrix3d::Zero();
  aug.topLeftCorner<2, 2>() = lin.A.topLeftCorner<2, 2>();
  aug.topRightCorner<2, 1>() = lin.B.head<2>();
  const Eigen::Matrix3d e = (aug * T).exp();
  Phi_ = e.topLeftCorner<2, 2>();
  Gamma_ = e.topRightCorner<2, 1>();
  // White angular acceleration of spectral density q^2 T (q: its std per sample).
  const double q2 = process_noise * process_noise * T;
  Qd_ << q2 * T * T / 3, q2 * T / 2, q2 * T / 2, q2;
  R_ = measurement_noise * measurement_noise;
  Reset();
}

void PlaneKalmanFilter::Reset() {
  initialised_ = false;
  z_.setZero();
  P_.setZero();
}

Eigen::Vector2d PlaneKalmanFilter::Update(double angle, double pivot_acceleration) {
  if (!initialised_) {
    initialised_ = true;
    z_ << angle, 0.0;
    P_ << R_, 0, 0, 1.0;  // rad^2, (rad/s)^2: the rate is unknown at the start
    return z_;
  }
  z_ = Phi_ * z_ + Gamma_ * pivot_acceleration;
  P_ = Phi_ * P_ * Phi_.transpose() + Qd_;
  const double s = P_(0, 0) + R_;
  const Eigen::Vector2d k = P_.col(0) / s;
  z_ += k * (angle - z_[0]);
  P_ -= k * P_.row(0);
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  return z_;
}

Estimator::Estimator(const EstimationParams& params, const ModelParams& nominal, double sample_period)
    : params_(params),
      nominal_(nominal),
      joint_rate_(params.joint_rate_cutoff, sample_period),
      tilt_rate_(
          params.tilt_rate == EstimationParams::TiltRate::kFilteredDifference ? params.tilt_rate_cutoff : 1.0,
          sample_period),
      kalman_yz_(nominal.pendulum, nominal.gravity, sample_period, std::max(params.process_noise, 1e-9),
                 std::max(params.measurement_noise, 1e-9)),
      kalman_xz_(nominal.pendulum, nominal.gravity, sample_period, std::max(params.process_noise, 1e-9),
                 std::max(params.measurement_noise, 1e-9)) {
  Validate(params, sample_period, "Estimator");
}

void Estimator::Reset() {
  joint_rate_.Reset();
  tilt_rate_.Reset();
  kalman_yz_.Reset();
  kalman_xz_.Reset();
}

StateEstimate Estimator::Update(const Measurement& m, const Eigen::Vector2d& pivot_acceleration_W) {
  StateEstimate e;
  e.t = m.t;
  e.q = m.q_encoder;
  e.dq = joint_rate_.Update(e.q);
  // The Hall sensors turn with the end effector: back into the world frame by -(q1 + q2).
  const Eigen::Vector2d theta_E = m.tilt_E - params_.tilt_offset;
  e.theta_W = RotateProjectionAngles<double>(theta_E, -(e.q[0] + e.q[1]));
  if (params_.tilt_rate == EstimationParams::TiltRate::kFilteredDifference) {
    e.dtheta_W = tilt_rate_.Update(e.theta_W);
  } else {
    const Eigen::Vector2d za = kalman_yz_.Update(e.theta_W[0], pivot_acceleration_W.y());
    const Eigen::Vector2d zb = kalman_xz_.Update(e.theta_W[1], pivot_acceleration_W.x());
    e.theta_W << za[0], zb[0];
    e.dtheta_W << za[1], zb[1];
  }
  const ArmTrig<double> trig(e.q);
  e.p_pivot_W = ForwardKinematics<double>(nominal_.arm, trig);
  e.v_pivot_W = Jacobian<double>(nominal_.arm, trig) * e.dq;
  return e;
}

}  // namespace scara
