#include "scara/plant/plant.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "scara/common/error.h"
#include "scara/model/arm_dynamics.h"
#include "scara/model/arm_kinematics.h"

namespace scara {

const char* ToString(EventType type) {
  switch (type) {
    case EventType::kPendulumFallen:
      return "pendulum_fallen";
    case EventType::kPendulumJumped:
      return "pendulum_jumped";
    case EventType::kJointLimit:
      return "joint_limit";
    case EventType::kVelocityLimit:
      return "velocity_limit";
    case EventType::kWorkspaceLimit:
      return "workspace_limit";
  }
  return "unknown";
}

std::string Event::Describe() const {
  std::ostringstream os;
  os << "t=" << t << " s " << ToString(type);
  for (const auto& [name, value] : values) os << " " << name << "=" << value;
  return os.str();
}

FrictionLawParams DrawFrictionVariation(const FrictionLawParams& nominal, std::uint64_t seed) {
  FrictionLawParams f = nominal;
  if (!f.enabled || f.variation == 0) return f;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> factor(1 - f.variation, 1 + f.variation);
  for (int j = 0; j < 2; ++j) {
    f.coulomb[j] *= factor(rng);
    f.viscous[j] *= factor(rng);
    f.stribeck_torque[j] *= factor(rng);
  }
  return f;
}

bool InWorkspace(const WorkspaceParams& w, const Eigen::Vector2d& p, double* violation) {
  const double r = p.norm();
  double v = 0;
  v = std::max(v, w.reach_min - r);
  v = std::max(v, r - w.reach_max);
  v = std::max(v, w.x_min - p.x());
  v = std::max(v, p.x() - w.x_max);
  v = std::max(v, w.y_min - p.y());
  v = std::max(v, p.y() - w.y_max);
  if (violation != nullptr) *violation = v;
  return v <= 0;
}

namespace {
// Seeds of independent random streams derived from the one seed in the parameter file (splitmix64).
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
}  // namespace

Plant::Plant(const PlantParams& params)
    : params_(params),
      model_(params.model, params.elasticity.enabled ? RotorInertia::kExcluded : RotorInertia::kIncluded),
      friction_law_(DrawFrictionVariation(params.friction, StreamSeed(params.seed, 1))),
      sensors_(params, StreamSeed(params.seed, 2)),
      reflected_rotor_inertia_(params.model.arm.ReflectedRotorInertia()) {
  Validate(params_, "Plant");
}

void Plant::Reset(const State<double>& x0, double t0) {
  tip_force_W_.setZero();
  SCARA_THROW_UNLESS(x0.allFinite() && std::isfinite(t0), "Plant::Reset: the initial state must be finite");
  SCARA_THROW_UNLESS(params_.pendulum_mounted
                         ? (std::fabs(x0[2]) < params_.fall_tilt && std::fabs(x0[3]) < params_.fall_tilt)
                         : (x0.segment<2>(2).isZero() && x0.segment<2>(6).isZero()),
                     "Plant::Reset: the initial tilt (alpha="
                         << x0[2] << ", beta=" << x0[3]
                         << ") rad must be inside plant.fall_tilt (and 0, at rest, without the pendulum) = "
                         << params_.fall_tilt << " rad");
  t_ = t0;
  x_ = x0;
  motor_q_ = x0.segment<2>(0);
  motor_dq_ = x0.segment<2>(4);
  tau_applied_.setZero();
  friction_.setZero();
  stuck_ = {false, false};
  halted_ = false;
  events_.clear();
  in_joint_violation_ = {false, false};
  in_velocity_violation_ = {false, false};
  in_workspace_violation_ = false;
  // Limit events that hold from the start are recorded at t0.
  CoupledData<double> data;
  model_.Compute<double>(x_, &data);
  CheckEvents(data, CoupledModel::Accelerations<double>(data, Eigen::Vector2d::Zero()));
}

Plant::Vector12 Plant::Pack() const {
  Vector12 X;
  X << x_, motor_q_, motor_dq_;
  return X;
}

void Plant::Unpack(const Vector12& X) {
  x_ = X.head<8>();
  if (params_.elasticity.enabled) {
    motor_q_ = X.segment<2>(8);
    motor_dq_ = X.segment<2>(10);
  } else {
    motor_q_ = x_.segment<2>(0);
    motor_dq_ = x_.segment<2>(4);
  }
}

Plant::Vector12 Plant::Derivative(const Vector12& X, const Mode& mode, Eigen::Vector2d* friction,
                                  Vec4<double>* ddQ_out, CoupledData<double>* data_out) const {
  const State<double> x = X.head<8>();
  CoupledData<double> local;
  CoupledData<double>& data = data_out != nullptr ? *data_out : local;
  if (params_.pendulum_mounted) {
    model_.Compute<double>(x, &data);
  } else {
    // The arm alone: the pendulum's rows become theta_ddot = 0 and its terms leave the arm's rows. Of the
    // coupled terms only the trigonometry of q is needed (the events' pivot position): the tilt kinematics
    // and the pendulum's mass matrix are not computed.
    data.trig = ArmTrig<double>(Vec2<double>(x.head<2>()));
    const Mat2<double> Ma = ArmMassMatrix<double>(params_.model.arm, data.trig, model_.rotor_inertia());
    data.M.setIdentity();
    data.M.topLeftCorner<2, 2>() = Ma;
    data.rhs_without_torque.setZero();
    data.rhs_without_torque.head<2>() = -ArmCoriolis<double>(params_.model.arm, data.trig, x.segment<2>(4));
  }
  // A force on the tip (p + L u) enters as the generalised force (Jp^T f_h, L U^T f).
  Vec4<double> tip = Vec4<double>::Zero();
  if (!tip_force_W_.isZero() && params_.pendulum_mounted) {
    tip.head<2>() = data.Jp.transpose() * tip_force_W_.head<2>();
    tip.tail<2>() = params_.model.pendulum.length * (data.tilt.U.transpose() * tip_force_W_);
    data.rhs_without_torque += tip;
  }
  Vector12 dX = Vector12::Zero();
  dX.head<4>() = x.tail<4>();
  Eigen::Vector2d f = Eigen::Vector2d::Zero();
  Vec4<double> ddQ;
  if (params_.elasticity.enabled) {
    // Two-mass joints: the spring drives the links, the motor carries torque, friction and rotor inertia.
    const Eigen::Vector2d qm = X.segment<2>(8), dqm = X.segment<2>(10);
    const Eigen::Vector2d tau_spring = params_.elasticity.stiffness.cwiseProduct(qm - x.segment<2>(0)) +
                                       params_.elasticity.damping.cwiseProduct(dqm - x.segment<2>(4));
    ddQ = CoupledModel::Accelerations<double>(data, tau_spring);
    dX.segment<2>(8) = dqm;
    for (int j = 0; j < 2; ++j) {
      if (mode.stuck[j]) {
        f[j] = tau_applied_[j] - tau_spring[j];  // holding torque
        dX[8 + j] = 0;
        dX[10 + j] = 0;
      } else {
        f[j] = friction_law_.SlidingInDirection(j, qm[j], dqm[j], mode.direction[j]);
        dX[10 + j] = (tau_applied_[j] - tau_spring[j] - f[j]) / reflected_rotor_inertia_[j];
      }
    }
  } else {
    Vec4<double> rhs = data.rhs_without_torque;
    for (int j = 0; j < 2; ++j) {
      f[j] = mode.stuck[j] ? 0.0 : friction_law_.SlidingInDirection(j, x[j], x[4 + j], mode.direction[j]);
      rhs[j] += tau_applied_[j] - f[j];
    }
    ddQ = CoupledModel::SolveMassMatrix<double>(data, rhs);
    // Stuck joints: the friction torque is whatever keeps ddq_j = 0 (f_S = W_SS^-1 a_S, W = M^-1 E_S).
    int stuck_joints[2];
    int n = 0;
    for (int j = 0; j < 2; ++j) {
      if (mode.stuck[j]) stuck_joints[n++] = j;
    }
    if (n > 0) {
      Eigen::Matrix<double, 4, 2> W;
      for (int k = 0; k < n; ++k) {
        W.col(k) = CoupledModel::SolveMassMatrix<double>(data, Vec4<double>::Unit(stuck_joints[k]));
      }
      Eigen::Vector2d hold = Eigen::Vector2d::Zero();
      if (n == 1) {
        hold[0] = ddQ[stuck_joints[0]] / W(stuck_joints[0], 0);
      } else {
        // W_SS is the 2x2 top block of M^-1: symmetric positive definite.
        const double det = W(0, 0) * W(1, 1) - W(0, 1) * W(1, 0);
        hold << (W(1, 1) * ddQ[0] - W(0, 1) * ddQ[1]) / det, (-W(1, 0) * ddQ[0] + W(0, 0) * ddQ[1]) / det;
      }
      for (int k = 0; k < n; ++k) {
        ddQ -= W.col(k) * hold[k];
        f[stuck_joints[k]] = hold[k];
      }
      for (int k = 0; k < n; ++k) ddQ[stuck_joints[k]] = 0;  // exactly, against round-off
    }
  }
  dX.segment<4>(4) = ddQ;
  if (friction != nullptr) *friction = f;
  if (ddQ_out != nullptr) *ddQ_out = ddQ;
  return dX;
}

Plant::Mode Plant::ChooseMode(const Vector12& X) {
  Mode mode;
  if (!params_.friction.enabled) return mode;
  const bool elastic = params_.elasticity.enabled;
  const int v_index = elastic ? 10 : 4;
  const int q_index = elastic ? 8 : 0;
  // Candidates for sticking: joints at rest. Free the one that needs the most holding torque relative to its
  // breakaway torque, then test the others again (their holding torque depends on it).
  // Sliding joints keep the direction they have at the start of the substep for all of it.
  for (int j = 0; j < 2; ++j) {
    mode.stuck[j] = X[v_index + j] == 0.0;
    mode.direction[j] = X[v_index + j] > 0 ? 1.0 : (X[v_index + j] < 0 ? -1.0 : 0.0);
  }
  for (int pass = 0; pass < 2; ++pass) {
    if (!mode.stuck[0] && !mode.stuck[1]) break;
    Eigen::Vector2d f;
    Derivative(X, mode, &f, nullptr, nullptr);
    int worst = -1;
    double worst_ratio = 1.0;
    for (int j = 0; j < 2; ++j) {
      if (!mode.stuck[j]) continue;
      const double ratio = std::fabs(f[j]) / std::max(friction_law_.Breakaway(j, X[q_index + j]), 1e-12);
      if (ratio > worst_ratio) {
        worst_ratio = ratio;
        worst = j;
      }
    }
    if (worst < 0) break;
    mode.stuck[worst] = false;
    mode.direction[worst] = f[worst] > 0 ? 1.0 : -1.0;
  }
  return mode;
}

Plant::Vector12 Plant::Rk4(const Vector12& X, const Mode& mode, const Vector12& k1, double h) const {
  const Vector12 k2 = Derivative(X + 0.5 * h * k1, mode, nullptr, nullptr, nullptr);
  const Vector12 k3 = Derivative(X + 0.5 * h * k2, mode, nullptr, nullptr, nullptr);
  const Vector12 k4 = Derivative(X + h * k3, mode, nullptr, nullptr, nullptr);
  return X + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

void Plant::Substep(double h) {
  const int v_index = params_.elasticity.enabled ? 10 : 4;
  double remaining = h;
  // A sliding joint whose velocity reverses within the substep stops where it crosses zero (located by
  // linear interpolation and integrated up to there); the stick test then decides the rest of the substep.
  for (int segment = 0; remaining > 0; ++segment) {
    const Vector12 X = Pack();
    const Mode mode = ChooseMode(X);
    Vec4<double> ddQ0;
    CoupledData<double> data;
    const Vector12 k1 = Derivative(X, mode, &friction_, &ddQ0, &data);
    if (segment == 0) {
      CheckEvents(data, ddQ0);
      if (halted_) return;
    }
    Vector12 Xn = Rk4(X, mode, k1, remaining);
    double step = remaining;
    int crossing = -1;
    if (params_.friction.enabled && segment < 4) {
      double first = 1.0;
      for (int j = 0; j < 2; ++j) {
        const double v0 = X[v_index + j], v1 = Xn[v_index + j];
        const double moving = v0 != 0.0 ? v0 : mode.direction[j];
        if (!mode.stuck[j] && moving * v1 < 0) {
          const double fraction = v0 / (v0 - v1);  // 0 when it broke away and turned back at once
          if (fraction < first) {
            first = fraction;
            crossing = j;
          }
        }
      }
      if (crossing >= 0) {
        step = first * remaining;
        Xn = step > 1e-9 * h ? Rk4(X, mode, k1, step) : X;
      }
    }
    if (params_.friction.enabled) {
      for (int j = 0; j < 2; ++j) {
        const double v0 = X[v_index + j];
        const double moving = v0 != 0.0 ? v0 : mode.direction[j];
        // The crossing joint stops exactly; any other reversal left (round-off, a last segment) stops too.
        if (!mode.stuck[j] && (j == crossing || moving * Xn[v_index + j] < 0)) Xn[v_index + j] = 0.0;
        stuck_[j] = mode.stuck[j];
      }
    }
    Unpack(Xn);
    t_ += step;
    remaining = crossing >= 0 ? remaining - step : 0.0;
  }
}

void Plant::Advance(const Eigen::Vector2d& tau_command, double duration) {
  SCARA_THROW_UNLESS(tau_command.allFinite(), "Plant::Advance: the torque command is not finite");
  SCARA_THROW_UNLESS(std::isfinite(duration) && duration >= 0,
                     "Plant::Advance: the duration must be finite and >= 0, got " << duration);
  if (halted_ || duration == 0) return;
  tau_applied_ = Saturate(tau_command);
  const int n = std::max(1, static_cast<int>(std::ceil(duration / params_.substep - 1e-9)));
  const double h = duration / n;
  const double t_end = t_ + duration;
  for (int i = 0; i < n && !halted_; ++i) Substep(h);
  SCARA_THROW_UNLESS(x_.allFinite() && motor_q_.allFinite() && motor_dq_.allFinite(),
                     "Plant: the simulation diverged before t = "
                         << t_
                         << " s (state no longer finite); check the "
                            "parameters (stiffness against plant.substep, extreme masses or ratios)");
  if (!halted_) t_ = t_end;  // no drift from summing substeps
}

Measurement Plant::Read() { return sensors_.Sample(t_, motor_q_, x_.segment<2>(0), x_.segment<2>(2)); }

void Plant::Record(EventType type, std::vector<std::pair<std::string, double>> values) {
  events_.push_back(Event{t_, type, std::move(values)});
}

void Plant::CheckEvents(const CoupledData<double>& data, const Vec4<double>& ddQ) {
  const ArmParams& arm = params_.model.arm;
  normal_force_ = params_.pendulum_mounted ? model_.NormalForce<double>(data, ddQ) : 0.0;
  if (params_.pendulum_mounted &&
      (std::fabs(x_[2]) > params_.fall_tilt || std::fabs(x_[3]) > params_.fall_tilt)) {
    Record(EventType::kPendulumFallen, {{"alpha", x_[2]}, {"beta", x_[3]}, {"limit", params_.fall_tilt}});
    halted_ = true;
    return;
  }
  if (params_.pendulum_mounted && normal_force_ < 0) {
    Record(EventType::kPendulumJumped, {{"normal_force", normal_force_}, {"alpha", x_[2]}, {"beta", x_[3]}});
    halted_ = true;
    return;
  }
  for (int j = 0; j < 2; ++j) {
    const bool out = x_[j] < arm.joint_min[j] || x_[j] > arm.joint_max[j];
    if (out && !in_joint_violation_[j]) {
      Record(EventType::kJointLimit,
             {{"joint", j + 1.0}, {"q", x_[j]}, {"min", arm.joint_min[j]}, {"max", arm.joint_max[j]}});
    }
    in_joint_violation_[j] = out;
    const bool fast = std::fabs(x_[4 + j]) > arm.velocity_limit[j];
    if (fast && !in_velocity_violation_[j]) {
      Record(EventType::kVelocityLimit,
             {{"joint", j + 1.0}, {"dq", x_[4 + j]}, {"limit", arm.velocity_limit[j]}});
    }
    in_velocity_violation_[j] = fast;
  }
  const Eigen::Vector2d p = ForwardKinematics<double>(arm, data.trig);
  double violation = 0;
  const bool outside = !InWorkspace(params_.workspace, p, &violation);
  if (outside && !in_workspace_violation_) {
    Record(EventType::kWorkspaceLimit, {{"x", p.x()}, {"y", p.y()}, {"violation", violation}});
  }
  in_workspace_violation_ = outside;
}

double Plant::Energy() const {
  double e = model_.Energy(x_);
  if (params_.elasticity.enabled) {
    const Eigen::Vector2d dq = motor_q_ - x_.segment<2>(0);
    e += 0.5 * reflected_rotor_inertia_.dot(motor_dq_.cwiseProduct(motor_dq_)) +
         0.5 * params_.elasticity.stiffness.dot(dq.cwiseProduct(dq));
  }
  return e;
}

}  // namespace scara
