// A scenario: what one closed-loop run does — initial state, set point, disturbances, sensor settings and
// duration. Loaded from YAML with the same strict rules as the robot file (experiments/scenarios/*.yaml).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scara/model/scalar.h"
#include "scara/params/params.h"

namespace scara {

// A horizontal force on the pendulum's tip for a while: a push.
struct Push {
  double time = 0;                                    // s, start
  double duration = 0;                                // s
  Eigen::Vector2d force_W = Eigen::Vector2d::Zero();  // N, (x, y) world frame
};

struct Scenario {
  std::string name;                                      // the file it came from, or "default"
  double duration = 10;                                  // s
  State<double> initial = State<double>::Zero();         // the plant's initial state
  Eigen::Vector2d setpoint_W = Eigen::Vector2d::Zero();  // m, x0 of the pivot
  std::vector<Push> pushes;
  std::optional<TiltSensorParams> tilt_sensor;  // replaces plant.sensors.tilt when set
  // Model mismatch, each a factor on the plant against the controllers' model (1: none; `mismatch:` keys):
  // pendulum_length: the plant's pendulum is this times as long (its centre of mass moves with it, its
  // inertia about the pivot scales with the square, its mass stays);
  double pendulum_length_scale = 1.0;
  // pendulum_mass: this times as heavy (its inertia about the pivot scales with it, its centre of mass stays);
  double pendulum_mass_scale = 1.0;
  // friction: the plant's friction law times this (Coulomb, viscous, Stribeck and ripple torques), while the
  // controllers' compensation stays;
  double friction_scale = 1.0;
  // rotor_inertia: the plant's motor rotor inertias times this.
  double rotor_inertia_scale = 1.0;
};

// The plant parameters a scenario runs on: `plant` with the scenario's sensor override and mismatch.
PlantParams ScenarioPlant(const Scenario& scenario, const PlantParams& plant);

// Loads and validates a scenario for `robot` (the initial pivot must be reachable, the set point inside the
// workspace's reach, the tilt inside plant.fall_tilt). Throws scara::Error naming file, key and rule.
Scenario LoadScenario(const std::string& path, const RobotFile& robot);
Scenario ParseScenario(const std::string& yaml_text, const std::string& name, const RobotFile& robot);

// The scenario without a file: at rest, upright, with the pivot at the set point (0.45, 0.30) m, 10 s.
Scenario DefaultScenario(const RobotFile& robot);

}  // namespace scara
