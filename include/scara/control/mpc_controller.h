// The NMPC in place of the LQR (issue 5): every sample it solves the OptimalControlProblem on the full
// coupled model from the current estimate, warm-started from its previous solution, and applies the first
// planned torque. Its torques go through the same friction compensation and supervisor as the LQR's
// (RunClosedLoop adds them). A solve that is late, fails, is non-finite or violates a constraint is never
// applied: the LQR's command is, for that sample, and the event is counted; the next sample tries the MPC
// again, warm-started from its last good solution.
#pragma once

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
  long fallbacks() const { return fallbacks_; }
  NmpcSolver& solver() { return *solver_; }
  const OptimalControlProblem& ocp() const { return *ocp_; }

 private:
  RobotFile robot_;
  std::unique_ptr<OptimalControlProblem> ocp_;
  std::unique_ptr<NmpcSolver> solver_;
  LqrController fallback_;
  double since_usable_ = 0;  // s since the last usable solve
  long fallbacks_ = 0;
  std::vector<MpcSolveRecord> records_;
};

}  // namespace scara
