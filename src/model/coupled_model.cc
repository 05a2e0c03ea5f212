#include "scara/model/coupled_model.h"

#include "coupled_model_impl.h"

namespace scara {

CoupledModel::CoupledModel(const ModelParams& params, RotorInertia rotor) : params_(params), rotor_(rotor) {
  Validate(params_, "CoupledModel");
}

double CoupledModel::KineticEnergy(const State<double>& x) const {
  const Vec4<double> v = x.tail<4>();
  return 0.5 * v.dot(MassMatrix(x) * v);
}

double CoupledModel::PotentialEnergy(const State<double>& x) const {
  const Vec3<double> u = TiltDirection<double>(x.segment<2>(2));
  return params_.pendulum.mass * params_.gravity * params_.pendulum.com * u.z();
}

SCARA_INSTANTIATE(SCARA_DECL_CM_COMPUTE);
SCARA_DECL_CM_COMPUTE(::scara::StateAutoDiff);
SCARA_INSTANTIATE(SCARA_DECL_CM_SOLVE);
SCARA_INSTANTIATE(SCARA_DECL_CM_ACCD);
SCARA_INSTANTIATE(SCARA_DECL_CM_ACC);
SCARA_INSTANTIATE(SCARA_DECL_CM_DER);
SCARA_INSTANTIATE(SCARA_DECL_CM_M);
SCARA_INSTANTIATE(SCARA_DECL_CM_PF);
SCARA_INSTANTIATE(SCARA_DECL_CM_NF);

}  // namespace scara
