#include "ipopt_adapter.h"

#include <algorithm>
#include <cmath>

#include <coin/IpIpoptCalculatedQuantities.hpp>
#include <coin/IpIpoptData.hpp>

#include "scara/common/error.h"

namespace scara::internal {
namespace {

// Times the callbacks: the difference between a solve's wall clock and this is Ipopt and MUMPS.
class CallbackTimer {
 public:
  explicit CallbackTimer(double* total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  ~CallbackTimer() { *total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  double* total_;
  std::chrono::steady_clock::time_point start_;
};

// The quantile of the recent iterations' durations that a solve expects its next iteration to take at most
// (docs/performance.md "The real-time levers").
constexpr double kIterationQuantile = 0.95;

constexpr double kInfinity = 2e19;  // Ipopt's default nlp_upper_bound_inf is 1e19

double Finite(double v) { return std::isfinite(v) ? v : (v > 0 ? kInfinity : -kInfinity); }

}  // namespace

OcpNlp::OcpNlp(const OptimalControlProblem& ocp, const NmpcSolverOptions& options)
    : ocp_(ocp), hessian_(options.hessian), N_(ocp.horizon()), at_(N_), prepared_stages_(N_) {}

void OcpNlp::ResetCounters() {
  iterations_ = 0;
  deadline_hit_ = false;
  callback_seconds_ = 0;
  last_callback_ = 0;
  longest_iteration_ = 0;
  expected_iteration_ = iteration_times_.Quantile(kIterationQuantile);
  ending_iterate_ = -1;
}

void OcpNlp::SetProblem(const State<double>& x0, const Eigen::Vector2d& p0, const TerminalCost& terminal) {
  x0_ = x0;
  p0_ = p0;
  terminal_ = terminal;
  values_ = derivatives_ = false;
  point_.resize(0);
}

void OcpNlp::SetStart(const Eigen::VectorXd& z, bool warm, const Eigen::VectorXd& z_lower,
                      const Eigen::VectorXd& z_upper, const Eigen::VectorXd& lambda) {
  start_ = z;
  warm_ = warm;
  start_zl_ = z_lower;
  start_zu_ = z_upper;
  start_lambda_ = lambda;
}

bool OcpNlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                          IndexStyleEnum& index_style) {
  n = ocp_.num_variables();
  m = ocp_.num_constraints();
  nnz_jac_g = N_ * (kStateSize * kStageVars + kStateSize) +
              N_ * ocp_.num_path_rows() * (ocp_.workspace_slacks() ? 3 : 2);
  nnz_h_lag = N_ * (kStageVars * (kStageVars + 1) / 2) + kStateSize * (kStateSize + 1) / 2;
  index_style = TNLP::C_STYLE;
  return true;
}

bool OcpNlp::get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                             Ipopt::Number* g_l, Ipopt::Number* g_u) {
  const State<double> slo = ocp_.state_lower(), shi = ocp_.state_upper();
  const Vec2<double> ulo = ocp_.control_lower(), uhi = ocp_.control_upper();
  for (int k = 0; k <= N_; ++k) {
    for (int i = 0; i < kStateSize; ++i) {
      const int j = ocp_.state_index(k) + i;
      x_l[j] = k == 0 ? x0_[i] : Finite(slo[i]);  // x_0 is the estimate (a fixed variable)
      x_u[j] = k == 0 ? x0_[i] : Finite(shi[i]);
    }
    if (k < N_) {
      for (int i = 0; i < kControlSize; ++i) {
        x_l[ocp_.control_index(k) + i] = ulo[i];
        x_u[ocp_.control_index(k) + i] = uhi[i];
      }
    }
  }
  for (int i = 0; i < ocp_.num_slacks(); ++i) {
    x_l[ocp_.num_trajectory_variables() + i] = 0.0;
    x_u[ocp_.num_trajectory_variables() + i] = kInfinity;
  }
  for (int i = 0; i < ocp_.dynamics_row(N_); ++i) g_l[i] = g_u[i] = 0.0;
  const Eigen::Vector3d plo = ocp_.path_lower(), phi = ocp_.path_upper();
  for (int k = 1; k <= N_ && ocp_.num_path_rows() > 0; ++k) {
    for (int i = 0; i < kPathConstraints; ++i) {
      if (ocp_.workspace_slacks()) {
        g_l[ocp_.path_row(k) + i] = -kInfinity;  // g - s <= upper
        g_u[ocp_.path_row(k) + i] = phi[i];
        g_l[ocp_.path_row(k) + kPathConstraints + i] = plo[i];  // g + s >= lower
        g_u[ocp_.path_row(k) + kPathConstraints + i] = kInfinity;
      } else {
        g_l[ocp_.path_row(k) + i] = plo[i];
        g_u[ocp_.path_row(k) + i] = phi[i];
      }
    }
  }
  (void)n;
  (void)m;
  return true;
}

bool OcpNlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                                Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) {
  if (init_x) {
    for (int i = 0; i < n; ++i) x[i] = start_[i];
    for (int i = 0; i < kStateSize; ++i) x[i] = x0_[i];
  }
  if (init_z) {
    if (!warm_) return false;
    for (int i = 0; i < n; ++i) {
      z_L[i] = start_zl_[i];
      z_U[i] = start_zu_[i];
    }
  }
  if (init_lambda) {
    if (!warm_) return false;
    for (int i = 0; i < m; ++i) lambda[i] = start_lambda_[i];
  }
  return true;
}

void OcpNlp::Load(const Ipopt::Number* x, bool new_x) {
  const int n = ocp_.num_variables();
  if (!new_x && point_.size() == n) return;
  point_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  values_ = derivatives_ = false;
}

void OcpNlp::EnsureValues() {
  if (values_) return;
  for (int k = 0; k < N_; ++k) {
    at_.F[k] = ocp_.Step(k, point_.segment<kStateSize>(ocp_.state_index(k)),
                      point_.segment<kControlSize>(ocp_.control_index(k)));
  }
  for (int k = 1; k <= N_; ++k) at_.g[k] = ocp_.PathConstraint(point_.segment<kStateSize>(ocp_.state_index(k)));
  values_ = true;
}

void OcpNlp::PrepareDerivatives(const Eigen::VectorXd& z, const Eigen::Vector2d& p0) {
  const int n = ocp_.num_variables();
  SCARA_THROW_UNLESS(z.size() == n, "OcpNlp::PrepareDerivatives: " << n << " variables expected, got " << z.size());
  Stages& p = prepared_stages_;
  for (int k = 1; k < N_; ++k) {
    const State<double> xk = z.segment<kStateSize>(ocp_.state_index(k));
    const Vec2<double> uk = z.segment<kControlSize>(ocp_.control_index(k));
    p.F[k] = ocp_.Step(k, xk, uk, &p.dF[k]);
    p.r[k] = ocp_.StageResidual(k, xk, uk, p0, &p.dr[k]);
  }
  for (int k = 1; k <= N_; ++k) p.g[k] = ocp_.PathConstraint(z.segment<kStateSize>(ocp_.state_index(k)), &p.dg[k]);
  prepared_point_ = z;
  prepared_p0_ = p0;
  prepared_ = true;
}

void OcpNlp::EnsureDerivatives() {
  if (derivatives_) return;
  // The prepared stages hold for this point when it differs from the prepared one in x_0 at most (x_0 is
  // the first kStateSize variables).
  const int rest = static_cast<int>(point_.size()) - kStateSize;
  const bool prepared = prepared_ && prepared_p0_ == p0_ && prepared_point_.size() == point_.size() &&
                        point_.tail(rest) == prepared_point_.tail(rest);
  prepared_ = false;  // used once, by the first evaluation of the next solve
  if (prepared) {
    at_ = prepared_stages_;  // the same sizes: copies, no allocation
    const State<double> x0 = point_.segment<kStateSize>(ocp_.state_index(0));
    const Vec2<double> u0 = point_.segment<kControlSize>(ocp_.control_index(0));
    at_.F[0] = ocp_.Step(0, x0, u0, &at_.dF[0]);
    at_.r[0] = ocp_.StageResidual(0, x0, u0, p0_, &at_.dr[0]);
    values_ = derivatives_ = true;
    return;
  }
  for (int k = 0; k < N_; ++k) {
    const State<double> xk = point_.segment<kStateSize>(ocp_.state_index(k));
    const Vec2<double> uk = point_.segment<kControlSize>(ocp_.control_index(k));
    at_.F[k] = ocp_.Step(k, xk, uk, &at_.dF[k]);
    at_.r[k] = ocp_.StageResidual(k, xk, uk, p0_, &at_.dr[k]);
  }
  for (int k = 1; k <= N_; ++k) {
    at_.g[k] = ocp_.PathConstraint(point_.segment<kStateSize>(ocp_.state_index(k)), &at_.dg[k]);
  }
  values_ = derivatives_ = true;
}

bool OcpNlp::eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) {
  CallbackTimer timer(&callback_seconds_);
  if (fail_) return false;
  Load(x, new_x);
  obj_value = ocp_.Objective(point_, p0_, terminal_);
  (void)n;
  return std::isfinite(obj_value);
}

bool OcpNlp::eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) {
  CallbackTimer timer(&callback_seconds_);
  if (fail_) return false;
  Load(x, new_x);
  EnsureDerivatives();
  Eigen::Map<Eigen::VectorXd> grad(grad_f, n);
  grad.setZero();
  for (int k = 0; k < N_; ++k) {
    grad.segment<kStageVars>(ocp_.state_index(k)) += 2.0 * at_.dr[k].transpose() * at_.r[k];
  }
  const State<double> e = point_.segment<kStateSize>(ocp_.state_index(N_)) - terminal_.x_ref;
  grad.segment<kStateSize>(ocp_.state_index(N_)) += terminal_.P * e;
  if (ocp_.workspace_slacks()) grad.tail(ocp_.num_slacks()).setConstant(ocp_.params().workspace_penalty);
  if (ocp_.smooth_workspace()) {
    for (int k = 1; k <= N_; ++k) {
      Eigen::Vector2d dq;
      ocp_.WorkspacePenalty(point_.segment<kStateSize>(ocp_.state_index(k)), &dq);
      grad.segment<2>(ocp_.state_index(k)) += dq;
    }
  }
  return grad.allFinite();
}

bool OcpNlp::eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Number* g) {
  CallbackTimer timer(&callback_seconds_);
  if (fail_) return false;
  Load(x, new_x);
  EnsureValues();
  Eigen::Map<Eigen::VectorXd> c(g, m);
  for (int k = 0; k < N_; ++k) {
    c.segment<kStateSize>(ocp_.dynamics_row(k)) = point_.segment<kStateSize>(ocp_.state_index(k + 1)) - at_.F[k];
  }
  for (int k = 1; k <= N_ && ocp_.num_path_rows() > 0; ++k) {
    if (ocp_.workspace_slacks()) {
      const Eigen::Vector3d s = point_.segment<kPathConstraints>(ocp_.slack_index(k));
      c.segment<kPathConstraints>(ocp_.path_row(k)) = at_.g[k] - s;
      c.segment<kPathConstraints>(ocp_.path_row(k) + kPathConstraints) = at_.g[k] + s;
    } else {
      c.segment<kPathConstraints>(ocp_.path_row(k)) = at_.g[k];
    }
  }
  (void)n;
  return c.allFinite();
}

bool OcpNlp::eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Index nele_jac,
                        Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  CallbackTimer timer(&callback_seconds_);
  if (values == nullptr) {
    // Structure: per interval -dF/d(x_k, u_k) (dense 8 x 10) and the identity on x_{k+1}; per node dg/dq.
    int e = 0;
    for (int k = 0; k < N_; ++k) {
      for (int i = 0; i < kStateSize; ++i) {
        for (int j = 0; j < kStageVars; ++j) {
          iRow[e] = ocp_.dynamics_row(k) + i;
          jCol[e++] = ocp_.state_index(k) + j;
        }
        iRow[e] = ocp_.dynamics_row(k) + i;
        jCol[e++] = ocp_.state_index(k + 1) + i;
      }
    }
    for (int k = 1; k <= N_; ++k) {
      for (int r = 0; r < ocp_.num_path_rows(); ++r) {
        const int i = r % kPathConstraints;
        for (int j = 0; j < 2; ++j) {
          iRow[e] = ocp_.path_row(k) + r;
          jCol[e++] = ocp_.state_index(k) + j;
        }
        if (ocp_.workspace_slacks()) {
          iRow[e] = ocp_.path_row(k) + r;
          jCol[e++] = ocp_.slack_index(k) + i;
        }
      }
    }
    return e == nele_jac;
  }
  if (fail_) return false;
  Load(x, new_x);
  EnsureDerivatives();
  int e = 0;
  for (int k = 0; k < N_; ++k) {
    for (int i = 0; i < kStateSize; ++i) {
      for (int j = 0; j < kStageVars; ++j) values[e++] = -at_.dF[k](i, j);
      values[e++] = 1.0;
    }
  }
  for (int k = 1; k <= N_; ++k) {
    for (int r = 0; r < ocp_.num_path_rows(); ++r) {
      const int i = r % kPathConstraints;
      for (int j = 0; j < 2; ++j) values[e++] = at_.dg[k](i, j);
      if (ocp_.workspace_slacks()) values[e++] = r < kPathConstraints ? -1.0 : 1.0;
    }
  }
  (void)n;
  (void)m;
  return Eigen::Map<const Eigen::VectorXd>(values, nele_jac).allFinite();
}

bool OcpNlp::eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index m,
                    const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess, Ipopt::Index* iRow,
                    Ipopt::Index* jCol, Ipopt::Number* values) {
  CallbackTimer timer(&callback_seconds_);
  // Gauss-Newton: the cost's 2 Jr^T Jr per stage and the terminal P; the constraints' curvature is left out.
  // Exact (hessian: exact): ExactHessian.
  if (values == nullptr) {
    int e = 0;
    for (int k = 0; k < N_; ++k) {
      for (int i = 0; i < kStageVars; ++i) {
        for (int j = 0; j <= i; ++j) {
          iRow[e] = ocp_.state_index(k) + i;
          jCol[e++] = ocp_.state_index(k) + j;
        }
      }
    }
    for (int i = 0; i < kStateSize; ++i) {
      for (int j = 0; j <= i; ++j) {
        iRow[e] = ocp_.state_index(N_) + i;
        jCol[e++] = ocp_.state_index(N_) + j;
      }
    }
    return e == nele_hess;
  }
  if (fail_) return false;
  Load(x, new_x);
  if (hessian_ == NmpcSolverOptions::Hessian::kExact) return ExactHessian(obj_factor, lambda, values);
  EnsureDerivatives();
  int e = 0;
  for (int k = 0; k < N_; ++k) {
    StageHessian H = 2.0 * obj_factor * at_.dr[k].transpose() * at_.dr[k];
    if (k >= 1) H.topLeftCorner<2, 2>() += obj_factor * WorkspaceGaussNewton(k);
    for (int i = 0; i < kStageVars; ++i) {
      for (int j = 0; j <= i; ++j) values[e++] = H(i, j);
    }
  }
  StateMatrix HN = obj_factor * terminal_.P;
  HN.topLeftCorner<2, 2>() += obj_factor * WorkspaceGaussNewton(N_);
  for (int i = 0; i < kStateSize; ++i) {
    for (int j = 0; j <= i; ++j) values[e++] = HN(i, j);
  }
  (void)n;
  (void)m;
  (void)new_lambda;
  return true;
}

Eigen::Matrix2d OcpNlp::WorkspaceGaussNewton(int k) const {
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  if (ocp_.smooth_workspace()) ocp_.WorkspacePenalty(point_.segment<kStateSize>(ocp_.state_index(k)), nullptr, &H);
  return H;
}

Eigen::Vector3d OcpNlp::PathMultipliers(const Ipopt::Number* lambda, double obj_factor, int k) const {
  // Smooth: no rows; the penalty's slopes in g (scaled as the objective) take the multipliers' place.
  if (ocp_.smooth_workspace()) {
    Eigen::Vector3d slopes;
    ocp_.WorkspacePenalty(point_.segment<kStateSize>(ocp_.state_index(k)), nullptr, nullptr, &slopes);
    return obj_factor * slopes;
  }
  Eigen::Vector3d mu = Eigen::Map<const Eigen::Vector3d>(lambda + ocp_.path_row(k));
  // Soft: the rows g - s and g + s both carry g's curvature.
  if (ocp_.workspace_slacks())
    mu += Eigen::Map<const Eigen::Vector3d>(lambda + ocp_.path_row(k) + kPathConstraints);
  return mu;
}

bool OcpNlp::ExactHessian(double obj_factor, const Ipopt::Number* lambda, Ipopt::Number* values) const {
  // The same pattern as Gauss-Newton: one block per stage (x_k, u_k) and the last node's. Ipopt's Lagrangian
  // is sigma f + lambda^T c with c_k = x_{k+1} - F(x_k, u_k): F enters with -lambda_k; the cost as
  // |r|^2 (its curvature included), the path constraints of node k with their multipliers.
  int e = 0;
  for (int k = 0; k < N_; ++k) {
    const State<double> nu = -Eigen::Map<const State<double>>(lambda + ocp_.dynamics_row(k));
    const Eigen::Vector3d mu = k >= 1 ? PathMultipliers(lambda, obj_factor, k) : Eigen::Vector3d::Zero();
    StageHessian H = ocp_.StageLagrangianHessian(k, point_.segment<kStateSize>(ocp_.state_index(k)),
                                                 point_.segment<kControlSize>(ocp_.control_index(k)), p0_,
                                                 obj_factor, nu, mu);
    if (k >= 1) H.topLeftCorner<2, 2>() += obj_factor * WorkspaceGaussNewton(k);
    for (int i = 0; i < kStageVars; ++i) {
      for (int j = 0; j <= i; ++j) values[e++] = H(i, j);
    }
  }
  StateMatrix HN = obj_factor * terminal_.P +
                   ocp_.PathHessian(point_.segment<kStateSize>(ocp_.state_index(N_)), PathMultipliers(lambda, obj_factor, N_));
  HN.topLeftCorner<2, 2>() += obj_factor * WorkspaceGaussNewton(N_);
  for (int i = 0; i < kStateSize; ++i) {
    for (int j = 0; j <= i; ++j) values[e++] = HN(i, j);
  }
  return Eigen::Map<const Eigen::VectorXd>(values, e).allFinite();
}

void OcpNlp::finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                               const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                               const Ipopt::Number* g, const Ipopt::Number* lambda, Ipopt::Number obj_value,
                               const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) {
  z_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  zl_ = Eigen::Map<const Eigen::VectorXd>(z_L, n);
  zu_ = Eigen::Map<const Eigen::VectorXd>(z_U, n);
  lambda_ = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  objective_ = obj_value;
  (void)status;
  (void)g;
  (void)ip_data;
  (void)ip_cq;
}

bool OcpNlp::intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                                   Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu,
                                   Ipopt::Number d_norm, Ipopt::Number regularization_size,
                                   Ipopt::Number alpha_du, Ipopt::Number alpha_pr, Ipopt::Index ls_trials,
                                   const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) {
  iterations_ = iter;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start_).count();
  // Ipopt calls this at every iterate, right before its termination test. Past the deadline the solve stops.
  // Before it, an iterate the test ends the solve at goes on to it; at any other the next iteration is
  // needed, and when it would not fit before the deadline it would run past it by up to its length, so the
  // solve stops now. The next iteration is expected to take as long as the longest so far (before the first:
  // the set-up and the first evaluation) or the kIterationQuantile-quantile of the recent solves'
  // iterations, whichever is longer: the set-up is shorter than an iteration, and an iteration may take
  // longer than the solve's earlier ones (docs/performance.md "The real-time levers").
  const double iteration = elapsed - last_callback_;
  if (iter > 0 && !strict_deadline_) iteration_times_.Record(iteration);
  longest_iteration_ = std::max(longest_iteration_, iteration);
  last_callback_ = elapsed;
  const double next_iteration = std::max(longest_iteration_, expected_iteration_);
  // (Ipopt's test computes the same quantities next, and caches them: asking here costs nothing more.)
  const bool ends_here = EndsHere(termination_, mode, ip_data, ip_cq);
  if (ends_here && ending_iterate_ < 0) ending_iterate_ = iter;
  // A solve stopped at its first iterate leaves nothing to go on from: the next one starts from scratch, and
  // where the set-up alone takes about the budget (a cold start) it would stop there too, every sample. So
  // after such a stop the next solve takes its first iteration whatever the clock says, and stops at the
  // iterate after it if the deadline has passed: it overruns by at most that iteration, and leaves a point
  // that the solve after it continues from.
  const bool must_iterate = iter == 0 && stopped_at_first_iterate_ && !strict_deadline_;
  if (!must_iterate && (elapsed > max_seconds_ || (elapsed + next_iteration > max_seconds_ && !ends_here))) {
    deadline_hit_ = true;
    if (!strict_deadline_) stopped_at_first_iterate_ = iter == 0;
    return false;  // Ipopt stops with User_Requested_Stop
  }
  if (iter > 0 && !strict_deadline_) stopped_at_first_iterate_ = false;
  (void)obj_value;
  (void)inf_pr;
  (void)inf_du;
  (void)mu;
  (void)d_norm;
  (void)regularization_size;
  (void)alpha_du;
  (void)alpha_pr;
  (void)ls_trials;
  return true;
}

bool OcpNlp::EndsHere(const Termination& t, Ipopt::AlgorithmMode mode, const Ipopt::IpoptData* ip_data,
                      Ipopt::IpoptCalculatedQuantities* ip_cq) {
  // The restoration phase's iterates are those of its own problem, whose test returns to the regular phase
  // rather than ending the solve.
  if (mode != Ipopt::RegularMode || ip_data == nullptr || ip_cq == nullptr) return false;
  // Ipopt 3.11's OptimalityErrorConvergenceCheck: the same quantities, which Ipopt caches per iterate, so the
  // test that follows finds them computed (the acceptable level needs acceptable_iter such iterates in a
  // row, beyond any deadline here).
  return ip_cq->curr_nlp_error() <= ip_data->tol() &&
         ip_cq->unscaled_curr_dual_infeasibility(Ipopt::NORM_MAX) <= t.dual_inf_tol &&
         ip_cq->unscaled_curr_nlp_constraint_violation(Ipopt::NORM_MAX) <= t.constr_viol_tol &&
         ip_cq->unscaled_curr_complementarity(t.mu_target, Ipopt::NORM_MAX) <= t.compl_inf_tol;
}

}  // namespace scara::internal
