#include "scara/ocp/nmpc_solver.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>
#include <vector>

#include <coin/IpIpoptApplication.hpp>

#include "ipopt_adapter.h"
#include "kkt_ldlt.h"
#include "scara/common/error.h"
#include "scara/ocp/plan_feedback.h"

namespace scara {

std::string ToString(SolveStatus s) {
  switch (s) {
    case SolveStatus::kSuccess: return "success";
    case SolveStatus::kAcceptable: return "acceptable";
    case SolveStatus::kDeadline: return "deadline";
    case SolveStatus::kMaxIterations: return "max_iterations";
    case SolveStatus::kInfeasible: return "infeasible";
    case SolveStatus::kNonFinite: return "non_finite";
    case SolveStatus::kConstraintViolation: return "constraint_violation";
    case SolveStatus::kFailed: return "failed";
  }
  return "unknown";
}

namespace {
std::string IpoptStatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    default: return "Ipopt status " + std::to_string(static_cast<int>(s));
  }
}
}  // namespace

// Prime's solve runs before a run, off the sample clock: a generous bound instead of the options' deadline,
// which on a robot is a fraction of the sample period.
constexpr double kPrimingDeadline = 1.0;  // s

struct NmpcSolver::Impl {
  Impl(const OptimalControlProblem& problem, const NmpcSolverOptions& solver_options)
      : ocp(problem), options(solver_options), nlp(new internal::OcpNlp(problem, solver_options)) {
    app = IpoptApplicationFactory();
    Ipopt::OptionsList& o = *app->Options();
    o.SetStringValue("sb", "yes");  // no banner
    o.SetIntegerValue("print_level", 0);
    if (options.linear_solver == NmpcSolverOptions::LinearSolver::kLdl) {
      // SuiteSparse's LDL^T behind Ipopt's MA27 interface (kkt_ldlt.h); it asks for exactly the memory it
      // needs, and MA27's usual MC19 scaling is not there.
      internal::RegisterKktLdltAsMa27();
      o.SetStringValue("linear_solver", "ma27");
      o.SetStringValue("linear_system_scaling", "none");
      o.SetNumericValue("ma27_la_init_factor", 1.0);
      o.SetNumericValue("ma27_liw_init_factor", 1.0);
    } else {
      o.SetStringValue("linear_solver", "mumps");
      // MUMPS' default 1000 % memory reserve makes a large allocation at every factorisation; scaling buys
      // nothing on this problem (docs/control.md "Solver").
      o.SetIntegerValue("mumps_mem_percent", 5);
      o.SetIntegerValue("mumps_scaling", 0);
      o.SetIntegerValue("mumps_permuting_scaling", 0);
    }
    o.SetStringValue("nlp_scaling_method", "none");
    o.SetStringValue("fast_step_computation", "yes");
    o.SetStringValue("hessian_approximation",
                     options.hessian == NmpcSolverOptions::Hessian::kLimitedMemory ? "limited-memory" : "exact");
    o.SetNumericValue("tol", options.tolerance);
    o.SetNumericValue("acceptable_tol", 10 * options.tolerance);
    o.SetIntegerValue("max_iter", options.max_iterations);
    o.SetNumericValue("constr_viol_tol", options.tolerance);
    // An acceptable-level result must also keep the constraints to the tolerance (Ipopt's default is 1e-2).
    o.SetNumericValue("acceptable_constr_viol_tol", options.tolerance);
    // Once an iterate is feasible to 1e-6 (recalc_y_feas_tol), the equality multipliers are recomputed by
    // least squares at each iteration: one solve with the same KKT pattern more, and from the shifted start
    // one Gauss-Newton iteration fewer at p99 (docs/performance.md "The real-time levers").
    o.SetStringValue("recalc_y", "yes");
    for (const char* push : {"warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
                             "warm_start_slack_bound_frac", "warm_start_mult_bound_push"}) {
      o.SetNumericValue(push, 1e-9);
    }
    // Initialize("") reads no ipopt.opt from the working directory.
    SCARA_THROW_UNLESS(app->Initialize("") == Ipopt::Solve_Succeeded, "NmpcSolver: Ipopt failed to initialise");
    ReadTermination();
  }

  // The termination test's values as Ipopt will read them (set, or its defaults), for the deadline.
  void ReadTermination() {
    const Ipopt::OptionsList& o = *app->Options();
    internal::OcpNlp::Termination t;
    o.GetNumericValue("dual_inf_tol", t.dual_inf_tol, "");
    o.GetNumericValue("constr_viol_tol", t.constr_viol_tol, "");
    o.GetNumericValue("compl_inf_tol", t.compl_inf_tol, "");
    o.GetNumericValue("mu_target", t.mu_target, "");
    nlp->SetTermination(t);
  }

  void SetWarm(bool warm) {
    Ipopt::OptionsList& o = *app->Options();
    o.SetStringValue("warm_start_init_point", warm ? "yes" : "no");
    // A warm start pays off only with the barrier and the pushes small (with Ipopt's defaults, or with the
    // primal point alone, warm solves take 32 iterations at p99).
    o.SetNumericValue("mu_init", warm ? warm_mu_init : 0.1);
    for (const auto& [name, value] : overrides) Set(name, value);
  }

  void Set(const std::string& name, const std::string& value) {
    Ipopt::OptionsList& o = *app->Options();
    char* end = nullptr;
    const long i = std::strtol(value.c_str(), &end, 10);
    bool ok = false;
    if (end != value.c_str() && *end == '\0') ok = o.SetIntegerValue(name, static_cast<Ipopt::Index>(i));
    if (!ok) {
      const double d = std::strtod(value.c_str(), &end);
      if (end != value.c_str() && *end == '\0') ok = o.SetNumericValue(name, d);
    }
    if (!ok) ok = o.SetStringValue(name, value);
    SCARA_THROW_UNLESS(ok, "Ipopt option '" << name << "': rejected the value '" << value << "'");
  }

  // The previous solution moved `shift` s forward: node k takes the state at t_k + shift, integrated exactly
  // from the node it falls after under that interval's torque (OptimalControlProblem::IntervalAt, on the
  // same grid); multipliers move with their stage. Past its
  // horizon the plan goes on as the terminal cost assumes, under the LQR u = -K (x - x_ref) with the costate
  // -P (x_{j+1} - x_ref) as the dynamics' multiplier: first-order optimal, where holding the last torque open
  // loop lets the pendulum fall away and leaves the new tail far from stationary.
  void Shift(double shift, Eigen::VectorXd* z, Eigen::VectorXd* zl, Eigen::VectorXd* zu,
             Eigen::VectorXd* lambda) const {
    const int N = ocp.horizon();
    double frac_end = 0;
    const Eigen::VectorXd& p = prev_z;
    // The plan extended to node M + 1, M the interval that holds the new last node: states xs, torques us,
    // dynamics multipliers ls.
    const int M = std::max(N, ocp.IntervalAt(ocp.horizon_time() + shift, &frac_end));
    std::vector<State<double>> xs(M + 2);
    std::vector<Vec2<double>> us(M + 1);
    std::vector<State<double>> ls(M + 1);
    for (int j = 0; j <= N; ++j) xs[j] = p.segment<kStateSize>(ocp.state_index(j));
    for (int j = 0; j < N; ++j) {
      us[j] = p.segment<kControlSize>(ocp.control_index(j));
      ls[j] = prev_lambda.segment<kStateSize>(ocp.dynamics_row(j));
    }
    for (int j = N; j <= M; ++j) {
      us[j] = (-terminal.K * (xs[j] - terminal.x_ref)).cwiseMax(ocp.control_lower()).cwiseMin(ocp.control_upper());
      xs[j + 1] = ocp.Step(j, xs[j], us[j]);
      ls[j] = -terminal.P * (xs[j + 1] - terminal.x_ref);
    }
    z->resize(p.size());
    zl->resize(p.size());
    zu->resize(p.size());
    lambda->resize(prev_lambda.size());
    for (int k = 0; k <= N; ++k) {
      double frac = 0;
      const int j = ocp.IntervalAt(ocp.node_time(k) + shift, &frac);
      z->segment<kStateSize>(ocp.state_index(k)) = ocp.Integrate(j, xs[j], us[j], frac);
      const int js = std::min(j, N);
      zl->segment<kStateSize>(ocp.state_index(k)) = prev_zl.segment<kStateSize>(ocp.state_index(js));
      zu->segment<kStateSize>(ocp.state_index(k)) = prev_zu.segment<kStateSize>(ocp.state_index(js));
      if (k < N) {
        const int ju = std::min(j, N - 1);
        z->segment<kControlSize>(ocp.control_index(k)) = us[j];
        zl->segment<kControlSize>(ocp.control_index(k)) = prev_zl.segment<kControlSize>(ocp.control_index(ju));
        zu->segment<kControlSize>(ocp.control_index(k)) = prev_zu.segment<kControlSize>(ocp.control_index(ju));
        lambda->segment<kStateSize>(ocp.dynamics_row(k)) = ls[j];
      }
      if (k >= 1) {
        const int jp = std::min(std::max(j, 1), N);
        const int rows = ocp.num_path_rows();
        lambda->segment(ocp.path_row(k), rows) = prev_lambda.segment(ocp.path_row(jp), rows);
        if (ocp.workspace_slacks()) {
          z->segment<kPathConstraints>(ocp.slack_index(k)) = p.segment<kPathConstraints>(ocp.slack_index(jp));
          zl->segment<kPathConstraints>(ocp.slack_index(k)) = prev_zl.segment<kPathConstraints>(ocp.slack_index(jp));
          zu->segment<kPathConstraints>(ocp.slack_index(k)) = prev_zu.segment<kPathConstraints>(ocp.slack_index(jp));
        }
      }
    }
  }

  // Warm only from a plan that still covers the present (a shift past its horizon extrapolates the unstable
  // pendulum open loop), and not after kMaxWarmFailures unusable warm solves in a row: then cold, so that a
  // run of failures cannot lock the MPC out.
  bool CanWarmStart(double shift) const {
    return have_previous && shift < ocp.horizon_time() && warm_failures < kMaxWarmFailures;
  }
  // The warm start `shift` s after the kept solution; false when it is not finite. With `gains`, also its
  // StartGains (empty when they are not finite).
  bool ShiftedStart(double shift, const Eigen::Vector2d& p0, Eigen::VectorXd* z, Eigen::VectorXd* zl,
                    Eigen::VectorXd* zu, Eigen::VectorXd* lambda, std::vector<ControlGain>* gains) const {
    Shift(shift, z, zl, zu, lambda);
    if (gains != nullptr) gains->clear();
    if (!(z->allFinite() && zl->allFinite() && zu->allFinite() && lambda->allFinite())) return false;
    if (gains != nullptr) StartGains({*z, *zl, *zu, *lambda}, p0, gains);
    return true;
  }

  // A start's sensitivity to its initial state toward p0 (the terminal cost's): its time-varying LQR with
  // every constraint's curvature, the gains of the Newton step's Riccati recursion there; empty when they
  // are not finite.
  void StartGains(const PrimalDualPoint& point, const Eigen::Vector2d& p0,
                  std::vector<ControlGain>* gains) const {
    *gains = PlanFeedbackGains(ocp, point, p0, terminal, ConstraintCurvature::kAll);
    for (const ControlGain& K : *gains) {
      if (!K.allFinite()) {
        gains->clear();
        return;
      }
    }
  }

  // The start z moved to the solve's x0 by the gains (none: z unchanged): node 0 at x0, then node by node
  // u_k' = u_k - K_k (x_k' - x_k) within the torque limits and x_{k+1}' = F_k(x_k', u_k'), so that the
  // dynamics hold exactly. To first order this is the Newton step that the jump of x0 away from the shifted
  // plan would otherwise cost Ipopt's first iteration. The multipliers stay as shifted (moving the dynamics'
  // by the Riccati cost-to-go changed no solve's iterations: docs/performance.md).
  void FollowToState(const std::vector<ControlGain>& gains, const State<double>& x0,
                     Eigen::VectorXd* z) const {
    if (gains.empty()) return;
    const int N = ocp.horizon();
    State<double> x = x0;
    for (int k = 0; k < N; ++k) {
      const int ix = ocp.state_index(k), iu = ocp.control_index(k);
      const State<double> dx = x - z->segment<kStateSize>(ix);
      z->segment<kStateSize>(ix) = x;
      const Vec2<double> u = (z->segment<kControlSize>(iu) - gains[k] * dx)
                                 .cwiseMax(ocp.control_lower())
                                 .cwiseMin(ocp.control_upper());
      z->segment<kControlSize>(iu) = u;
      x = ocp.Step(k, x, u);
    }
    z->segment<kStateSize>(ocp.state_index(N)) = x;
  }

  // One Ipopt run of the problem instance (x0, p0 with the terminal cost) from start_z (warm: with the
  // start's multipliers), `fault` injected, stopped at `deadline` s of wall clock after `start` (strictly:
  // OcpNlp::SetDeadline), filling *out but for kept, prepared and solve_time. Returns whether its point can
  // be a next start: usable, or stopped at the deadline after an iteration or more with a finite point and
  // multipliers.
  bool RunIpopt(const State<double>& x0, const Eigen::Vector2d& p0, bool warm, InjectedFault fault,
                std::chrono::steady_clock::time_point start, double deadline, bool strict_deadline,
                NmpcSolution* out) {
    const int N = ocp.horizon();
    nlp->SetProblem(x0, p0, terminal);
    nlp->SetStart(start_z, warm, start_zl, start_zu, start_lambda);
    SetWarm(warm);
    nlp->FailEvaluations(fault == InjectedFault::kFail);
    nlp->SetDeadline(start, fault == InjectedFault::kLate ? 0.0 : deadline, strict_deadline);
    nlp->ResetCounters();
    // Once a solve has factorised the KKT system, later ones keep its symbolic analysis (the NLP's structure
    // never changes): 11 % of a warm solve with the LDL^T (docs/performance.md). Set before that, Ipopt
    // throws INVALID_WARMSTART; after an unusable solve the next one analyses afresh.
    app->Options()->SetStringValue("warm_start_same_structure", same_structure ? "yes" : "no");
    const Ipopt::ApplicationReturnStatus status = first ? app->OptimizeTNLP(nlp) : app->ReOptimizeTNLP(nlp);
    first = false;

    NmpcSolution& s = *out;
    s.ipopt_status = IpoptStatusName(status);
    s.warm_started = warm;
    s.deadline = deadline;
    s.iterations = nlp->iterations();
    s.callback_time = nlp->callback_seconds();
    const bool have_point = nlp->z().size() == ocp.num_variables();
    s.z = have_point ? nlp->z() : start_z;
    if (have_point) {
      s.z_lower = nlp->z_lower();
      s.z_upper = nlp->z_upper();
      s.lambda = nlp->lambda();
    } else {
      s.z_lower.resize(0);
      s.z_upper.resize(0);
      s.lambda.resize(0);
    }
    s.objective = nlp->objective();
    switch (status) {
      case Ipopt::Solve_Succeeded: s.status = SolveStatus::kSuccess; break;
      case Ipopt::Solved_To_Acceptable_Level: s.status = SolveStatus::kAcceptable; break;
      case Ipopt::User_Requested_Stop:
        s.status = nlp->deadline_hit() ? SolveStatus::kDeadline : SolveStatus::kFailed;
        break;
      case Ipopt::Maximum_Iterations_Exceeded: s.status = SolveStatus::kMaxIterations; break;
      case Ipopt::Infeasible_Problem_Detected: s.status = SolveStatus::kInfeasible; break;
      case Ipopt::Invalid_Number_Detected: s.status = SolveStatus::kNonFinite; break;
      default: s.status = SolveStatus::kFailed;
    }
    s.max_violation = 0;
    s.workspace_slack = 0;
    // The callback sees the clock only between iterations: a solve that ended past the deadline is late too.
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (Usable(s.status) && elapsed > deadline) s.status = SolveStatus::kDeadline;
    // A point stopped at the deadline is measured as well: how far its dynamics are from holding.
    if (s.status == SolveStatus::kDeadline && have_point && s.z.allFinite())
      s.max_violation = Violation(s.z, x0);
    if (Usable(s.status)) {
      if (!s.z.allFinite()) {
        s.status = SolveStatus::kNonFinite;
      } else {
        s.max_violation = Violation(s.z, x0);
        if (ocp.workspace_slacks()) s.workspace_slack = s.z.tail(ocp.num_slacks()).maxCoeff();
        for (int k = 1; k <= N && ocp.smooth_workspace(); ++k) {
          s.workspace_slack =
              std::max(s.workspace_slack, ocp.WorkspaceExcess(s.z.segment<kStateSize>(ocp.state_index(k))));
        }
        // Ipopt promises constr_viol_tol (= tolerance) on success; twice that is a violation.
        if (s.max_violation > 2 * options.tolerance) s.status = SolveStatus::kConstraintViolation;
      }
    }
    const bool keepable =
        Usable(s.status) ||
        (s.status == SolveStatus::kDeadline && have_point && s.z.allFinite() && s.z_lower.allFinite() &&
         s.z_upper.allFinite() && s.lambda.allFinite() && s.iterations >= 1);
    same_structure = keepable && (same_structure || s.iterations >= 1);
    return keepable;
  }

  // The next Ipopt run starts from PrepareNext's point and multipliers (same sizes: no allocation).
  void StartFromPrepared() {
    start_z = prepared_z;
    start_zl = prepared_zl;
    start_zu = prepared_zu;
    start_lambda = prepared_lambda;
  }

  // A solution's point and multipliers into *z, *zl, *zu, *lambda (of the same sizes after the first: no
  // allocation).
  static void TakePoint(const NmpcSolution& s, Eigen::VectorXd* z, Eigen::VectorXd* zl, Eigen::VectorXd* zu,
                        Eigen::VectorXd* lambda) {
    *z = s.z;
    *zl = s.z_lower;
    *zu = s.z_upper;
    *lambda = s.lambda;
  }

  // The terminal cost toward p0 with the elbow, computed when either changed.
  void UpdateTerminal(const Eigen::Vector2d& p0, Elbow elbow) {
    if (have_terminal && p0 == terminal_p0 && elbow == terminal_elbow) return;
    terminal = ocp.Terminal(p0, elbow);
    terminal_p0 = p0;
    terminal_elbow = elbow;
    have_terminal = true;
  }

  // Largest violation of the dynamics, the path constraints and the bounds by z.
  double Violation(const Eigen::VectorXd& z, const State<double>& x0) const {
    const int N = ocp.horizon();
    double v = (z.segment<kStateSize>(0) - x0).cwiseAbs().maxCoeff();
    const State<double> slo = ocp.state_lower(), shi = ocp.state_upper();
    const Eigen::Vector3d plo = ocp.path_lower(), phi = ocp.path_upper();
    for (int k = 0; k <= N; ++k) {
      const State<double> x = z.segment<kStateSize>(ocp.state_index(k));
      if (k < N) {
        const Vec2<double> u = z.segment<kControlSize>(ocp.control_index(k));
        v = std::max(v, (z.segment<kStateSize>(ocp.state_index(k + 1)) - ocp.Step(k, x, u)).cwiseAbs().maxCoeff());
        v = std::max(v, (u - ocp.control_upper()).maxCoeff());
        v = std::max(v, (ocp.control_lower() - u).maxCoeff());
      }
      if (k >= 1) {
        v = std::max(v, (x - shi).maxCoeff());
        v = std::max(v, (slo - x).maxCoeff());
        if (ocp.smooth_workspace()) continue;  // a cost, not a constraint (its excess is reported apart)
        const Eigen::Vector3d g = ocp.PathConstraint(x);
        // Soft workspace: the slacks are part of the solution (reported apart); what they cover is allowed.
        const Eigen::Vector3d s = ocp.workspace_slacks() ? Eigen::Vector3d(z.segment<kPathConstraints>(ocp.slack_index(k)))
                                                       : Eigen::Vector3d::Zero();
        v = std::max(v, (g - s - phi).maxCoeff());
        v = std::max(v, (plo - g - s).maxCoeff());
        if (ocp.workspace_slacks()) v = std::max(v, -s.minCoeff());
      }
    }
    return v;
  }

  const OptimalControlProblem& ocp;
  const NmpcSolverOptions options;
  bool priming = false;  // SolveUnhurried's solve: no injected fault, kPrimingDeadline
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<internal::OcpNlp> nlp;
  bool first = true;            // OptimizeTNLP once, ReOptimizeTNLP after
  bool same_structure = false;  // warm_start_same_structure for the next solve
  bool have_previous = false;
  static constexpr int kMaxWarmFailures = 3;
  int warm_failures = 0;  // unusable warm solves in a row
  Eigen::VectorXd prev_z, prev_zl, prev_zu, prev_lambda;
  bool have_terminal = false;
  Eigen::Vector2d terminal_p0 = Eigen::Vector2d::Constant(NAN);
  Elbow terminal_elbow = Elbow::kPositive;
  TerminalCost terminal;
  double warm_mu_init = 1e-6;
  std::vector<std::pair<std::string, std::string>> overrides;
  // PrepareNext's start for a solve with prepared_shift toward prepared_p0.
  bool have_prepared = false;
  double prepared_shift = 0;
  Eigen::Vector2d prepared_p0 = Eigen::Vector2d::Zero();
  Elbow prepared_elbow = Elbow::kPositive;
  Eigen::VectorXd prepared_z, prepared_zl, prepared_zu, prepared_lambda;
  std::vector<ControlGain> prepared_gains;
  NmpcSolution prepare_solution;     // PrepareNext's advanced-step solve
  double prepare_gains_seconds = 0;  // s, wall clock of the last preparation's gains
  double prepare_base_seconds = 0;   // s, of the last preparation but its advanced-step solve
  // The start of the solve Ipopt runs next (its get_starting_point reads them through the NLP).
  Eigen::VectorXd start_z, start_zl, start_zu, start_lambda;
  InjectedFault fault = InjectedFault::kNone;
  int fault_count = 0;
  double stall_seconds = 0;
  NmpcSolution solution;
};

NmpcSolver::NmpcSolver(const OptimalControlProblem& ocp, const NmpcSolverOptions& options) {
  SCARA_THROW_UNLESS(std::isfinite(options.max_solve_time) && options.max_solve_time > 0 &&
                         options.max_iterations >= 1 && std::isfinite(options.tolerance) && options.tolerance > 0,
                     "NmpcSolver: max_solve_time > 0 s, max_iterations >= 1 and tolerance > 0 expected, got "
                         << options.max_solve_time << ", " << options.max_iterations << ", " << options.tolerance);
  impl_ = std::make_unique<Impl>(ocp, options);
}
NmpcSolver::~NmpcSolver() = default;

void NmpcSolver::Reset() {
  impl_->have_previous = false;
  impl_->have_prepared = false;
}

const NmpcSolution& NmpcSolver::SolveUnhurried(const State<double>& x0, const Eigen::Vector2d& p0) {
  Impl& m = *impl_;
  // Restored however Solve ends (it throws on a non-finite state).
  struct Unhurried {
    Impl& m;
    const int faults;
    explicit Unhurried(Impl& impl) : m(impl), faults(impl.fault_count) {
      m.fault_count = 0;
      m.priming = true;
    }
    ~Unhurried() {
      m.priming = false;
      m.fault_count = faults;
    }
  } unhurried(m);
  Reset();
  return Solve(x0, p0, 0.0, false);
}

bool NmpcSolver::Prime(const State<double>& x0, const Eigen::Vector2d& p0) {
  const bool usable = Usable(SolveUnhurried(x0, p0).status);
  Reset();
  return usable;
}

bool NmpcSolver::PrepareNext(const Eigen::Vector2d& p0, double shift, double max_seconds) {
  Impl& m = *impl_;
  const auto start = std::chrono::steady_clock::now();
  m.have_prepared = false;
  SCARA_THROW_UNLESS(p0.allFinite() && std::isfinite(shift) && shift >= 0,
                     "NmpcSolver::PrepareNext: the set point and the shift (>= 0 s) must be finite");
  SCARA_THROW_UNLESS(!(max_seconds < 0),
                     "NmpcSolver::PrepareNext: max_seconds must be >= 0 s, got " << max_seconds);
  if (!m.options.warm_start || !m.CanWarmStart(shift)) return false;
  // Not begun when the last preparation's shift and gains, with half again as margin, would not fit.
  if (max_seconds <= 1.5 * m.prepare_base_seconds) return false;
  // The terminal cost the solve will have, unless its state turns the elbow over (then it is not used).
  const Elbow elbow = m.prev_z[1] >= 0 ? Elbow::kPositive : Elbow::kNegative;
  m.UpdateTerminal(p0, elbow);
  if (!m.ShiftedStart(shift, p0, &m.prepared_z, &m.prepared_zl, &m.prepared_zu, &m.prepared_lambda,
                      nullptr)) {
    return false;
  }
  const auto elapsed = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  // Advanced step: the next problem solved for the shifted plan's own x_0, the state the plan predicts for
  // the next solve, within what is left but the gains' time (with half again as margin). Its point, when it
  // can be a start, replaces the shifted one; the solve then starts from it moved to its x_0 by its gains.
  NmpcSolution& pre = m.prepare_solution;  // its vectors keep their memory from one preparation to the next
  pre.status = SolveStatus::kFailed;
  pre.ipopt_status.clear();
  pre.iterations = 0;
  pre.solve_time = pre.callback_time = 0;
  pre.kept = pre.warm_started = false;
  double solve_seconds = 0;
  if (m.options.advanced_step) {
    const double budget =
        std::min(m.options.max_solve_time, max_seconds - elapsed() - 1.5 * m.prepare_gains_seconds);
    if (budget > 0) {
      const auto solve_start = std::chrono::steady_clock::now();
      const State<double> x_predicted = m.prepared_z.segment<kStateSize>(m.ocp.state_index(0));
      m.StartFromPrepared();
      if (m.RunIpopt(x_predicted, p0, true, InjectedFault::kNone, solve_start, budget, true, &pre)) {
        Impl::TakePoint(pre, &m.prepared_z, &m.prepared_zl, &m.prepared_zu, &m.prepared_lambda);
        pre.kept = true;
      }
      pre.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start).count();
      solve_seconds = pre.solve_time;
    }
  }
  const double gains_start = elapsed();
  if (m.options.warm_start_feedback) {
    m.StartGains({m.prepared_z, m.prepared_zl, m.prepared_zu, m.prepared_lambda}, p0, &m.prepared_gains);
    m.prepare_gains_seconds = elapsed() - gains_start;
  } else {
    m.prepared_gains.clear();
  }
  // Moved to the solve's x_0, the start's other stages change too: their derivatives are prepared only
  // for a start that stays as it is prepared.
  if (m.prepared_gains.empty()) m.nlp->PrepareDerivatives(m.prepared_z, p0);
  m.prepare_base_seconds = elapsed() - solve_seconds;
  m.prepared_shift = shift;
  m.prepared_p0 = p0;
  m.prepared_elbow = elbow;
  m.have_prepared = true;
  return true;
}

const NmpcSolution& NmpcSolver::prepare_solution() const { return impl_->prepare_solution; }

void NmpcSolver::InjectFault(InjectedFault fault, int count, double stall_seconds) {
  SCARA_THROW_UNLESS(count >= 0 && std::isfinite(stall_seconds) && stall_seconds >= 0,
                     "NmpcSolver::InjectFault: count >= 0 and stall_seconds >= 0 expected, got "
                         << count << ", " << stall_seconds);
  impl_->fault = fault;
  impl_->fault_count = count;
  impl_->stall_seconds = stall_seconds;
}

void NmpcSolver::SetIpoptOption(const std::string& name, const std::string& value) {
  SCARA_THROW_UNLESS(name != "warm_start_init_point",
                     "Ipopt option 'warm_start_init_point': set by the solver per solve (use warm_start)");
  SCARA_THROW_UNLESS(name != "warm_start_same_structure",
                     "Ipopt option 'warm_start_same_structure': set by the solver per solve");
  if (name == "mu_init") {  // the warm starts' barrier; cold solves keep 0.1
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    SCARA_THROW_UNLESS(end != value.c_str() && *end == '\0' && v > 0,
                       "Ipopt option 'mu_init': expected a number > 0, got '" << value << "'");
    impl_->warm_mu_init = v;
    return;
  }
  impl_->Set(name, value);
  impl_->overrides.emplace_back(name, value);
  impl_->ReadTermination();
}

const NmpcSolution& NmpcSolver::last() const { return impl_->solution; }
const OptimalControlProblem& NmpcSolver::ocp() const { return impl_->ocp; }
const NmpcSolverOptions& NmpcSolver::options() const { return impl_->options; }
const TerminalCost& NmpcSolver::terminal() const { return impl_->terminal; }

const NmpcSolution& NmpcSolver::Solve(const State<double>& x0, const Eigen::Vector2d& p0, double shift,
                                      bool warm_start, double max_seconds) {
  Impl& m = *impl_;
  const auto start = std::chrono::steady_clock::now();
  const OptimalControlProblem& ocp = m.ocp;
  const int N = ocp.horizon();
  SCARA_THROW_UNLESS(x0.allFinite() && p0.allFinite() && std::isfinite(shift) && shift >= 0,
                     "NmpcSolver::Solve: the state, the set point and the shift (>= 0 s) must be finite");
  SCARA_THROW_UNLESS(!(max_seconds < 0), "NmpcSolver::Solve: max_seconds must be >= 0 s, got " << max_seconds);
  const double deadline = m.priming ? kPrimingDeadline : std::min(m.options.max_solve_time, max_seconds);
  const Elbow elbow = x0[1] >= 0 ? Elbow::kPositive : Elbow::kNegative;
  m.UpdateTerminal(p0, elbow);
  bool warm = warm_start && m.CanWarmStart(shift);
  Eigen::VectorXd& z = m.start_z;
  Eigen::VectorXd& zl = m.start_zl;
  Eigen::VectorXd& zu = m.start_zu;
  Eigen::VectorXd& lambda = m.start_lambda;
  const bool use_prepared = warm && m.have_prepared && m.prepared_shift == shift && m.prepared_p0 == p0 &&
                            m.prepared_elbow == elbow;
  m.have_prepared = false;
  if (use_prepared) {  // PrepareNext's start, finite by construction
    m.StartFromPrepared();
    m.FollowToState(m.prepared_gains, x0, &z);
  } else if (warm) {
    std::vector<ControlGain> gains;
    warm = m.ShiftedStart(shift, p0, &z, &zl, &zu, &lambda, m.options.warm_start_feedback ? &gains : nullptr);
    if (warm) m.FollowToState(gains, x0, &z);
  }
  if (!warm) {
    z = Eigen::VectorXd::Zero(ocp.num_variables());
    for (int k = 0; k <= N; ++k) z.segment<kStateSize>(ocp.state_index(k)) = x0;
    if (ocp.workspace_slacks()) {  // slacks that make the held state feasible
      const Eigen::Vector3d g = ocp.PathConstraint(x0);
      const Eigen::Vector3d s0 = (g - ocp.path_upper()).cwiseMax(ocp.path_lower() - g).cwiseMax(0.0);
      for (int k = 1; k <= N; ++k) z.segment<kPathConstraints>(ocp.slack_index(k)) = s0;
    }
  }
  const InjectedFault fault = m.fault_count > 0 ? m.fault : InjectedFault::kNone;
  if (m.fault_count > 0) --m.fault_count;
  if (fault == InjectedFault::kStall)
    std::this_thread::sleep_for(std::chrono::duration<double>(m.stall_seconds));

  NmpcSolution& s = m.solution;
  // A usable solution becomes the next warm start, and so does one stopped at its deadline with a finite
  // point (the next solve goes on from it: at start-up a cold solve longer than the deadline is finished over
  // several samples); after a failure the next solve starts from the last kept one, shifted by the
  // accumulated time (the caller passes it).
  s.kept = m.RunIpopt(x0, p0, warm, fault, start, deadline, false, &s);
  s.prepared = use_prepared;
  m.warm_failures = s.kept || !warm ? 0 : m.warm_failures + 1;
  if (s.kept) {
    Impl::TakePoint(s, &m.prev_z, &m.prev_zl, &m.prev_zu, &m.prev_lambda);
    m.have_previous = true;
  }
  s.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace scara
