#include "scara/model/arm_kinematics.h"

#include <algorithm>
#include <cmath>

namespace scara {

SCARA_INSTANTIATE(SCARA_DECL_IKA);
SCARA_INSTANTIATE(SCARA_DECL_IK);

}  // namespace scara
