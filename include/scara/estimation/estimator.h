// State estimation from one measurement sample (docs/control.md "Estimation"):
//  - joint angles from the motor encoders, joint rates by a filtered difference;
//  - the tilt, measured in the end-effector frame, corrected by its calibrated offset and rotated into the
//    world frame with the yaw q1 + q2;
//  - tilt rates either by a filtered difference of the (quantised) angles, as the paper does, or by a Kalman
//    filter per plane on the model angle_ddot = a angle - b pivot_ddot, driven by the commanded pivot
//    acceleration.
#pragma once

#include <Eigen/Core>

#include "scara/hw/measurement.h"
#include "scara/model/scalar.h"
#include "scara/params/params.h"

namespace scara {

struct StateEstimate {
  double t = 0;                                         // s
  Eigen::Vector2d q = Eigen::Vector2d::Zero();          // rad
  Eigen::Vector2d dq = Eigen::Vector2d::Zero();         // rad/s
  Eigen::Vector2d theta_W = Eigen::Vector2d::Zero();    // (alpha, beta), rad, world frame
  Eigen::Vector2d dtheta_W = Eigen::Vector2d::Zero();   // rad/s
  Eigen::Vector2d p_pivot_W = Eigen::Vector2d::Zero();  // m
  Eigen::Vector2d v_pivot_W = Eigen::Vector2d::Zero();  // m/s
  // (q1, q2, alpha, beta, rates): the coupled model's state.
  State<double> AsState() const;
};

// A first-order low-pass on a discrete difference: rate_k = rate_{k-1} + g (raw_k - rate_{k-1}),
// g = 1 - exp(-2 pi f_c T).
class FilteredDifference {
 public:
  FilteredDifference(double cutoff_hz, double sample_period);
  void Reset() { initialised_ = false; }
  // The next value, one sample period after the last.
  Eigen::Vector2d Update(const Eigen::Vector2d& value);
  // The next value, `dt` s after the last (> 0; the gain for that interval): for readings whose spacing
  // varies, e.g. when a state was lost on a link.
  Eigen::Vector2d Update(const Eigen::Vector2d& value, double dt);

 private:
  double cutoff_hz_, gain_, sample_period_;
  bool initialised_ = false;
  Eigen::Vector2d last_ = Eigen::Vector2d::Zero(), rate_ = Eigen::Vector2d::Zero();
};

// Kalman filter of one plane: state (angle, angle rate), input the pivot acceleration along the plane.
class PlaneKalmanFilter {
 public:
  PlaneKalmanFilter(const PendulumParams& pendulum, double gravity, double sample_period,
                    double process_noise, double measurement_noise);
  void Reset();
  // Predicts with the pivot acceleration applied over the last sample, then corrects with `angle`.
  Eigen::Vector2d Update(double angle, double pivot_acceleration);

 private:
  Eigen::Matrix2d Phi_, Qd_, P_;
  Eigen::Vector2d Gamma_, z_;
  double R_;
  bool initialised_ = false;
};

class Estimator {
 public:
  Estimator(const EstimationParams& params, const ModelParams& nominal, double sample_period);
  void Reset();
  // `pivot_acceleration_W` is the pivot acceleration (m/s^2) commanded over the previous sample (used by the
  // Kalman filter; ignored by the filtered difference).
  StateEstimate Update(const Measurement& m, const Eigen::Vector2d& pivot_acceleration_W);

 private:
  EstimationParams params_;
  ModelParams nominal_;
  FilteredDifference joint_rate_;
  FilteredDifference tilt_rate_;
  PlaneKalmanFilter kalman_yz_, kalman_xz_;  // alpha with y, beta with x
};

}  // namespace scara
