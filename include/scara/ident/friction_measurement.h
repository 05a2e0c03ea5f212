// The paper's friction measurement (Fig. 4), run on the plant as a user would run it on the robot: the
// pendulum taken off, one joint driven with constant torques in both directions while the other is held
// still by a stiff PD loop on its encoder, several repeats (each a new run of the plant, with its own
// friction variation), the steady velocity measured from the encoder once the transient has died away, and
// every run turned round before the joint limit. The plant's friction law is the truth; the measurement sees
// it through the encoders only.
#pragma once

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
};

// The default plan: 14 levels from just above the Coulomb level to what gives about 1 rad/s.
FrictionMeasurementPlan DefaultFrictionMeasurementPlan(const RobotFile& robot, int joint);

struct FrictionPoint {
  int joint = 0;  // 0 or 1
  int repeat = 0;
  double torque = 0;    // N m, the constant torque
  double velocity = 0;  // rad/s, the steady velocity
  bool steady = false;  // the run reached the averaging window without hitting the limit and moved
};

// Measures one joint on `plant` (taken as it is: friction, elasticity, encoders), returning every run.
std::vector<FrictionPoint> MeasureFriction(const PlantParams& plant, int joint,
                                           const FrictionMeasurementPlan& plan);

// The steady points of `points` for one joint, as fit input.
std::vector<FrictionSample> SteadySamples(const std::vector<FrictionPoint>& points, int joint);
// As the paper does: per torque level the mean velocity over the repeats that reached a steady state.
std::vector<FrictionSample> MeanSamples(const std::vector<FrictionPoint>& points, int joint);

}  // namespace scara
