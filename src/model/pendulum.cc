#include "scara/model/pendulum.h"

namespace scara {

SCARA_INSTANTIATE(SCARA_DECL_TILTK);
SCARA_DECL_TILTK(::scara::StateAutoDiff);
SCARA_INSTANTIATE(SCARA_DECL_PENDACC);

PlanarLinearModel PlanarPendulumModel(const PendulumParams& p, double gravity) {
  PlanarLinearModel m;
  m.A.setZero();
  m.A(0, 1) = 1;
  m.A(1, 0) = p.mass * p.com * gravity / p.inertia;
  m.A(2, 3) = 1;
  m.B << 0, -p.mass * p.com / p.inertia, 0, 1;
  return m;
}

}  // namespace scara
