// The one interface every controller implements (the LQR and the NMPC), so that `--controller NAME`
// swaps them with nothing else changed. A controller turns a state estimate into the rigid-body joint
// torques it wants; the friction compensation and the supervisor, shared by all controllers, come after it.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "scara/common/enum_names.h"
#include "scara/control/solver_statistics.h"
#include "scara/estimation/estimator.h"

namespace scara {

struct Setpoint {
  Eigen::Vector2d p_pivot_W = Eigen::Vector2d::Zero();  // m, x0: where the pivot should come to rest
};

// Which law made a command: kLqr the LQR (the LQR controller, and the NMPC's fallback); kMpc the NMPC's
// finished solve of this sample; kPlan a plan solved before, followed with its local feedback; kIterate the
// point the NMPC's solve for this sample stopped at, at its deadline (synchronous: its first torque;
// pipelined: its plan).
enum class ControlLaw { kUnset, kLqr, kMpc, kPlan, kIterate };
template <>
struct EnumNames<ControlLaw> {
  static constexpr std::array<std::pair<ControlLaw, const char*>, 5> kNames{
      {{ControlLaw::kUnset, "unset"},
       {ControlLaw::kLqr, "lqr"},
       {ControlLaw::kMpc, "mpc"},
       {ControlLaw::kPlan, "plan"},
       {ControlLaw::kIterate, "iterate"}}};
};

struct ControlOutput {
  Eigen::Vector2d tau_rigid_body = Eigen::Vector2d::Zero();  // N m, joint side, before friction comp.
  Eigen::Vector2d pivot_acceleration_W =
      Eigen::Vector2d::Zero();                            // m/s^2, what the controller asks of the pivot
  Eigen::Vector2d ddq_desired = Eigen::Vector2d::Zero();  // rad/s^2
  ControlLaw law = ControlLaw::kUnset;  // which law made this command, logged per sample (log.csv "law")
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string Name() const = 0;
  virtual void Reset() {}
  virtual ControlOutput Compute(const StateEstimate& estimate, const Setpoint& setpoint) = 0;
  // Called by every loop once, after Reset and before the first sample's Compute, with the estimate of the
  // first sample's state and the run's set point: on a robot the state that answered start-up (its drives
  // off: nothing moves until the first command enables them), in simulation the first sample's (simulated
  // time does not run meanwhile). No deadline runs here; a controller may compute for the first sample (the
  // NMPC solves for that state, so that the first sample is served from that solve).
  virtual void Start(const StateEstimate& /*estimate*/, const Setpoint& /*setpoint*/) {}
  // Called by a loop on the wall clock before each Compute: the wall-clock time (s, >= 0) left for this
  // sample's answer, the real-time deadline less what has passed since the state arrived. A controller that
  // solves inside Compute keeps its solve within it; the others ignore it. Simulated runs never call it.
  virtual void SetComputeBudget(double /*seconds*/) {}
  // Called by a loop before the first Compute and whenever it changes: the time (s, >= 0) from a sample's
  // state to its command taking effect (in simulation control.computation_delay samples; on a robot the
  // recent answers' time since their state was due, since the robot applies a command when it arrives).
  // Until then the previous command acts. A controller may plan from the state predicted for that time; the
  // others ignore it.
  virtual void SetCommandDelay(double /*seconds*/) {}
  // Called by the loop after each sample's command has gone out, with the wall-clock time until the next
  // sample's state is due less a margin (s; infinite in simulated time): the preparation phase, where a
  // controller may compute ahead for the next sample (the pipelined NMPC solves for it here).
  virtual void Prepare(double /*available_s*/) {}
  // Called once after the last sample of a run (the threaded NMPC stops its solver thread here).
  virtual void Finish() {}
  // True when the controller has work running on the wall clock beside Compute (a solver thread): the loop
  // must then be paced so that a sample period of controller time is one of wall clock.
  virtual bool RequiresRealTime() const { return false; }
  // The solver's account of the run so far (the NMPC's solves); nullopt for a controller without a solver.
  virtual std::optional<MpcRunStatistics> SolverStatistics() const { return std::nullopt; }
};

}  // namespace scara
