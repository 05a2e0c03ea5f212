#include "scara/model/friction_model.h"

#include <cmath>
#include <numbers>

#include "scara/common/error.h"

namespace scara {

PolygonFriction::PolygonFriction(const std::array<Joint, 2>& joints, const std::string& where)
    : joints_(joints) {
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < kPoints; ++i) {
      SCARA_THROW_UNLESS(std::isfinite(joints[j].velocity[i]) && std::isfinite(joints[j].torque[i]),
                         where << ": joint " << j + 1 << " breakpoint " << i << " is not finite");
      SCARA_THROW_UNLESS(i == 0 || joints[j].velocity[i] > joints[j].velocity[i - 1],
                         where << ": joint " << j + 1 << " breakpoint velocities must increase strictly, got "
                               << joints[j].velocity[i - 1] << " then " << joints[j].velocity[i] << " rad/s");
    }
  }
}

double PolygonFriction::Evaluate(const Joint& joint, double v) {
  int s = 0;  // the segment [s, s+1] holding v (outer segments extended)
  while (s < kSegments - 1 && v > joint.velocity[s + 1]) ++s;
  const double v0 = joint.velocity[s], v1 = joint.velocity[s + 1];
  const double w = (v - v0) / (v1 - v0);
  return (1 - w) * joint.torque[s] + w * joint.torque[s + 1];
}

Eigen::Vector2d PolygonFriction::Torque(const Eigen::Vector2d& /*q*/, const Eigen::Vector2d& dq) const {
  return {Evaluate(joints_[0], dq[0]), Evaluate(joints_[1], dq[1])};
}

SteadyStateFriction::SteadyStateFriction(const FrictionLawParams& params) : params_(params) {}

double SteadyStateFriction::Breakaway(int j, double q) const {
  if (!params_.enabled) return 0;
  const FrictionLawParams& p = params_;
  return p.coulomb[j] + p.ripple_amplitude[j] * std::sin(2 * std::numbers::pi * q / p.ripple_period[j]) +
         p.stribeck_torque[j];
}

double SteadyStateFriction::Sliding(int j, double q, double v, double direction) const {
  return SlidingInDirection(j, q, v, v > 0 ? 1.0 : (v < 0 ? -1.0 : direction));
}

double SteadyStateFriction::SlidingInDirection(int j, double q, double v, double sign) const {
  if (!params_.enabled) return 0;
  const FrictionLawParams& p = params_;
  const double x = v / p.stribeck_velocity[j];
  const double level = p.coulomb[j] +
                       p.ripple_amplitude[j] * std::sin(2 * std::numbers::pi * q / p.ripple_period[j]) +
                       p.stribeck_torque[j] * std::exp(-x * x);
  return sign * level + p.viscous[j] * v;
}

Eigen::Vector2d SteadyStateFriction::Torque(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const {
  return {Sliding(0, q[0], dq[0], 0), Sliding(1, q[1], dq[1], 0)};
}

}  // namespace scara
