#include "scara/plant/sensors.h"

#include <cmath>
#include <numbers>

#include "scara/model/pendulum.h"

namespace scara {

Sensors::Sensors(const PlantParams& params, std::uint64_t seed) : tilt_(params.tilt_sensor), rng_(seed) {
  for (int j = 0; j < 2; ++j) {
    const double cpr = params.joint_encoder.counts_per_rev[j];
    joint_resolution_[j] = cpr > 0 ? 2 * std::numbers::pi / (cpr * params.model.arm.gear_ratio[j]) : 0.0;
  }
  tilt_resolution_ = tilt_.quantization;
}

Measurement Sensors::Sample(double t, const Eigen::Vector2d& motor_angle, const Eigen::Vector2d& link_angle,
                            const Eigen::Vector2d& theta_W) {
  Measurement r;
  r.t = t;
  for (int j = 0; j < 2; ++j) {
    if (joint_resolution_[j] > 0) {
      // An incremental encoder counts whole increments: floor.
      r.joint_counts[j] = static_cast<std::int64_t>(std::floor(motor_angle[j] / joint_resolution_[j]));
      r.q_encoder[j] = static_cast<double>(r.joint_counts[j]) * joint_resolution_[j];
    } else {
      r.joint_counts[j] = 0;
      r.q_encoder[j] = motor_angle[j];
    }
  }
  const double yaw = link_angle[0] + link_angle[1];  // the end-effector frame turns with q1 + q2
  const Eigen::Vector2d theta_E = RotateProjectionAngles<double>(theta_W, yaw);
  for (int i = 0; i < 2; ++i) {
    double v = theta_E[i] + tilt_.offset[i];
    if (tilt_.noise_std > 0) v += tilt_.noise_std * normal_(rng_);
    if (tilt_resolution_ > 0) {
      // The Hall converter and the pendulum encoder both round to the nearest code.
      r.tilt_counts[i] = static_cast<std::int64_t>(std::llround(v / tilt_resolution_));
      r.tilt_E[i] = static_cast<double>(r.tilt_counts[i]) * tilt_resolution_;
    } else {
      r.tilt_counts[i] = 0;
      r.tilt_E[i] = v;
    }
  }
  return r;
}

}  // namespace scara
