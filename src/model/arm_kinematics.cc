#include "scara/model/arm_kinematics.h"

#include <algorithm>
#include <cmath>

namespace scara {

SCARA_INSTANTIATE(SCARA_DECL_IKA);

Eigen::Vector2d InverseKinematics(const ArmParams& arm, const Eigen::Vector2d& p_pivot_W, Elbow elbow) {
  const double l1 = arm.link[0].length, l2 = arm.link[1].length;
  const double r2 = p_pivot_W.squaredNorm();
  const double r = std::sqrt(r2);
  SCARA_THROW_UNLESS(p_pivot_W.allFinite(), "InverseKinematics: the target is not finite");
  SCARA_THROW_UNLESS(r <= l1 + l2 + 1e-12 && r >= std::fabs(l1 - l2) - 1e-12,
                     "InverseKinematics: the pivot target ("
                         << p_pivot_W.x() << ", " << p_pivot_W.y() << ") m at distance " << r
                         << " m is outside the reach [" << std::fabs(l1 - l2) << ", " << l1 + l2 << "] m");
  const double c2 = std::clamp((r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0);
  const double s2 = (elbow == Elbow::kPositive ? 1.0 : -1.0) * std::sqrt(1 - c2 * c2);
  const double q2 = std::atan2(s2, c2);
  const double q1 = std::atan2(p_pivot_W.y(), p_pivot_W.x()) - std::atan2(l2 * s2, l1 + l2 * c2);
  // Wrap q1 into (-pi, pi].
  return Eigen::Vector2d(std::remainder(q1, 2 * M_PI), q2);
}

}  // namespace scara
