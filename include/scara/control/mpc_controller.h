// The NMPC in place of the LQR. Four modes (control.mpc.mode):
//  - synchronous: every sample it solves the OptimalControlProblem on the full coupled model from the current
//    estimate, warm-started from its previous solution, and applies the first planned torque; in Prepare
//    (after the command has gone out) that solution becomes the plan a later sample follows, with its local
//    feedback, when its own solve is not usable in time. A warm-started solve stopped at its deadline after
//    an iteration or more answers with the first torque of the point it stopped at instead
//    (control.mpc.stopped_solve iterate, law kIterate);
//  - pipelined: every sample is answered at once with the plan solved during the previous period for the
//    state predicted for this sample (the previous estimate carried one sample ahead under the previous
//    command, on the nominal model), with the plan's local feedback on the prediction's error; then, in
//    Prepare, it solves for the next sample with the time left until that sample as the deadline. A solve
//    that is not usable by then leaves the next sample to the plan of the point it stopped at (warm-started,
//    an iteration or more, stopped_solve iterate; law kIterate), else to the last plan that served;
//  - asynchronous (simulated time, deterministic): a solve starts every solver_period and its plan becomes
//    the active one a solver_period later (the time a solver thread is given; the solve itself takes no
//    simulated time);
//  - threaded: the solver runs in its own thread on the newest estimate the loop hands it (at most one solve
//    start per solver_period), and every finished plan becomes the active one as soon as it is there (or at
//    its node 0's time, see below); the loop never waits for it. The run must be paced to the wall clock
//    (RequiresRealTime), so the plans' age is real.
// In the last two, every sample applies the active plan at the current time with local feedback,
// u = u_plan(t) + K_j (x_plan(t) - x), by default K_j the plan's own time-varying LQR of its interval j
// (plan_feedback.h; control.mpc.local_feedback), and with delay_compensation a solve starts from the state
// predicted for when its plan will be followed (asynchronous: a solver_period ahead; threaded: the median of
// the recent solve times), on the nominal model with the active plan followed. Its torques go through the
// same friction compensation and supervisor as the LQR's (RunClosedLoop adds them). A solve that is late,
// fails, is non-finite or violates a constraint is never applied (but for the stopped points above): the
// last plan (synchronous and pipelined: the last that served; law kPlan) is followed while it is younger
// than max_plan_age and covers the present, then the LQR's command is applied and counted; the next solve
// tries again, warm-started from the last good solution. In the threaded mode max_plan_age is also the
// solve deadline (if shorter).
#pragma once

#include <chrono>
#include <cmath>
#include <iosfwd>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "scara/control/controller.h"
#include "scara/control/lqr_controller.h"
#include "scara/control/plan_follower.h"
#include "scara/ocp/nmpc_solver.h"
#include "scara/params/params.h"

namespace scara {

// One solve of a run, as the run's solves.csv lists it (WriteSolvesCsv).
struct MpcSolveRecord {
  // A record of `s` for the sample `sample` (below).
  static MpcSolveRecord Of(const NmpcSolution& s, long sample);

  // The sample (the controller's Compute calls counted from 0, one per row of log.csv's control phase) whose
  // estimate the solve started from: synchronous the sample it served; pipelined the sample before the one
  // it served (the solve starts from that estimate carried one sample ahead); asynchronous and threaded the
  // sample that started it.
  long sample = 0;
  SolveStatus status = SolveStatus::kFailed;
  int iterations = 0;
  double solve_time = 0;     // s, wall clock
  double deadline = 0;       // s, the wall-clock limit it had (NmpcSolution::deadline)
  double callback_time = 0;  // s
  bool warm_started = false;
  bool prepared = false;       // its warm start and first derivatives came from PrepareNext
  bool applied = false;        // usable: its plan or torque could serve (not the LQR fallback)
  double workspace_slack = 0;  // m, the solution's largest soft-workspace slack (NmpcSolution::workspace_slack)
  double max_violation = 0;    // its point's largest constraint violation (NmpcSolution::max_violation)
};

// solves.csv: one row per record, in the order given (the columns are MpcSolveRecord's fields).
void WriteSolvesCsv(const std::vector<MpcSolveRecord>& records, std::ostream& out);

// The distribution of a run's solves (benchmarks/ and the run summary).
MpcStatistics Summarize(const std::vector<MpcSolveRecord>& records);

class MpcController final : public Controller {
 public:
  explicit MpcController(const RobotFile& robot);
  ~MpcController() override;

  std::string Name() const override { return "mpc"; }
  void Reset() override;
  // One unhurried solve from the start-up state (NmpcSolver::SolveUnhurried), its node 0 the first sample:
  // synchronous, the first solve warm-starts from it and a first solve that is not usable follows its plan;
  // pipelined, it answers the first sample; asynchronous and threaded, its plan is followed until the first
  // solve's (threaded: the solver thread warm-starts from it). Throws after a sample.
  void Start(const StateEstimate& estimate, const Setpoint& setpoint) override;
  ControlOutput Compute(const StateEstimate& estimate, const Setpoint& setpoint) override;
  void Prepare(double available_s) override;
  // Synchronous and asynchronous: the solves inside Compute stop within `seconds` (and max_solve_time).
  void SetComputeBudget(double seconds) override;
  // Synchronous: from the second sample on, the solve starts from the state predicted `seconds` ahead (the
  // nominal model under the previous sample's rigid-body torque), its node 0 at that time, and its first
  // torque is the command. The other modes predict on their own schedule and ignore it.
  void SetCommandDelay(double seconds) override;
  void Finish() override;
  bool RequiresRealTime() const override { return robot_.control.mpc.schedule.mode == MpcParams::Mode::kThreaded; }
  std::optional<MpcRunStatistics> SolverStatistics() const override;

  // The solves so far (threaded mode: those the solver thread finished before Finish()).
  const std::vector<MpcSolveRecord>& records() const { return records_; }
  // Asynchronous and threaded modes: how old the applied plan was at each sample it served (s, controller
  // time since the state it was solved from).
  const std::vector<double>& plan_ages() const { return plan_ages_; }
  // Samples that got the LQR's command (no usable solve for the sample and no plan to follow).
  long fallbacks() const { return fallbacks_; }
  // Threaded mode: the CPU the solver thread is pinned to (-1, the default: any); set before the run.
  void SetSolverThreadCpu(int cpu) { solver_cpu_ = cpu; }
  // For options and injected faults before a run (threaded mode: the solver thread owns it during a run).
  NmpcSolver& solver() { return *solver_; }
  const OptimalControlProblem& ocp() const { return *ocp_; }

 private:
  // The equilibrium LQR gain of a set point (local_feedback equilibrium), cached per set point and elbow;
  // each thread that makes plans has its own.
  struct EquilibriumGain {
    Eigen::Vector2d p0 = Eigen::Vector2d::Constant(NAN);
    Elbow elbow = Elbow::kPositive;
    ControlGain K = ControlGain::Zero();
  };
  class SolverThread;  // the threaded mode's solver thread (mpc_controller.cc)

  ControlOutput FromTorque(const State<double>& x, const Eigen::Vector2d& tau, ControlLaw law) const;
  // Synchronous and pipelined: the point `s` stopped at answers its sample (stopped_solve iterate, a
  // warm-started solve stopped at its deadline after an iteration or more: NmpcSolution::kept).
  bool AnswersWithStoppedPoint(const NmpcSolution& s) const;
  ControlOutput ComputePipelined(const StateEstimate& estimate, const Setpoint& setpoint);
  // Synchronous: the plan of the solve the last sample applied (node 0 at request_.applied_t0) becomes
  // followed_, if it fits in what is left of available_s (s) since `start`.
  void MakeFollowedPlan(double available_s, std::chrono::steady_clock::time_point start);
  // Synchronous and pipelined: NmpcSolver::PrepareNext for the next sample's solve (toward request_'s set
  // point, shifted by since_kept_), if prepare_next_solve and it fits in what is left of available_s (s)
  // since `start`.
  void PrepareNextSolve(double available_s, std::chrono::steady_clock::time_point start);
  ControlOutput ComputeAsynchronous(const StateEstimate& estimate, const Setpoint& setpoint);
  ControlOutput ComputeThreaded(const StateEstimate& estimate, const Setpoint& setpoint);
  // The active plan at controller time `now` with local feedback, or the LQR when none covers it.
  ControlOutput FollowPlan(double now, const StateEstimate& estimate, const Setpoint& setpoint);
  void StopThread();

  // The local feedback's gains of a usable solution toward p0 (m), by local_feedback: the plan's own
  // (plan_feedback.h), the equilibrium LQR's at the sample period T (s), or none.
  static std::vector<ControlGain> LocalGains(const NmpcSolver& solver, const NmpcSolution& s,
                                             const Eigen::Vector2d& p0, const MpcParams& params, double T,
                                             EquilibriumGain* cache);
  // The plan of a usable solution with node 0 at t0 (s), solved from the estimate of t_state (s), with its
  // gains; false (*plan invalid, *record made unusable: status non_finite) when a gain is not finite.
  static bool MakePlan(const NmpcSolver& solver, const NmpcSolution& s, double t0, double t_state,
                       const Eigen::Vector2d& p0, const MpcParams& params, double T, EquilibriumGain* cache,
                       Plan* plan, MpcSolveRecord* record);
  // The sequence every plan-making mode runs: one solve from x0 toward p0 (m), warm-started across `shift` s,
  // within max_seconds (s), and, when it is usable, its plan (MakePlan; otherwise *plan is not valid).
  // Returns the solve's record; solver.last() holds the solution.
  static MpcSolveRecord SolveForPlan(NmpcSolver& solver, const State<double>& x0, const Eigen::Vector2d& p0,
                                     double shift, double max_seconds, double t0, double t_state,
                                     const MpcParams& params, double T, EquilibriumGain* cache, Plan* plan);

  RobotFile robot_;
  std::unique_ptr<OptimalControlProblem> ocp_;
  std::unique_ptr<NmpcSolver> solver_;
  PlanFollower follower_;
  LqrController fallback_;
  double since_kept_ = 0;    // s, synchronous and pipelined: since the last kept solve (NmpcSolution::kept)
  double kept_t0_ = NAN;     // s, asynchronous: node 0's time of the last kept solve (NaN: none yet)
  double time_ = 0;          // s, the controller's clock (one sample per Compute)
  double next_solve_ = 0;    // s, asynchronous: when the next solve starts
  Plan active_, pending_;    // pending_: the next plan, followed from its activation (below)
  // Synchronous and pipelined: what the last sample left for Prepare (its estimate, command and set point;
  // synchronous: the state its solve started from, node 0's time of the solve it applied, NaN when none)
  // and, synchronous, for the next sample's prediction (its command acts until the next one does).
  struct PrepareRequest {
    bool valid = false;
    State<double> x = State<double>::Zero();
    Eigen::Vector2d tau = Eigen::Vector2d::Zero();  // N m, the rigid-body torque of that sample
    Eigen::Vector2d p0 = Eigen::Vector2d::Zero();
    double applied_t0 = NAN;  // s
  } request_;
  // Pipelined: the plan Prepare solved for the next sample (prepared_stopped_: of a point its solve stopped
  // at, at its deadline); synchronous: the buffer Prepare makes the applied solve's plan in.
  Plan prepared_;
  bool prepared_stopped_ = false;
  // Synchronous and pipelined: the last plan that served a sample and its set point, followed (law kPlan)
  // while a sample's own solve is not usable, within max_plan_age; then the LQR's command.
  Plan followed_;
  Eigen::Vector2d followed_p0_ = Eigen::Vector2d::Zero();
  double plan_seconds_ = 0;     // s, synchronous: wall clock of the last plan made in Prepare
  double compute_budget_s_ = std::numeric_limits<double>::infinity();  // SetComputeBudget's, for Compute
  double command_delay_s_ = 0;           // SetCommandDelay's
  double kept_delay_s_ = 0;              // synchronous: the kept solve's node 0, s after its sample
  // Synchronous: the shift from the kept solve's node 0 to the next sample's (NmpcSolver::Solve's shift).
  double NextSynchronousShift() const;
  EquilibriumGain equilibrium_gain_;
  long fallbacks_ = 0;
  std::vector<MpcSolveRecord> records_;
  std::vector<double> plan_ages_;
  std::unique_ptr<SolverThread> thread_;
  int solver_cpu_ = -1;
};

}  // namespace scara
