#include "scara/control/plan_follower.h"

#include <algorithm>
#include <cmath>

#include "scara/common/error.h"

namespace scara {

PlanFollower::PlanFollower(const OptimalControlProblem& ocp, double max_plan_age)
    : ocp_(ocp), max_plan_age_(max_plan_age) {
  SCARA_THROW_UNLESS(std::isfinite(max_plan_age) && max_plan_age > 0,
                     "PlanFollower: max_plan_age must be a finite number > 0 s, got " << max_plan_age);
}

bool PlanFollower::Torque(const Plan& plan, double now, const State<double>& x, Eigen::Vector2d* tau) const {
  if (!plan.valid) return false;
  // Node j and the time into its interval.
  if (now < plan.t0 - 1e-9 || now - plan.t_state > max_plan_age_ + 1e-9) return false;
  double into = 0;
  const int j = ocp_.IntervalAt(std::max(0.0, now - plan.t0) + 1e-9, &into);
  if (j >= ocp_.horizon()) return false;
  const Vec2<double> u_plan = plan.z.segment<kControlSize>(ocp_.control_index(j));
  Eigen::Vector2d u = u_plan;
  if (!plan.K.empty()) {
    const State<double> x_plan =
        ocp_.Integrate(j, plan.z.segment<kStateSize>(ocp_.state_index(j)), u_plan, std::max(0.0, into - 1e-9));
    u += plan.K[j] * (x_plan - x);
  }
  *tau = u.cwiseMax(ocp_.control_lower()).cwiseMin(ocp_.control_upper());
  return true;
}

bool PlanFollower::Predict(const Plan& older, const Plan& newer, double now, const State<double>& x, double ahead,
                           double T, State<double>* y) const {
  State<double> xt = x;
  Eigen::Vector2d tau;
  for (double t = now; t < now + ahead - 1e-9; t += T) {
    const Plan& plan = newer.valid && t >= newer.t0 - 1e-9 ? newer : older;
    if (!Torque(plan, t, xt, &tau)) return false;
    xt = ocp_.Integrate(xt, tau, std::min(T, now + ahead - t));
  }
  *y = xt;
  return true;
}

}  // namespace scara
