// The paper's friction measurement (Fig. 4), run on the plant as a user would run it on the robot: the
// pendulum taken off, one joint driven with constant torques in both directions while the other is held
// still by a stiff PD loop on its encoder, several repeats (each a new run of the plant, with its own
// friction variation), the steady velocity measured from the encoder once the transient has died away, and
// every run turned round before the joint limit. The plant's friction law is the truth; the measurement sees
// it through the encoders only.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "scara/ident/polygon_fit.h"
#include "scara/params/params.h"

namespace scara {

struct FrictionMeasurementPlan {
  std::vector<double> torque_levels;  // N m, magnitudes; each is applied in both directions
  int repeats = 3;                    // runs of the plant (seeds plant.seed, plant.seed + 1, ...)
  double kick_duration = 0.1;  // s, a breakaway pulse before each constant torque, so that levels below
  double kick_torque_factor =
      2.5;                     //    the breakaway torque start moving too; the pulse is this times the level
  double settle_time = 2.5;    // s, the transient left out
  double average_time = 1.0;   // s, the window the steady velocity is measured over
  double limit_margin = 0.15;  // rad, a run stops this far from the joint limit
  double hold_stiffness = 400.0;                        // N m/rad, PD that holds the other joint
  double hold_damping = 20.0;                           // N m s/rad
  Eigen::Vector2d start_q = Eigen::Vector2d(0.0, 1.5);  // rad, the pose the other joint is held at
  // The breakaway measurement: from rest, a slow torque ramp until the joint moves.
  double breakaway_ramp = 0.5;  // N m/s; the joint needs time to show motion, which biases faster ramps high
  int breakaway_positions = 9;  // start angles per direction and repeat, spread over the joint range
  double breakaway_first_motion = 1e-5;  // rad, below one encoder count at the joint: any count is motion
  double breakaway_confirm = 2e-3;       // rad: motion this large ends the ramp (a real breakaway)
};

// The default plan: 14 levels from just above the Coulomb level to what gives about 1 rad/s.
FrictionMeasurementPlan DefaultFrictionMeasurementPlan(const RobotFile& robot, int joint);

struct FrictionPoint {
  int joint = 0;  // 0 or 1
  int repeat = 0;
  double position = 0;  // rad, the start angle
  double torque = 0;    // N m, the constant torque
  double velocity = 0;  // rad/s, the steady velocity
  bool steady = false;  // the run reached the averaging window without hitting the limit and moved
};

// One breakaway run: from rest at `position`, the torque ramps in `direction` until the joint moves.
struct BreakawayPoint {
  int joint = 0;
  int repeat = 0;
  double position = 0;  // rad, the start angle
  double torque = 0;    // N m, signed: the ramp's torque at the last sample before the joint left rest
  bool moved = false;   // the joint broke away before the torque limit
};

// Measures one joint on `plant` (taken as it is: friction, elasticity, encoders), returning every run.
std::vector<FrictionPoint> MeasureFriction(const PlantParams& plant, int joint,
                                           const FrictionMeasurementPlan& plan);

// Breakaway runs of one joint, plan.breakaway_positions start angles per direction and repeat. Constant
// torques cannot hold speeds on the falling (Stribeck) branch of the friction curve near rest; the breakaway
// torque is what the polygon's middle segment rises to (docs/identification.md).
std::vector<BreakawayPoint> MeasureBreakaway(const PlantParams& plant, int joint,
                                             const FrictionMeasurementPlan& plan);
// Per direction the mean breakaway torque (and its standard error) over the runs that moved.
BreakawayTorque MeanBreakaway(const std::vector<BreakawayPoint>& points, int joint);

// The steady points of `points` for one joint, as fit input.
std::vector<FrictionSample> SteadySamples(const std::vector<FrictionPoint>& points, int joint);
// As the paper does: per torque level the mean velocity over the repeats that reached a steady state.
std::vector<FrictionSample> MeanSamples(const std::vector<FrictionPoint>& points, int joint);

// Every run of a friction measurement, as written to and read from a file: the input of the fit, whether
// it came from the plant or from the robot.
struct FrictionMeasurements {
  std::vector<FrictionPoint> steady;
  std::vector<BreakawayPoint> breakaway;
};

// CSV with the header `kind,joint,repeat,position,torque,velocity,valid`: kind `steady` (a constant-torque
// run; valid = it reached a steady speed) or `breakaway` (a torque ramp from rest; velocity 0, valid = it
// moved); joint 1 or 2; position the start angle (rad); torque N m; velocity rad/s.
void WriteFrictionMeasurements(std::ostream& out, const FrictionMeasurements& m);
// Throws scara::Error naming the file, the line and the rule for a file that is not such a measurement.
FrictionMeasurements ReadFrictionMeasurements(const std::string& path);

}  // namespace scara
