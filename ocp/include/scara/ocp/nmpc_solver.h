// Solves the OptimalControlProblem with Ipopt 3.11 (MUMPS), one IpoptApplication for the whole run, every
// solve warm-started (primal and dual) from the previous solution shifted in time. Ipopt stays behind this
// interface: the TNLP adapter is private to ocp/src/.
//
// A solve returns a status; only kSuccess and kAcceptable are usable. Late (the wall-clock deadline, checked
// in Ipopt's intermediate callback), failed, non-finite or constraint-violating solutions are reported as
// such, and the caller (MpcController) does not apply them.
#pragma once

#include <limits>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "scara/common/enum_names.h"
#include "scara/ocp/optimal_control_problem.h"
#include "scara/ocp/plan_feedback.h"

namespace scara {

enum class SolveStatus {
  kSuccess,             // converged to the tolerance
  kAcceptable,          // converged to Ipopt's acceptable level
  kDeadline,            // stopped at max_solve_time (wall clock)
  kMaxIterations,       // stopped at max_iterations
  kInfeasible,          // Ipopt found the problem (locally) infeasible
  kNonFinite,           // NaN or Inf in the solution
  kConstraintViolation, // the solution violates a constraint beyond the tolerance
  kFailed,              // any other Ipopt failure (or an injected one)
};
std::string ToString(SolveStatus status);
inline bool Usable(SolveStatus s) { return s == SolveStatus::kSuccess || s == SolveStatus::kAcceptable; }

struct NmpcSolution {
  SolveStatus status = SolveStatus::kFailed;
  std::string ipopt_status;  // Ipopt's own return status, for logs
  Eigen::VectorXd z;         // the trajectory [x_0, u_0, ..., x_N] (variables of the OCP)
  // Ipopt's multipliers at z (plan_feedback.h's PrimalDualPoint; empty when Ipopt returned no point).
  Eigen::VectorXd z_lower, z_upper, lambda;
  int iterations = 0;
  double solve_time = 0;       // s, wall clock of the whole solve
  double deadline = 0;         // s, the wall-clock limit it had: max_solve_time or the caller's, the smaller
  double callback_time = 0;    // s, of it inside our callbacks (model, derivatives, Hessian)
  double objective = 0;
  // The largest constraint or bound violation of z (state units, m, N m): of a usable solve, or of the point
  // a solve stopped at its deadline returned; 0 otherwise.
  double max_violation = 0;
  // m, how far the plan leaves the workspace: the largest slack (slacks), the largest excess of a node
  // (smooth), 0 (hard).
  double workspace_slack = 0;
  bool warm_started = false;
  // The next warm start shifts from this solution: a usable one, or one stopped at its deadline with a
  // finite point (not applied, but the next solve goes on from where it stopped instead of from scratch).
  bool kept = false;
  // The warm start came from PrepareNext (and its first derivatives, when it was not moved to x_0:
  // NmpcSolverOptions::warm_start_feedback off).
  bool prepared = false;
  Eigen::Vector2d u0() const { return z.segment<kControlSize>(kStateSize); }
  PrimalDualPoint primal_dual() const { return {z, z_lower, z_upper, lambda}; }
};

// Injected faults, for tests of the fallback: the next `count` solves fail, run past their deadline, or
// stall (take `stall_seconds` of wall clock more before Ipopt starts, as a solver thread that falls behind;
// usable if that still fits max_solve_time).
enum class InjectedFault { kNone, kFail, kLate, kStall };
template <>
struct EnumNames<InjectedFault> {
  static constexpr std::array<std::pair<InjectedFault, const char*>, 4> kNames{
      {{InjectedFault::kNone, "none"},
       {InjectedFault::kFail, "fail"},
       {InjectedFault::kLate, "late"},
       {InjectedFault::kStall, "stall"}}};
};

class NmpcSolver {
 public:
  // `ocp` must outlive the solver. Throws scara::Error for options out of range (a deadline or tolerance
  // <= 0, no iterations).
  NmpcSolver(const OptimalControlProblem& ocp, const NmpcSolverOptions& options);
  ~NmpcSolver();
  NmpcSolver(const NmpcSolver&) = delete;
  NmpcSolver& operator=(const NmpcSolver&) = delete;

  // Solves from the state x0 toward the pivot set point p0 (m). When a previous kept solution exists (see
  // NmpcSolution::kept) and `warm_start` is set, starts from it shifted by `shift` s (>= 0: the time since
  // that solve), primal and dual, with warm_start_feedback moved to x0 by the shifted plan's gains;
  // otherwise cold, from x0 held over the horizon with zero torque. Cold as well when the shift reaches past
  // the previous horizon, when the shifted start is not finite, and after 3 unusable warm solves in a row. A
  // solve that ends after its deadline, the smaller of the options' max_solve_time and `max_seconds` (s, wall
  // clock from the call), is kDeadline even if Ipopt converged.
  const NmpcSolution& Solve(const State<double>& x0, const Eigen::Vector2d& p0, double shift,
                            bool warm_start = true,
                            double max_seconds = std::numeric_limits<double>::infinity());
  // The preparation phase of the next solve, between solves (the real-time iteration's split): its warm
  // start, the kept solution shifted by `shift` s, with warm_start_feedback the gains that move it to the
  // solve's x_0, and without them the interval Jacobians of every stage but the first there (they do not
  // depend on the next x_0; the first evaluation then computes stage 0 only). With advanced_step the start is
  // first solved for the shifted plan's own x_0 (the state it predicts for the solve) within `max_seconds`
  // (s, wall clock from the call) but the gains' time, and that solution, when it can be a start
  // (prepare_solution().kept), is the one prepared. A next Solve toward the same p0 (m) with the same shift
  // starts from them: without advanced_step with the same result as without the preparation
  // (NmpcSolution::prepared says it was used); any other Solve ignores them. Does nothing without a kept
  // solution to start from, or when the last preparation's shift and gains with half again as margin do not
  // fit in max_seconds. Returns whether it prepared.
  bool PrepareNext(const Eigen::Vector2d& p0, double shift,
                   double max_seconds = std::numeric_limits<double>::infinity());
  // The last PrepareNext's advanced-step solve (kept: its point was prepared; status kFailed with no
  // iterations when there was none).
  const NmpcSolution& prepare_solution() const;
  // Forgets the previous solution (the next solve is cold).
  void Reset();
  // Solves once, cold, from x0 toward the pivot set point p0 (m), with no injected fault and 1 s instead of
  // the options' deadline, and forgets the result (as Reset): what only the first solve pays — Ipopt's set-up of the problem
  // (OptimizeTNLP), the KKT analysis, first-touch memory — is then paid before a run's first sample. Returns
  // whether that solve was usable.
  bool Prime(const State<double>& x0, const Eigen::Vector2d& p0);
  // Solves once, cold, from x0 toward p0 (m), with no injected fault and 1 s instead of the options'
  // deadline, and keeps the result as any solve's (the next warm start when usable): a run's start
  // (MpcController::Start), from the first sample's state, which that sample's solve continues from.
  // Returns the solution (last()).
  const NmpcSolution& SolveUnhurried(const State<double>& x0, const Eigen::Vector2d& p0);
  void InjectFault(InjectedFault fault, int count, double stall_seconds = 0.1);
  // Sets an Ipopt option for every later solve (over the defaults chosen here), for measuring levers;
  // `mu_init` sets the warm starts' barrier only (cold solves keep 0.1), `warm_start_init_point` and
  // `warm_start_same_structure` are the solver's own. Options Ipopt fixes when it builds its algorithm
  // (linear_solver, hessian_approximation, mu_strategy) take effect only if set before the first solve.
  // Throws scara::Error naming the option when Ipopt rejects it.
  void SetIpoptOption(const std::string& name, const std::string& value);

  const NmpcSolution& last() const;
  // The terminal cost of the last solve (its set point's), or of the set point a PrepareNext since asked for
  // (the next solve's).
  const TerminalCost& terminal() const;
  const OptimalControlProblem& ocp() const;
  const NmpcSolverOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scara
