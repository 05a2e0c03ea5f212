#include "scara/model/arm_dynamics.h"

namespace scara {

SCARA_INSTANTIATE(SCARA_DECL_ARM_M);
SCARA_INSTANTIATE(SCARA_DECL_ARM_V);

}  // namespace scara
