#include "scara/ocp/optimal_control_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "scara/common/error.h"
#include "scara/common/riccati.h"
#include "scara/model/arm_kinematics.h"

namespace scara {
namespace {

template <typename T>
State<T> Rk4(const CoupledModel& model, const State<T>& x, const Vec2<T>& u, double h, int steps) {
  State<T> y = x;
  const T dt(h / steps);
  for (int i = 0; i < steps; ++i) {
    const State<T> k1 = model.Derivative<T>(y, u);
    const State<T> k2 = model.Derivative<T>(State<T>(y + (dt * T(0.5)) * k1), u);
    const State<T> k3 = model.Derivative<T>(State<T>(y + (dt * T(0.5)) * k2), u);
    const State<T> k4 = model.Derivative<T>(State<T>(y + dt * k3), u);
    y += (dt / T(6)) * (k1 + T(2) * k2 + T(2) * k3 + k4);
  }
  return y;
}

template <typename T>
Eigen::Matrix<T, kStageResiduals, 1> Residual(const ArmParams& arm, const OcpParams& w, double dt,
                                              const State<T>& x, const Vec2<T>& u, const Eigen::Vector2d& p0) {
  using std::sqrt;
  const Vec2<T> q = x.template head<2>(), dq = x.template segment<2>(4);
  const ArmTrig<T> trig(q);
  const Vec2<T> p = ForwardKinematics(arm, trig);
  const Vec2<T> dp = Jacobian(arm, trig) * dq;
  const T st(sqrt(w.w_tilt * dt)), str(sqrt(w.w_tilt_rate * dt)), sp(sqrt(w.w_pivot * dt)),
      spv(sqrt(w.w_pivot_velocity * dt)), sjr(sqrt(w.w_joint_rate * dt)), su(sqrt(w.w_torque * dt));
  Eigen::Matrix<T, kStageResiduals, 1> r;
  r << st * x[2], st * x[3], str * x[6], str * x[7], sp * (p[0] - T(p0[0])), sp * (p[1] - T(p0[1])),
      spv * dp[0], spv * dp[1], sjr * dq[0], sjr * dq[1], su * u[0], su * u[1];
  return r;
}

// f(x, u) = (dQ, ddQ) and its Jacobian [df/dx, df/du] (8 x 10), exact. With M(Q) ddQ = b(Q, dQ) + (u, 0, 0):
//   d ddQ/dx = M^-1 (db/dx - (dM/dx) ddQ),   d ddQ/du = M^-1 (I_2, 0)^T,
// so one StateAutoDiff evaluation of the model's terms (M and b with their derivatives in the 8 states) and
// eleven double solves with M replace the AutoDiff evaluation of ddQ, its mass-matrix solve included, in
// 10 directions (BM_StepWithJacobian, docs/performance.md). The rows of dQ are (0 I 0).
void DerivativeWithJacobian(const CoupledModel& model, const State<double>& x, const Vec2<double>& u,
                            State<double>* f, StageJacobian* jacobian) {
  State<StateAutoDiff> xj;
  for (int i = 0; i < kStateSize; ++i) xj[i] = StateAutoDiff(x[i], i);
  CoupledData<StateAutoDiff> dj;
  model.Compute(xj, &dj);
  CoupledData<double> d;  // SolveMassMatrix reads M alone
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) d.M(i, j) = dj.M(i, j).a;
  }
  Vec4<double> b;
  for (int i = 0; i < 4; ++i) b[i] = dj.rhs_without_torque[i].a;
  b.head<2>() += u;
  const Vec4<double> ddQ = CoupledModel::SolveMassMatrix(d, b);
  f->head<4>() = x.tail<4>();
  f->tail<4>() = ddQ;
  jacobian->topRows<4>().setZero();
  jacobian->block<4, 4>(0, 4).setIdentity();
  for (int c = 0; c < kStateSize; ++c) {
    Vec4<double> r;
    for (int i = 0; i < 4; ++i) {
      double v = dj.rhs_without_torque[i].v[c];
      for (int j = 0; j < 4; ++j) v -= dj.M(i, j).v[c] * ddQ[j];
      r[i] = v;
    }
    jacobian->block<4, 1>(4, c) = CoupledModel::SolveMassMatrix(d, r);
  }
  for (int c = 0; c < kControlSize; ++c) {
    jacobian->block<4, 1>(4, kStateSize + c) = CoupledModel::SolveMassMatrix(d, Vec4<double>(Vec4<double>::Unit(c)));
  }
}

// RK4 over one interval with its Jacobian by the chain rule through the stages: with G = dy/d(x, u) and each
// stage's derivative k_i = f(y_i, u), dk_i = A_i dy_i + B_i du, in double.
State<double> Rk4WithJacobian(const CoupledModel& model, const State<double>& x, const Vec2<double>& u, double h,
                              int steps, StageJacobian* jacobian) {
  State<double> y = x;
  StageJacobian G = StageJacobian::Zero();
  G.leftCols<kStateSize>().setIdentity();
  const double dt = h / steps;
  State<double> k[4];
  StageJacobian dk[4];
  StageJacobian Jf;
  for (int s = 0; s < steps; ++s) {
    for (int i = 0; i < 4; ++i) {
      const double c = i == 0 ? 0.0 : (i == 3 ? dt : 0.5 * dt);
      const State<double> yi = i == 0 ? y : State<double>(y + c * k[i - 1]);
      const StageJacobian Gi = i == 0 ? G : StageJacobian(G + c * dk[i - 1]);
      DerivativeWithJacobian(model, yi, u, &k[i], &Jf);
      // Jf's rows of dQ are (0 I 0): they pick G's rows of dQ. (lazyProduct: at 4 x 8 x 10 Eigen would
      // otherwise call its general matrix product, three times slower here.)
      dk[i].topRows<4>() = Gi.bottomRows<4>();
      dk[i].bottomRows<4>() = Jf.bottomLeftCorner<4, kStateSize>().lazyProduct(Gi);
      dk[i].bottomRightCorner<4, kControlSize>() += Jf.bottomRightCorner<4, kControlSize>();
    }
    y += (dt / 6) * (k[0] + 2 * k[1] + 2 * k[2] + k[3]);
    G += (dt / 6) * (dk[0] + 2 * dk[1] + 2 * dk[2] + dk[3]);
  }
  *jacobian = G;
  return y;
}

// g(q) = (|p|, p_x, p_y).
template <typename T>
Vec3<T> Path(const ArmParams& arm, const State<T>& x) {
  using std::sqrt;
  const ArmTrig<T> trig(Vec2<T>(x.template head<2>()));
  const Vec2<T> p = ForwardKinematics(arm, trig);
  return Vec3<T>(sqrt(p[0] * p[0] + p[1] * p[1]), p[0], p[1]);
}

// (x, u) as the independent variables 0..9 of the scalar S (AutoDiff or SecondOrderAutoDiff).
template <typename S>
void Seed(const State<double>& x, const Vec2<double>& u, State<S>* xj, Vec2<S>* uj) {
  for (int i = 0; i < kStateSize; ++i) (*xj)[i] = S(x[i], i);
  for (int i = 0; i < kControlSize; ++i) (*uj)[i] = S(u[i], kStateSize + i);
}

}  // namespace

OptimalControlProblem::OptimalControlProblem(const ModelParams& nominal, const WorkspaceParams& workspace,
                                             const OcpParams& mpc)
    : model_(nominal),
      workspace_(workspace),
      params_(mpc),
      first_interval_(mpc.first_interval_s()) {
  SCARA_THROW_UNLESS(mpc.horizon >= 2 && mpc.interval > 0 && mpc.rk4_steps >= 1,
                     "OptimalControlProblem: horizon >= 2, interval > 0 s and rk4_steps >= 1 expected, got "
                         << mpc.horizon << ", " << mpc.interval << ", " << mpc.rk4_steps);
  SCARA_THROW_UNLESS(mpc.first_interval >= 0 && mpc.first_interval <= mpc.interval,
                     "OptimalControlProblem: first_interval must be 0 (the interval) or lie in (0, interval = "
                         << mpc.interval << "] s, got " << mpc.first_interval);
  SCARA_THROW_UNLESS(mpc.w_torque > 0, "OptimalControlProblem: the torque weight must be > 0, got " << mpc.w_torque);
  // (The width is the smooth form's; with the hard workspace it has no effect.)
  SCARA_THROW_UNLESS(mpc.workspace_penalty >= 0 && mpc.workspace_penalty_width >= 0,
                     "OptimalControlProblem: workspace_penalty >= 0 and workspace_penalty_width >= 0 expected, got "
                         << mpc.workspace_penalty << ", " << mpc.workspace_penalty_width);
  SCARA_THROW_UNLESS(workspace.reach_min < workspace.reach_max && workspace.x_min < workspace.x_max &&
                         workspace.y_min < workspace.y_max,
                     "OptimalControlProblem: the workspace limits must be ordered (min < max)");
}

int OptimalControlProblem::IntervalAt(double t, double* into) const {
  if (t < first_interval_) {
    *into = std::max(0.0, t);
    return 0;
  }
  const double later = t - first_interval_;
  const int j = static_cast<int>(std::floor(later / params_.interval + 1e-12));
  *into = std::max(0.0, later - j * params_.interval);
  return 1 + j;
}

State<double> OptimalControlProblem::Step(int k, const State<double>& x, const Vec2<double>& u,
                                          StageJacobian* jacobian) const {
  if (jacobian == nullptr) return Rk4<double>(model_, x, u, interval(k), params_.rk4_steps);
  return Rk4WithJacobian(model_, x, u, interval(k), params_.rk4_steps, jacobian);
}

State<double> OptimalControlProblem::Integrate(int k, const State<double>& x, const Vec2<double>& u,
                                               double duration) const {
  SCARA_THROW_UNLESS(duration >= 0 && (k >= horizon() || duration <= interval(k) * (1 + 1e-12)),
                     "OptimalControlProblem::Integrate: duration must lie in [0, interval " << k << " = "
                                                                                          << interval(k) << "] s, got "
                                                                                          << duration);
  const double h = interval(k) / params_.rk4_steps;
  State<double> y = x;
  double left = duration;
  while (left > 1e-15) {
    const double step = std::min(h, left);
    y = Rk4<double>(model_, y, u, step, 1);
    left -= step;
  }
  return y;
}

Eigen::Matrix<double, kStageResiduals, 1> OptimalControlProblem::StageResidual(int k, const State<double>& x,
                                                                               const Vec2<double>& u,
                                                                               const Eigen::Vector2d& p0,
                                                                               ResidualJacobian* jacobian) const {
  const ArmParams& arm = model_.params().arm;
  if (jacobian == nullptr) return Residual<double>(arm, params_, interval(k), x, u, p0);
  State<AutoDiff> xj;
  Vec2<AutoDiff> uj;
  Seed(x, u, &xj, &uj);
  const Eigen::Matrix<AutoDiff, kStageResiduals, 1> r = Residual<AutoDiff>(arm, params_, interval(k), xj, uj, p0);
  Eigen::Matrix<double, kStageResiduals, 1> out;
  for (int i = 0; i < kStageResiduals; ++i) {
    out[i] = r[i].a;
    jacobian->row(i) = r[i].v.transpose();
  }
  return out;
}

StageHessian OptimalControlProblem::StageLagrangianHessian(int k, const State<double>& x, const Vec2<double>& u,
                                                           const Eigen::Vector2d& p0, double sigma,
                                                           const State<double>& nu,
                                                           const Eigen::Vector3d& mu) const {
  using S = SecondOrderAutoDiff;
  State<S> xs;
  Vec2<S> us;
  Seed(x, u, &xs, &us);
  const ArmParams& arm = model_.params().arm;
  S phi(0.0);
  if (sigma != 0) phi += sigma * Residual<S>(arm, params_, interval(k), xs, us, p0).squaredNorm();
  if (!nu.isZero(0)) {
    const State<S> F = Rk4<S>(model_, xs, us, interval(k), params_.rk4_steps);
    for (int i = 0; i < kStateSize; ++i) phi += nu[i] * F[i];
  }
  if (!mu.isZero(0)) {
    const Vec3<S> g = Path<S>(arm, xs);
    for (int i = 0; i < kPathConstraints; ++i) phi += mu[i] * g[i];
  }
  return phi.Hessian();
}

StateMatrix OptimalControlProblem::PathHessian(const State<double>& x, const Eigen::Vector3d& mu) const {
  return StageLagrangianHessian(horizon(), x, Vec2<double>::Zero(), Eigen::Vector2d::Zero(), 0.0,
                                State<double>::Zero(), mu)
      .topLeftCorner<kStateSize, kStateSize>();
}

EquilibriumLinearization OptimalControlProblem::Linearize(const Eigen::Vector2d& p0, Elbow elbow) const {
  EquilibriumLinearization lin;
  lin.x_ref.head<2>() = InverseKinematics<double>(model_.params().arm, p0, elbow);
  State<AutoDiff> xj;
  Vec2<AutoDiff> uj;
  Seed(lin.x_ref, Vec2<double>::Zero(), &xj, &uj);
  const State<AutoDiff> f = model_.Derivative<AutoDiff>(xj, uj);
  lin.A.resize(kStateSize, kStateSize);
  lin.B.resize(kStateSize, kControlSize);
  for (int i = 0; i < kStateSize; ++i) {
    lin.A.row(i) = f[i].v.head<kStateSize>().transpose();
    lin.B.row(i) = f[i].v.tail<kControlSize>().transpose();
  }
  ResidualJacobian Jr;
  StageResidual(horizon(), lin.x_ref, Vec2<double>::Zero(), p0, &Jr);  // a regular interval
  lin.H = Jr.transpose() * Jr;
  return lin;
}

TerminalCost OptimalControlProblem::Terminal(const Eigen::Vector2d& p0, Elbow elbow) const {
  const EquilibriumLinearization lin = Linearize(p0, elbow);
  // Near the equilibrium the cost of one interval is |r|^2 = x^T Q x + u^T R u with Q, R the blocks of
  // Jr^T Jr (riccati.h's convention; the cross term is zero: u enters r alone). The DARE's cost-to-go is
  // x^T P x, so the terminal weight 1/2 e^T P_N e has P_N = 2 P.
  const DiscreteLqr lqr = SolveDiscreteLqr(DiscretizeZeroOrderHold(lin.A, lin.B, params_.interval),
                                           lin.H.topLeftCorner<kStateSize, kStateSize>(),
                                           lin.H.bottomRightCorner<kControlSize, kControlSize>());
  TerminalCost t;
  t.x_ref = lin.x_ref;
  t.P = 2.0 * lqr.P;
  t.K = lqr.K;
  return t;
}

Eigen::Vector3d OptimalControlProblem::PathConstraint(const State<double>& x, PathJacobian* jacobian) const {
  const ArmParams& arm = model_.params().arm;
  const Eigen::Vector3d g = Path<double>(arm, x);
  if (jacobian != nullptr) {
    const Mat2<double> J = Jacobian<double>(arm, Vec2<double>(x.head<2>()));
    jacobian->row(0) = (g.tail<2>().transpose() * J) / std::max(g[0], 1e-9);
    jacobian->row(1) = J.row(0);
    jacobian->row(2) = J.row(1);
  }
  return g;
}

namespace {

// phi(v) = w log(1 + exp(v / w)) and its first two derivatives, without overflow for |v| >> w.
struct Softplus {
  double value, slope, curvature;
};
Softplus SmoothPlus(double v, double w) {
  const double t = v / w;
  const double e = std::exp(-std::abs(t));  // in (0, 1]
  const double sigma = t >= 0 ? 1.0 / (1.0 + e) : e / (1.0 + e);
  return {std::max(v, 0.0) + w * std::log1p(e), sigma, sigma * (1.0 - sigma) / w};
}

}  // namespace

double OptimalControlProblem::WorkspaceExcess(const State<double>& x) const {
  const Eigen::Vector3d g = PathConstraint(x);
  return std::max({0.0, (g - path_upper()).maxCoeff(), (path_lower() - g).maxCoeff()});
}

double OptimalControlProblem::WorkspacePenalty(const State<double>& x, Eigen::Vector2d* gradient_q,
                                               Eigen::Matrix2d* gauss_newton_q, Eigen::Vector3d* slopes_g) const {
  PathJacobian dg;
  const Eigen::Vector3d g = PathConstraint(x, &dg);
  const Eigen::Vector3d lo = path_lower(), hi = path_upper();
  const double rho = params_.workspace_penalty, w = params_.workspace_penalty_width;
  double f = 0;
  Eigen::Vector3d slope, curvature;
  for (int i = 0; i < kPathConstraints; ++i) {
    const Softplus up = SmoothPlus(g[i] - hi[i], w), down = SmoothPlus(lo[i] - g[i], w);
    f += rho * (up.value + down.value);
    slope[i] = rho * (up.slope - down.slope);
    curvature[i] = rho * (up.curvature + down.curvature);
  }
  if (gradient_q != nullptr) *gradient_q = dg.transpose() * slope;
  if (gauss_newton_q != nullptr) *gauss_newton_q = dg.transpose() * curvature.asDiagonal() * dg;
  if (slopes_g != nullptr) *slopes_g = slope;
  return f;
}

Eigen::Vector3d OptimalControlProblem::path_lower() const {
  return {workspace_.reach_min, workspace_.x_min, workspace_.y_min};
}
Eigen::Vector3d OptimalControlProblem::path_upper() const {
  return {workspace_.reach_max, workspace_.x_max, workspace_.y_max};
}

State<double> OptimalControlProblem::state_lower() const {
  const ArmParams& arm = model_.params().arm;
  const double inf = std::numeric_limits<double>::infinity();
  const double tilt = params_.tilt_bound > 0 ? params_.tilt_bound : inf;
  State<double> lo;
  lo << arm.joint_min, -tilt, -tilt, -arm.velocity_limit, -inf, -inf;
  return lo;
}

State<double> OptimalControlProblem::state_upper() const {
  const ArmParams& arm = model_.params().arm;
  const double inf = std::numeric_limits<double>::infinity();
  const double tilt = params_.tilt_bound > 0 ? params_.tilt_bound : inf;
  State<double> hi;
  hi << arm.joint_max, tilt, tilt, arm.velocity_limit, inf, inf;
  return hi;
}

double OptimalControlProblem::Objective(const Eigen::VectorXd& z, const Eigen::Vector2d& p0,
                                        const TerminalCost& terminal) const {
  SCARA_THROW_UNLESS(z.size() == num_variables(), "Objective: expected " << num_variables() << " variables, got "
                                                                         << z.size());
  double f = 0;
  for (int k = 0; k < horizon(); ++k) {
    f += StageResidual(k, z.segment<kStateSize>(state_index(k)), z.segment<kControlSize>(control_index(k)), p0)
             .squaredNorm();
  }
  const State<double> e = z.segment<kStateSize>(state_index(horizon())) - terminal.x_ref;
  if (workspace_slacks()) f += params_.workspace_penalty * z.tail(num_slacks()).sum();
  if (smooth_workspace()) {
    for (int k = 1; k <= horizon(); ++k) f += WorkspacePenalty(z.segment<kStateSize>(state_index(k)));
  }
  return f + 0.5 * e.dot(terminal.P * e);
}

}  // namespace scara
