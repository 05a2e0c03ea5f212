// An NMPC plan and how the loop follows it between solves (docs/control.md "Following a plan"): the torque a
// plan gives a state at a time, and the state predicted for a later time under the plans the loop will
// follow. It reads only the OptimalControlProblem's layout and model, no solver, so that it is tested
// without Ipopt (plan_follower_test). MpcController's pipelined, asynchronous and threaded modes use it.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "scara/ocp/optimal_control_problem.h"
#include "scara/ocp/plan_feedback.h"

namespace scara {

struct Plan {
  bool valid = false;
  double t0 = 0;       // s, controller time of node 0
  double t_state = 0;  // s, controller time of the estimate it was solved from (t0 minus the prediction)
  Eigen::VectorXd z;   // the OCP's variables (optimal_control_problem.h: [x_0, u_0, ..., x_N], slacks)
  std::vector<ControlGain> K;  // the local feedback's gain per interval (empty: none)
};

class PlanFollower {
 public:
  // `ocp` must outlive the follower. A plan is followed until max_plan_age (s) after its t_state.
  PlanFollower(const OptimalControlProblem& ocp, double max_plan_age);

  // The torque the plan gives the state x at controller time `now`: with j the interval `now` falls in,
  // u = u_j + K_j (x_plan(now) - x), x_plan(now) node j integrated to `now` under u_j, clipped to the torque
  // limits (N m). False (and *tau untouched) when the plan is not valid, does not cover `now` (before node 0
  // or past its last interval) or is older than max_plan_age.
  bool Torque(const Plan& plan, double now, const State<double>& x, Eigen::Vector2d* tau) const;

  // The state `ahead` s after `now` on the nominal model, followed from x sample by sample (period T, s) as
  // the loop will: under `older` until `newer` (a plan waiting for its node 0, or not valid) covers the time.
  // False (and *y untouched) when neither covers some sample.
  bool Predict(const Plan& older, const Plan& newer, double now, const State<double>& x, double ahead, double T,
               State<double>* y) const;

  const OptimalControlProblem& ocp() const { return ocp_; }
  double max_plan_age() const { return max_plan_age_; }

 private:
  const OptimalControlProblem& ocp_;
  double max_plan_age_;
};

}  // namespace scara
