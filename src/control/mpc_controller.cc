#include "scara/control/mpc_controller.h"

#include <pthread.h>
#include <sched.h>
#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <iomanip>
#include <limits>
#include <mutex>
#include <ostream>
#include <thread>

#include "scara/common/error.h"
#include "scara/common/statistics.h"
#include "scara/common/riccati.h"
#include "scara/model/arm_kinematics.h"

namespace scara {

namespace {
// The solver's options: in the threaded mode a solve that runs past max_plan_age would deliver a plan too old
// to follow, so that is its deadline too.
NmpcSolverOptions SolverOptions(const MpcParams& m) {
  NmpcSolverOptions o = m.solver;
  if (m.schedule.mode == MpcParams::Mode::kThreaded) {
    o.max_solve_time = std::min(m.solver.max_solve_time, m.schedule.max_plan_age);
  }
  return o;
}

// The priming solve's problem (NmpcSolver::Prime): the pendulum tilted by 0.05 rad (so that the solve takes
// steps) at rest over the centre of the workspace's box, moved onto the middle of the reach annulus when the
// centre lies outside it; the set point there.
State<double> PrimingState(const RobotFile& robot, Eigen::Vector2d* p0) {
  const WorkspaceParams& w = robot.workspace;
  Eigen::Vector2d p(0.5 * (w.x_min + w.x_max), 0.5 * (w.y_min + w.y_max));
  const double r = p.norm();
  if (r < w.reach_min || r > w.reach_max) {
    const double mid = 0.5 * (w.reach_min + w.reach_max);
    p = r > 0 ? Eigen::Vector2d(p * (mid / r)) : Eigen::Vector2d(mid, 0.0);
  }
  *p0 = p;
  State<double> x = State<double>::Zero();
  x.head<2>() = InverseKinematics<double>(robot.model.arm, p, Elbow::kPositive);
  x[2] = 0.05;
  return x;
}
}  // namespace

// The threaded mode's solver thread: it waits for a request (the newest estimate the loop posted, at most one
// solve start per solver_period of controller time), solves it (from the predicted state, with
// delay_compensation) warm-started from its last usable solution shifted by the time between their node-0
// times, and publishes the plan with its gains. The loop only ever swaps small things under the mutex; it
// never waits for a solve.
class MpcController::SolverThread {
 public:
  // `start`: a plan the solver's kept solution made before the first sample (MpcController::Start; node 0 at
  // start.t0), which the first solves predict along and warm-start from; or none (start.valid false).
  SolverThread(NmpcSolver& solver, const MpcParams& params, double sample_period, int cpu, const Plan& start)
      : solver_(solver),
        follower_(solver.ocp(), params.schedule.max_plan_age),
        params_(params),
        T_(sample_period),
        cpu_(cpu),
        start_(start),
        worker_([this] { Run(); }) {}
  ~SolverThread() { Stop(); }

  void Post(const State<double>& x, double t, const Eigen::Vector2d& p0) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      request_ = Request{x, t, p0};
      has_request_ = true;
    }
    wake_.notify_one();
  }

  // The newest plan finished since the last call, if any. Rethrows what the solver thread threw.
  bool Take(Plan* plan) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (error_) std::rethrow_exception(error_);
    if (!fresh_) return false;
    *plan = std::move(newest_);
    fresh_ = false;
    return true;
  }

  // Joins the thread (the solve under way is finished first) and hands over its records.
  std::vector<MpcSolveRecord> Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    if (worker_.joinable()) worker_.join();
    return std::move(records_);
  }

 private:
  struct Request {
    State<double> x;
    double t = 0;
    Eigen::Vector2d p0;
  };

  void Run() {
    // The loop's samples come first: a solver thread woken by Post must not preempt the loop on its core
    // (measured: with the default policy every sample that started a solve took 1.5 ms instead of 10 us).
    // SCHED_BATCH threads do not preempt on wake-up and need no privileges; failure leaves the default.
    sched_param batch{};
    batch.sched_priority = 0;
    pthread_setschedparam(pthread_self(), SCHED_BATCH, &batch);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      records_.reserve(kReservedRecords);
    }
    if (cpu_ >= 0 && cpu_ < CPU_SETSIZE) {  // a core of its own on a robot (control.realtime.solver_cpu)
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu_, &set);
      pthread_setaffinity_np(pthread_self(), sizeof set, &set);  // not permitted / no such CPU: any core
    }
    double last_start = -std::numeric_limits<double>::infinity();
    double last_usable_t0 = start_.valid ? start_.t0 : 0.0;
    bool have_usable = start_.valid;
    double last_kept_t0 = last_usable_t0;  // s, node 0's time of the solve the next warm start shifts from
    bool have_kept = start_.valid;
    // The plans the loop follows while the next is solved: `last`, the newest published, and before its
    // node 0's time `previous`.
    Plan previous, last = start_;
    EquilibriumGain cache;
    std::vector<double> latencies;  // s, the last kLatencyWindow solve times (wall clock = controller time)
    for (;;) {
      Request r;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] {
          return stop_ || (has_request_ && request_.t >= last_start + params_.schedule.solver_period - 1e-9);
        });
        if (stop_) return;
        r = request_;
        has_request_ = false;
      }
      last_start = r.t;
      try {
        // delay_compensation: solve from the state predicted for when the plan will be there, the median of
        // the recent solve times ahead, and never before the last plan's node 0 (node times stay ordered, so
        // the warm start's shift is theirs); the loop takes the plan up from then on.
        State<double> x0 = r.x;
        double ahead = 0.0;
        if (params_.schedule.delay_compensation) {
          ahead = std::max(Latency(latencies), have_usable ? last_usable_t0 - r.t : 0.0);
          if (ahead > 0 && !follower_.Predict(previous, last, r.t, r.x, ahead, T_, &x0)) {
            ahead = 0;
          }
        }
        const double t0 = r.t + ahead;
        Plan plan;
        const MpcSolveRecord record =
            SolveForPlan(solver_, x0, r.p0, have_kept ? std::max(0.0, t0 - last_kept_t0) : 0.0,
                         std::numeric_limits<double>::infinity(), t0, r.t, params_, T_, &cache, &plan);
        const NmpcSolution& s = solver_.last();
        if (s.kept) {  // the next warm start shifts from this solve's node 0
          last_kept_t0 = t0;
          have_kept = true;
        }
        latencies.push_back(s.solve_time);
        if (latencies.size() > kLatencyWindow) latencies.erase(latencies.begin());
        const bool usable = plan.valid;
        if (usable) {  // the thread's own copies first: the copy allocates, and the loop must not wait for it
          previous = std::move(last);
          last = plan;
          last_usable_t0 = t0;
          have_usable = true;
        }
        // Under the lock only moves and a push into reserved room: the loop takes this mutex every sample.
        std::lock_guard<std::mutex> lock(mutex_);
        records_.push_back(record);
        if (usable) {  // published for the loop
          newest_ = std::move(plan);
          fresh_ = true;
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        error_ = std::current_exception();
        return;
      }
    }
  }

  // The prediction's horizon: the median of the recent solve times rounded up to whole samples, at most half
  // of max_plan_age (whole samples too); 0 before any solve. (A high quantile is dominated by the few solves
  // that ride a constraint for tens of iterations: predicting that far makes every plan wait, measured.)
  static constexpr std::size_t kLatencyWindow = 20;
  static constexpr std::size_t kReservedRecords = 1 << 16;  // solves: 10 min at 100 solves/s before it grows
  double Latency(const std::vector<double>& latencies) const {
    if (latencies.empty()) return 0.0;
    const double samples = std::ceil(Quantile(latencies, 0.5) / T_ - 1e-9);
    const double most = std::max(1.0, std::floor(0.5 * params_.schedule.max_plan_age / T_ + 1e-9));
    return std::min(std::max(samples, 1.0), most) * T_;
  }

  NmpcSolver& solver_;
  const PlanFollower follower_;
  const MpcParams params_;
  const double T_;  // s, the loop's sample period
  const int cpu_;   // -1: any
  const Plan start_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool has_request_ = false;
  Request request_;
  bool fresh_ = false;
  Plan newest_;
  std::vector<MpcSolveRecord> records_;
  std::exception_ptr error_;
  std::thread worker_;  // last: starts once everything above exists
};

MpcController::MpcController(const RobotFile& robot)
    : robot_(robot),
      ocp_(std::make_unique<OptimalControlProblem>(robot.model, robot.workspace, robot.control.mpc.problem)),
      solver_(std::make_unique<NmpcSolver>(*ocp_, SolverOptions(robot.control.mpc))),
      follower_(*ocp_, robot.control.mpc.schedule.max_plan_age),
      fallback_(robot.model, robot.control.lqr, robot.control.sample_period) {}

MpcController::~MpcController() { StopThread(); }

void MpcController::StopThread() {
  if (!thread_) return;
  std::vector<MpcSolveRecord> done = thread_->Stop();
  records_.insert(records_.end(), done.begin(), done.end());
  thread_.reset();
}

void MpcController::SetComputeBudget(double seconds) {
  SCARA_THROW_UNLESS(seconds >= 0, "MpcController::SetComputeBudget: expected a budget >= 0 s, got " << seconds);
  compute_budget_s_ = seconds;
}

void MpcController::SetCommandDelay(double seconds) {
  SCARA_THROW_UNLESS(std::isfinite(seconds) && seconds >= 0 && seconds <= robot_.control.sample_period,
                     "MpcController::SetCommandDelay: expected a delay in [0, "
                         << robot_.control.sample_period << "] s (at most the sample period), got " << seconds);
  command_delay_s_ = seconds;
}

double MpcController::NextSynchronousShift() const {
  // The next sample predicts unless it is the first, so its node 0 is command_delay_s_ after it.
  return since_kept_ + (records_.empty() ? 0.0 : command_delay_s_) - kept_delay_s_;
}

void MpcController::Reset() {
  StopThread();
  // Ipopt's set-up of the problem, the KKT analysis and first-touch memory are paid once, here, rather than
  // by the run's first solve (which on a robot would miss its samples: docs/realtime.md).
  Eigen::Vector2d p0;
  const State<double> x0 = PrimingState(robot_, &p0);
  solver_->Prime(x0, p0);
  since_kept_ = 0;
  kept_t0_ = NAN;
  fallbacks_ = 0;
  records_.clear();
  plan_ages_.clear();
  // Room for a run of 2 min at 500 Hz, so that the loop does not allocate for its statistics.
  records_.reserve(1 << 16);
  plan_ages_.reserve(1 << 16);
  time_ = 0;
  next_solve_ = 0;
  active_ = Plan{};
  pending_ = Plan{};
  request_ = PrepareRequest{};
  prepared_ = Plan{};
  prepared_stopped_ = false;
  followed_ = Plan{};
  plan_seconds_ = 0;
  compute_budget_s_ = std::numeric_limits<double>::infinity();
  kept_delay_s_ = 0;
}

void MpcController::Start(const StateEstimate& estimate, const Setpoint& setpoint) {
  SCARA_THROW_UNLESS(time_ == 0 && records_.empty(),
                     "MpcController::Start: expected after Reset and before the first sample (" << records_.size()
                                                                                              << " solves made)");
  const MpcParams& m = robot_.control.mpc;
  const double T = robot_.control.sample_period;
  const State<double> x = estimate.AsState();
  const Eigen::Vector2d& p0 = setpoint.p_pivot_W;
  const MpcParams::Mode mode = m.schedule.mode;
  StopThread();  // after Reset none runs; a second Start's solve must not run beside the first one's thread
  // Nothing moves before the first sample's command: its state is this one, so the solve's node 0 is the
  // first sample (controller time 0). Not a sample's solve: no record.
  const NmpcSolution& s = solver_->SolveUnhurried(x, p0);
  Plan plan;
  MpcSolveRecord unused = MpcSolveRecord::Of(s, -1);
  if (Usable(s.status)) MakePlan(*solver_, s, time_, time_, p0, m, T, &equilibrium_gain_, &plan, &unused);
  switch (mode) {
    case MpcParams::Mode::kSynchronous:  // the first sample's solve continues from it, else follows its plan
      since_kept_ = 0;
      kept_delay_s_ = 0;
      followed_ = plan;
      followed_p0_ = p0;
      request_ = PrepareRequest{false, x, s.u0(), p0, NAN};
      PrepareNextSolve(std::numeric_limits<double>::infinity(), std::chrono::steady_clock::now());
      break;
    case MpcParams::Mode::kPipelined:  // the first sample is answered with it; the next solve shifts by T
      since_kept_ = s.kept ? T : 0.0;
      prepared_ = plan;
      prepared_stopped_ = false;
      request_ = PrepareRequest{false, x, s.u0(), p0, NAN};
      PrepareNextSolve(std::numeric_limits<double>::infinity(), std::chrono::steady_clock::now());
      break;
    case MpcParams::Mode::kAsynchronous:  // followed from the first sample until the first solve's plan
      active_ = plan;
      if (s.kept) kept_t0_ = time_;
      break;
    case MpcParams::Mode::kThreaded:
      // Followed from the first sample; the solver thread starts here, from it, rather than in the first
      // sample: creating a thread (under mlockall every page of its stack is faulted in) costs about a sample
      // period. (Without Start the first sample creates it.)
      active_ = plan;
      thread_ = std::make_unique<SolverThread>(*solver_, m, T, solver_cpu_, plan);
      break;
  }
}

void MpcController::Finish() { StopThread(); }

MpcSolveRecord MpcSolveRecord::Of(const NmpcSolution& s, long sample) {
  MpcSolveRecord rec;
  rec.sample = sample;
  rec.status = s.status;
  rec.iterations = s.iterations;
  rec.solve_time = s.solve_time;
  rec.deadline = s.deadline;
  rec.callback_time = s.callback_time;
  rec.warm_started = s.warm_started;
  rec.prepared = s.prepared;
  rec.applied = Usable(s.status);
  rec.workspace_slack = s.workspace_slack;
  rec.max_violation = s.max_violation;
  return rec;
}

bool MpcController::AnswersWithStoppedPoint(const NmpcSolution& s) const {
  return robot_.control.mpc.schedule.stopped_solve == MpcParams::StoppedSolve::kIterate &&
         s.status == SolveStatus::kDeadline && s.kept && s.warm_started;
}

ControlOutput MpcController::FromTorque(const State<double>& x, const Eigen::Vector2d& tau,
                                        ControlLaw law) const {
  ControlOutput out;
  out.law = law;
  out.tau_rigid_body = tau;
  const Vec4<double> ddQ = ocp_->model().Accelerations<double>(x, Vec2<double>(tau));
  out.ddq_desired = ddQ.head<2>();
  const ArmParams& arm = robot_.model.arm;
  const Vec2<double> q = x.head<2>(), dq = x.segment<2>(4);
  out.pivot_acceleration_W = Jacobian<double>(arm, q) * out.ddq_desired + JacobianDotTimesQdot<double>(arm, q, dq);
  return out;
}

ControlOutput MpcController::Compute(const StateEstimate& estimate, const Setpoint& setpoint) {
  if (robot_.control.mpc.schedule.mode == MpcParams::Mode::kPipelined) return ComputePipelined(estimate, setpoint);
  if (robot_.control.mpc.schedule.mode == MpcParams::Mode::kAsynchronous) return ComputeAsynchronous(estimate, setpoint);
  if (robot_.control.mpc.schedule.mode == MpcParams::Mode::kThreaded) return ComputeThreaded(estimate, setpoint);
  const State<double> x = estimate.AsState();
  const double now = time_;
  const double T = robot_.control.sample_period;
  time_ += T;
  // The command takes effect command_delay_s_ after the state, the previous one acting until then: the solve
  // starts from the state predicted for then (the first sample's command has none before it: nothing moves
  // until it, and its solve continues the start-up solve from this state).
  const double delay = records_.empty() ? 0.0 : command_delay_s_;
  const State<double> x0 = delay > 0 ? ocp_->Integrate(x, request_.tau, delay) : x;
  const NmpcSolution& s = solver_->Solve(x0, setpoint.p_pivot_W, since_kept_ + delay - kept_delay_s_,
                                         robot_.control.mpc.solver.warm_start, compute_budget_s_);
  records_.push_back(MpcSolveRecord::Of(s, std::lround(now / T)));
  const bool applied = Usable(s.status);
  since_kept_ = s.kept ? T : since_kept_ + T;
  if (s.kept) kept_delay_s_ = delay;
  ControlOutput out;
  Eigen::Vector2d tau;
  if (applied) {
    out = FromTorque(x, s.u0(), ControlLaw::kMpc);
  } else if (AnswersWithStoppedPoint(s)) {
    // Not made a plan: the plan followed stays a solution's.
    out = FromTorque(x, s.u0(), ControlLaw::kIterate);
  } else if (followed_.valid && followed_p0_ == setpoint.p_pivot_W &&
             follower_.Torque(followed_, now + delay, x0, &tau)) {  // the plan where the command acts
    out = FromTorque(x, tau, ControlLaw::kPlan);
  } else {
    ++fallbacks_;
    out = fallback_.Compute(estimate, setpoint);
  }
  // For Prepare: the next solve's set point, and the plan of this solve (node 0 at now + delay) when it is
  // applied; for the next sample's prediction, the torque that acts until its command does.
  request_ = PrepareRequest{true, x0, out.tau_rigid_body, setpoint.p_pivot_W, applied ? now + delay : NAN};
  return out;
}

ControlOutput MpcController::ComputePipelined(const StateEstimate& estimate, const Setpoint& setpoint) {
  const State<double> x = estimate.AsState();
  const double now = time_;
  time_ += robot_.control.sample_period;
  Eigen::Vector2d tau;
  ControlOutput out;
  // The plan Prepare solved for this sample (node 0 at `now`), if it is usable (or of the point its solve
  // stopped at) and for this set point; else the last plan that served, with its local feedback, while it is
  // younger than max_plan_age; else the LQR. A stopped point's plan serves this sample only: the plan
  // followed stays a solution's.
  if (prepared_.valid && request_.p0 == setpoint.p_pivot_W && follower_.Torque(prepared_, now, x, &tau)) {
    out = FromTorque(x, tau, prepared_stopped_ ? ControlLaw::kIterate : ControlLaw::kMpc);
    if (!prepared_stopped_) {
      std::swap(followed_, prepared_);  // buffers exchanged, nothing allocated
      followed_p0_ = request_.p0;
    }
  } else if (followed_.valid && followed_p0_ == setpoint.p_pivot_W && follower_.Torque(followed_, now, x, &tau)) {
    out = FromTorque(x, tau, ControlLaw::kPlan);
  } else {
    ++fallbacks_;
    out = fallback_.Compute(estimate, setpoint);
  }
  prepared_.valid = false;
  request_ = PrepareRequest{true, x, out.tau_rigid_body, setpoint.p_pivot_W};
  return out;
}

void MpcController::Prepare(double available_s) {
  const auto start = std::chrono::steady_clock::now();
  const MpcParams::Mode mode = robot_.control.mpc.schedule.mode;
  if (mode == MpcParams::Mode::kSynchronous) {
    if (request_.valid) {
      if (!std::isnan(request_.applied_t0)) MakeFollowedPlan(available_s, start);
      PrepareNextSolve(available_s, start);
    }
    request_.valid = false;
    return;
  }
  if (mode != MpcParams::Mode::kPipelined || !request_.valid) return;
  request_.valid = false;
  const double T = robot_.control.sample_period;
  // The next sample's state: this sample's estimate under its command for one period on the nominal model
  // (the friction compensation added to the command cancels the friction the model leaves out).
  const State<double> x1 = ocp_->Integrate(request_.x, request_.tau, T);
  const MpcParams& m = robot_.control.mpc;
  const MpcSolveRecord record =
      SolveForPlan(*solver_, x1, request_.p0, since_kept_, std::max(0.0, available_s), time_, time_ - T, m, T,
                   &equilibrium_gain_, &prepared_);
  records_.push_back(record);
  const NmpcSolution& s = solver_->last();
  // A warm-started solve stopped at its deadline after an iteration or more: the plan of the point it stopped
  // at, with its gains, answers the next sample (stopped_solve iterate).
  prepared_stopped_ = false;
  if (!prepared_.valid && AnswersWithStoppedPoint(s)) {
    MpcSolveRecord unused = record;
    prepared_stopped_ =
        MakePlan(*solver_, s, time_, time_ - T, request_.p0, m, T, &equilibrium_gain_, &prepared_, &unused);
  }
  since_kept_ = s.kept ? T : since_kept_ + T;
  PrepareNextSolve(available_s, start);
}

void MpcController::MakeFollowedPlan(double available_s, std::chrono::steady_clock::time_point start) {
  // Only while it fits before the next sample: with a margin of half again the last plan's time, and never
  // with no time left. Otherwise the plan that served before stays the one to follow (within max_plan_age).
  const auto now = std::chrono::steady_clock::now();
  const double left = available_s - std::chrono::duration<double>(now - start).count();
  if (left <= 1.5 * plan_seconds_) return;
  // The applied solve's record is left as it is: its torque has gone out. A plan whose gains are not finite
  // is not made.
  MpcSolveRecord unused = records_.back();
  if (MakePlan(*solver_, solver_->last(), request_.applied_t0, request_.applied_t0, request_.p0, robot_.control.mpc,
               robot_.control.sample_period, &equilibrium_gain_, &prepared_, &unused)) {
    std::swap(followed_, prepared_);  // buffers exchanged
    followed_p0_ = request_.p0;
  }
  plan_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - now).count();
}

void MpcController::PrepareNextSolve(double available_s, std::chrono::steady_clock::time_point start) {
  if (!robot_.control.mpc.schedule.prepare_next_solve) return;
  // Within what is left before the next sample (NmpcSolver::PrepareNext does not begin what would not fit).
  const double left =
      available_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!(left > 0)) return;
  const bool synchronous = robot_.control.mpc.schedule.mode == MpcParams::Mode::kSynchronous;
  solver_->PrepareNext(request_.p0, synchronous ? NextSynchronousShift() : since_kept_, left);
}

std::vector<ControlGain> MpcController::LocalGains(const NmpcSolver& solver, const NmpcSolution& s,
                                                   const Eigen::Vector2d& p0, const MpcParams& params,
                                                   double T, EquilibriumGain* cache) {
  const OptimalControlProblem& ocp = solver.ocp();
  switch (params.schedule.local_feedback) {
    case MpcParams::LocalFeedback::kPlan:
      return PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(),
                               ConstraintCurvature::kTorqueLimits);
    case MpcParams::LocalFeedback::kPlanConstrained:
      return PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), ConstraintCurvature::kAll);
    case MpcParams::LocalFeedback::kNone:
      return {};
    case MpcParams::LocalFeedback::kEquilibrium:
      break;
  }
  const Elbow elbow = s.z[1] >= 0 ? Elbow::kPositive : Elbow::kNegative;
  if (p0 != cache->p0 || elbow != cache->elbow) {
    // The coupled model linearised at the upright rest over p0, discretised at the sample period, with the
    // stage cost's Hessian there (scaled from one interval to one sample) as Q and R.
    const EquilibriumLinearization lin = ocp.Linearize(p0, elbow);
    const StageHessian H = (T / ocp.params().interval) * lin.H;
    cache->K =
        SolveDiscreteLqr(DiscretizeZeroOrderHold(lin.A, lin.B, T), H.topLeftCorner<kStateSize, kStateSize>(),
                         H.bottomRightCorner<kControlSize, kControlSize>())
            .K;
    cache->p0 = p0;
    cache->elbow = elbow;
  }
  return std::vector<ControlGain>(ocp.horizon(), cache->K);
}

bool MpcController::MakePlan(const NmpcSolver& solver, const NmpcSolution& s, double t0, double t_state,
                             const Eigen::Vector2d& p0, const MpcParams& params, double T,
                             EquilibriumGain* cache, Plan* plan, MpcSolveRecord* record) {
  *plan = Plan{true, t0, t_state, s.z, LocalGains(solver, s, p0, params, T, cache)};
  for (const ControlGain& K : plan->K) {
    if (K.allFinite()) continue;
    *plan = Plan{};  // a gain that is not finite: the solve is not used
    record->status = SolveStatus::kNonFinite;
    record->applied = false;
    return false;
  }
  return true;
}

MpcSolveRecord MpcController::SolveForPlan(NmpcSolver& solver, const State<double>& x0, const Eigen::Vector2d& p0,
                                           double shift, double max_seconds, double t0, double t_state,
                                           const MpcParams& params, double T, EquilibriumGain* cache, Plan* plan) {
  const NmpcSolution& s = solver.Solve(x0, p0, shift, params.solver.warm_start, max_seconds);
  MpcSolveRecord record = MpcSolveRecord::Of(s, std::lround(t_state / T));
  if (!Usable(s.status) || !MakePlan(solver, s, t0, t_state, p0, params, T, cache, plan, &record)) *plan = Plan{};
  return record;
}

ControlOutput MpcController::ComputeAsynchronous(const StateEstimate& estimate, const Setpoint& setpoint) {
  const MpcParams& m = robot_.control.mpc;
  const double now = time_;
  time_ += robot_.control.sample_period;
  if (pending_.valid && now >= pending_.t_state + m.schedule.solver_period - 1e-9) {
    active_ = pending_;
    pending_.valid = false;
  }
  if (now >= next_solve_ - 1e-9) {
    // The plan takes over a solver_period from now: with delay_compensation it starts from the state
    // predicted for then, so that its node 0 is the present when it is first followed.
    const double T = robot_.control.sample_period;
    State<double> x0 = estimate.AsState();
    const double ahead = m.schedule.delay_compensation && follower_.Predict(active_, pending_, now, x0, m.schedule.solver_period, T, &x0)
                             ? m.schedule.solver_period
                             : 0.0;
    // The warm start shifts by the time between the node-0 times.
    const double shift = std::isnan(kept_t0_) ? 0.0 : std::max(0.0, now + ahead - kept_t0_);
    Plan plan;
    const MpcSolveRecord record =
        SolveForPlan(*solver_, x0, setpoint.p_pivot_W, shift, compute_budget_s_, now + ahead,
                     now, m, T, &equilibrium_gain_, &plan);
    if (plan.valid) pending_ = std::move(plan);
    if (solver_->last().kept) kept_t0_ = now + ahead;
    records_.push_back(record);
    next_solve_ = now + m.schedule.solver_period;
  }
  return FollowPlan(now, estimate, setpoint);
}

ControlOutput MpcController::ComputeThreaded(const StateEstimate& estimate, const Setpoint& setpoint) {
  const double now = time_;
  time_ += robot_.control.sample_period;
  if (!thread_)
    thread_ = std::make_unique<SolverThread>(*solver_, robot_.control.mpc, robot_.control.sample_period,
                                             solver_cpu_, Plan{});
  // A plan solved from a predicted state waits for its node 0's time (pending_); a newer one replaces it.
  Plan newest;
  if (thread_->Take(&newest)) {
    if (newest.t0 > now + 1e-9) {
      pending_ = std::move(newest);
    } else {
      active_ = std::move(newest);
      pending_.valid = false;
    }
  }
  if (pending_.valid && now >= pending_.t0 - 1e-9) {
    active_ = std::move(pending_);
    pending_.valid = false;
  }
  thread_->Post(estimate.AsState(), now, setpoint.p_pivot_W);
  return FollowPlan(now, estimate, setpoint);
}

ControlOutput MpcController::FollowPlan(double now, const StateEstimate& estimate, const Setpoint& setpoint) {
  const State<double> x = estimate.AsState();
  Eigen::Vector2d tau;
  if (!follower_.Torque(active_, now, x, &tau)) {
    ++fallbacks_;
    return fallback_.Compute(estimate, setpoint);
  }
  plan_ages_.push_back(now - active_.t_state);
  return FromTorque(x, tau, ControlLaw::kPlan);
}

MpcStatistics Summarize(const std::vector<MpcSolveRecord>& records) {
  MpcStatistics s;
  std::vector<double> times, iterations, share;
  for (const MpcSolveRecord& r : records) {
    ++s.solves;
    s.applied += r.applied;
    s.fallbacks += !r.applied;
    s.warm += r.warm_started;
    s.deadline_misses += r.status == SolveStatus::kDeadline;
    s.failures += !Usable(r.status) && r.status != SolveStatus::kDeadline;
    s.acceptable += r.status == SolveStatus::kAcceptable;
    s.max_iterations += r.status == SolveStatus::kMaxIterations;
    times.push_back(r.solve_time);
    iterations.push_back(r.iterations);
    if (r.solve_time > 0) share.push_back(r.callback_time / r.solve_time);
  }
  s.time_median = Quantile(times, 0.5);
  s.time_p90 = Quantile(times, 0.9);
  s.time_p99 = Quantile(times, 0.99);
  s.time_p999 = Quantile(times, 0.999);
  s.time_max = Quantile(times, 1.0);
  s.iterations_median = Quantile(iterations, 0.5);
  s.iterations_p99 = Quantile(iterations, 0.99);
  s.iterations_max = Quantile(iterations, 1.0);
  s.callback_share_median = Quantile(share, 0.5);
  return s;
}

void WriteSolvesCsv(const std::vector<MpcSolveRecord>& records, std::ostream& out) {
  out << "sample,status,iterations,solve_time,deadline,callback_time,warm_started,prepared,applied,"
         "workspace_slack,max_violation\n";
  out << std::setprecision(10);
  for (const MpcSolveRecord& r : records) {
    out << r.sample << "," << ToString(r.status) << "," << r.iterations << "," << r.solve_time << ","
        << r.deadline << "," << r.callback_time << "," << (r.warm_started ? 1 : 0) << ","
        << (r.prepared ? 1 : 0) << "," << (r.applied ? 1 : 0) << "," << r.workspace_slack << ","
        << r.max_violation << "\n";
  }
}

std::optional<MpcRunStatistics> MpcController::SolverStatistics() const {
  MpcRunStatistics s;
  s.mode = robot_.control.mpc.schedule.mode;
  s.sample_period = robot_.control.sample_period;
  s.solves = Summarize(records_);
  s.fallback_samples = fallbacks_;
  s.plan_age = {Quantile(plan_ages_, 0.5), Quantile(plan_ages_, 0.99), Quantile(plan_ages_, 1.0)};
  return s;
}

}  // namespace scara
