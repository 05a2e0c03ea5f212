// The NMPC in place of the LQR (issue 5). Synchronous (control.mpc.mode): every sample it solves the
// OptimalControlProblem on the full coupled model from the current estimate, warm-started from its previous
// solution, and applies the first planned torque. Asynchronous: a solve starts every solver_period and its
// plan becomes the active one a solver_period later (the time a solver thread is given; in simulated runs
// the solve itself takes no simulated time, so the model is deterministic); every sample applies the active
// plan at the current time with local feedback, u = u_plan(t) + K (x_plan(t) - x), K the Riccati gain of
// the coupled model linearised at the set point for the sample period (OCS2's scheme). Its torques go through the same friction compensation and supervisor as the LQR's
// (RunClosedLoop adds them). A solve that is late, fails, is non-finite or violates a constraint is never
// applied: the LQR's command is, for that sample, and the event is counted; the next sample tries the MPC
// again, warm-started from its last good solution.
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "scara/control/controller.h"
#include "scara/control/lqr_controller.h"
#include "scara/ocp/nmpc_solver.h"
#include "scara/params/params.h"

namespace scara {

struct MpcSolveRecord {
  SolveStatus status = SolveStatus::kFailed;
  int iterations = 0;
  double solve_time = 0;     // s, wall clock
  double callback_time = 0;  // s
  bool warm_started = false;
  bool applied = false;      // the MPC's torque was used (not the LQR fallback)
};

// The distribution of a run's solves (benchmarks/ and the run summary).
struct MpcStatistics {
  long solves = 0, applied = 0, fallbacks = 0, warm = 0;
  long deadline_misses = 0, failures = 0;  // kDeadline; every other unusable status
  double time_median = 0, time_p90 = 0, time_p99 = 0, time_p999 = 0, time_max = 0;  // s, wall clock
  double iterations_median = 0, iterations_p99 = 0, iterations_max = 0;
  double callback_share_median = 0;  // of a solve's time spent in our callbacks (the rest: Ipopt + MUMPS)
};
MpcStatistics Summarize(const std::vector<MpcSolveRecord>& records);
std::string ToJson(const MpcStatistics& s, double sample_period);

class MpcController final : public Controller {
 public:
  explicit MpcController(const RobotFile& robot);

  std::string Name() const override { return "mpc"; }
  void Reset() override;
  ControlOutput Compute(const StateEstimate& estimate, const Setpoint& setpoint) override;
  std::string StatisticsJson() const override;

  const std::vector<MpcSolveRecord>& records() const { return records_; }
  // Samples that got the LQR's command (synchronous: a solve not usable; asynchronous: no usable plan
  // covering the sample).
  long fallbacks() const { return fallbacks_; }
  NmpcSolver& solver() { return *solver_; }
  const OptimalControlProblem& ocp() const { return *ocp_; }

 private:
  struct Plan {
    bool valid = false;
    double t0 = 0;  // s, controller time of node 0
    Eigen::VectorXd z;
  };
  ControlOutput FromTorque(const State<double>& x, const Eigen::Vector2d& tau) const;
  ControlOutput ComputeAsynchronous(const StateEstimate& estimate, const Setpoint& setpoint);
  void RecordSolve(const NmpcSolution& s);
  // K of u = u_plan + K (x_plan - x) at the set point p0.
  const Eigen::Matrix<double, kControlSize, kStateSize>& FeedbackGain(const Eigen::Vector2d& p0, Elbow elbow);

  RobotFile robot_;
  std::unique_ptr<OptimalControlProblem> ocp_;
  std::unique_ptr<NmpcSolver> solver_;
  LqrController fallback_;
  double since_usable_ = 0;  // s since the last usable solve
  double time_ = 0;          // s, the controller's clock (one sample per Compute)
  double next_solve_ = 0;    // s, asynchronous: when the next solve starts
  Plan active_, pending_;
  Eigen::Matrix<double, kControlSize, kStateSize> K_ = Eigen::Matrix<double, kControlSize, kStateSize>::Zero();
  Eigen::Vector2d K_p0_ = Eigen::Vector2d::Constant(NAN);
  Elbow K_elbow_ = Elbow::kPositive;
  long fallbacks_ = 0;
  std::vector<MpcSolveRecord> records_;
};

}  // namespace scara
