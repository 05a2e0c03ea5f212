// The simulated robot: the stand-in for the real SCARA and pendulum, on the far side of the hardware
// interface. It has its own parameters (PlantParams, which may differ from the controllers' nominal model),
// its own friction law with sticking, optional joint elasticity, torque saturation and sensors.
//
// Integration: RK4 at a substep of at most plant.substep (<= 0.1 ms); the torque command is held over each
// Advance() call (one control sample). Sticking (Karnopp-type, docs/model.md "Friction"): a joint whose
// velocity is exactly zero stays at rest as long as the torque needed to hold it, computed from the coupled
// dynamics, is below its breakaway torque; otherwise it slides. A sliding joint whose velocity crosses zero
// within a substep is stopped where it crosses zero, and the stick test decides the rest of the substep. The
// mode is fixed within a substep, so there is no chatter and no stiff bristle state.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "scara/model/coupled_model.h"
#include "scara/model/friction_model.h"
#include "scara/params/params.h"
#include "scara/plant/sensors.h"

namespace scara {

enum class EventType {
  kPendulumFallen,  // |alpha| or |beta| beyond plant.fall_tilt; the run halts
  kPendulumJumped,  // the notch's normal force would turn negative; the run halts
  kJointLimit,      // a joint angle left robot.joint_limit
  kVelocityLimit,   // a joint rate beyond robot.velocity_limit
  kWorkspaceLimit,  // the pivot left the workspace annulus or box
};
const char* ToString(EventType type);

// Something that happened, with when (s) and the values that made it happen. Limit events are recorded
// when the limit is crossed (entering the violation), once per crossing.
struct Event {
  double t = 0;
  EventType type = EventType::kJointLimit;
  std::vector<std::pair<std::string, double>> values;
  std::string Describe() const;
};

class Plant {
 public:
  // Validates the parameters and draws this run's friction variation from params.seed.
  explicit Plant(const PlantParams& params);

  // Puts the plant in the state x0 (rad, rad/s) at time t0 (s); motors at the link angles; clears
  // events. Throws scara::Error for a non-finite state or a tilt beyond the projection angles' domain.
  void Reset(const State<double>& x0, double t0 = 0.0);

  // Holds the joint torque command (N m, joint side; saturated at robot.torque_limit) for `duration` s.
  // Does nothing once the plant has halted (pendulum fallen or out of its notch).
  void Advance(const Eigen::Vector2d& tau_command, double duration);

  // An external force (N, world frame) on the pendulum's tip, held until changed: a push. Zero by default.
  void SetTipForce(const Eigen::Vector3d& force_W) { tip_force_W_ = force_W; }

  // Samples the sensors now (draws sensor noise).
  Measurement Read();

  double time() const { return t_; }
  // The true link-side state (q1, q2, alpha, beta and rates).
  const State<double>& state() const { return x_; }
  // Motor positions and rates in joint-side radians (equal to q, dq for rigid joints).
  Eigen::Vector2d motor_angle() const { return motor_q_; }
  Eigen::Vector2d motor_velocity() const { return motor_dq_; }
  // `tau_command` clipped to +-robot.torque_limit: what the drives apply (N m).
  Eigen::Vector2d Saturate(const Eigen::Vector2d& tau_command) const {
    return tau_command.cwiseMax(-params_.model.arm.torque_limit).cwiseMin(params_.model.arm.torque_limit);
  }
  // The torque actually applied after saturation, N m.
  Eigen::Vector2d applied_torque() const { return tau_applied_; }
  // Friction torque at the last substep (holding torque while stuck), N m.
  Eigen::Vector2d friction_torque() const { return friction_; }
  // The notch's normal force on the pendulum at the last substep, N.
  double normal_force() const { return normal_force_; }
  // Which joints (or motors, with elasticity) are stuck.
  std::array<bool, 2> stuck() const { return stuck_; }
  bool halted() const { return halted_; }
  const std::vector<Event>& events() const { return events_; }

  const PlantParams& params() const { return params_; }
  // The friction law of this run (nominal coefficients times the seeded variation).
  const SteadyStateFriction& friction_law() const { return friction_law_; }
  const CoupledModel& model() const { return model_; }
  double Energy() const;  // J: arm + pendulum (+ motors and springs with elasticity)

 private:
  // The integrated state: link state (8), then motor angles (2) and rates (2) when elastic.
  using Vector12 = Eigen::Matrix<double, 12, 1>;
  struct Mode {
    std::array<bool, 2> stuck{false, false};
    Eigen::Vector2d direction = Eigen::Vector2d::Zero();  // sliding direction of each joint for the substep
  };
  Vector12 Pack() const;
  void Unpack(const Vector12& X);
  // dX/dt in `mode`; optionally the friction torque, the accelerations and the model's terms at X.
  Vector12 Derivative(const Vector12& X, const Mode& mode, Eigen::Vector2d* friction, Vec4<double>* ddQ,
                      CoupledData<double>* data) const;
  Vector12 Rk4(const Vector12& X, const Mode& mode, const Vector12& k1, double h) const;
  Mode ChooseMode(const Vector12& X);
  void Substep(double h);
  void CheckEvents(const CoupledData<double>& data, const Vec4<double>& ddQ);
  void Record(EventType type, std::vector<std::pair<std::string, double>> values);

  PlantParams params_;
  CoupledModel model_;  // link side: rotor inertia excluded when the joints are elastic
  SteadyStateFriction friction_law_;
  Sensors sensors_;
  Eigen::Vector2d reflected_rotor_inertia_;

  double t_ = 0;
  State<double> x_ = State<double>::Zero();
  Eigen::Vector2d motor_q_ = Eigen::Vector2d::Zero(), motor_dq_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d tau_applied_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d friction_ = Eigen::Vector2d::Zero();
  double normal_force_ = 0;
  Eigen::Vector3d tip_force_W_ = Eigen::Vector3d::Zero();
  std::array<bool, 2> stuck_{false, false};
  bool halted_ = false;
  std::vector<Event> events_;
  std::array<bool, 2> in_joint_violation_{false, false};
  std::array<bool, 2> in_velocity_violation_{false, false};
  bool in_workspace_violation_ = false;
};

// The friction law with this run's variation drawn from `seed`: each of Fc, b, Fs per joint is scaled by an
// independent factor, uniform in [1 - variation, 1 + variation].
FrictionLawParams DrawFrictionVariation(const FrictionLawParams& nominal, std::uint64_t seed);

// Whether the pivot p_pivot_W (m) lies in the workspace (annulus and box); `violation` (m) is how far out.
bool InWorkspace(const WorkspaceParams& w, const Eigen::Vector2d& p_pivot_W, double* violation = nullptr);

}  // namespace scara
