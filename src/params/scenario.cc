#include "scara/params/scenario.h"

#include <cmath>
#include <sstream>

#include "scara/common/error.h"
#include "scara/model/arm_kinematics.h"
#include "yaml_reader.h"

namespace scara {
namespace {

using internal::YamlValue;

Eigen::Vector2d ReachablePivot(const YamlValue& v, const ArmParams& arm) {
  const Eigen::Vector2d p = v.Vector2();
  const double r = p.norm(), outer = arm.link[0].length + arm.link[1].length;
  const double inner = std::fabs(arm.link[0].length - arm.link[1].length);
  if (!(r > inner && r < outer)) {
    v.Fail("the pivot must be inside the arm's reach (" + std::to_string(inner) + ", " +
           std::to_string(outer) + ") m from joint 1");
  }
  return p;
}

}  // namespace

Scenario DefaultScenario(const RobotFile& robot) {
  Scenario s;
  s.name = "default";
  s.duration = 10.0;
  s.setpoint_W = Eigen::Vector2d(0.45, 0.30);
  s.initial.head<2>() = InverseKinematics(robot.model.arm, s.setpoint_W, Elbow::kPositive);
  return s;
}

Scenario ParseScenario(const std::string& text, const std::string& name, const RobotFile& robot) {
  const YamlValue root = internal::ParseYaml(text, name);
  root.AllowOnly({"duration", "initial", "setpoint", "disturbances", "sensors", "mismatch"});
  Scenario s;
  s.name = name;
  s.duration = root.At("duration").Positive();
  const ArmParams& arm = robot.model.arm;

  const YamlValue init = root.At("initial");
  init.AllowOnly({"pivot", "elbow", "q", "dq", "tilt", "tilt_rate"});
  if (init.Has("q") == (init.Has("pivot"))) {
    init.Fail("expected exactly one of 'q' (joint angles, rad) and 'pivot' (position, m, with 'elbow')");
  }
  if (init.Has("q")) {
    s.initial.head<2>() = init.At("q").Vector2();
    if (init.Has("elbow")) init.At("elbow").Fail("'elbow' goes with 'pivot', not with 'q'");
  } else {
    const Eigen::Vector2d p = ReachablePivot(init.At("pivot"), arm);
    const std::string elbow = init.At("elbow").String();
    if (elbow != "positive" && elbow != "negative")
      init.At("elbow").Fail("expected 'positive' or 'negative'");
    s.initial.head<2>() =
        InverseKinematics(arm, p, elbow == "positive" ? Elbow::kPositive : Elbow::kNegative);
  }
  s.initial.segment<2>(4) = init.At("dq").Vector2();
  const Eigen::Vector2d tilt = init.At("tilt").Vector2();
  if (tilt.cwiseAbs().maxCoeff() >= robot.plant.fall_tilt) {
    init.At("tilt").Fail(
        "the tilt must be inside plant.fall_tilt = " + std::to_string(robot.plant.fall_tilt) + " rad");
  }
  s.initial.segment<2>(2) = tilt;
  s.initial.segment<2>(6) = init.At("tilt_rate").Vector2();

  s.setpoint_W = ReachablePivot(root.At("setpoint"), arm);

  const YamlValue dist = root.At("disturbances");
  if (!dist.node().IsSequence()) dist.Fail("expected a list of disturbances ([] for none)");
  for (std::size_t i = 0; i < dist.node().size(); ++i) {
    const YamlValue d = dist.Index(i, dist.node().size(), "a disturbance");
    d.AllowOnly({"push"});
    const YamlValue p = d.At("push");
    p.AllowOnly({"time", "duration", "force"});
    Push push;
    push.time = p.At("time").NonNegative();
    push.duration = p.At("duration").Positive();
    push.force_W = p.At("force").Vector2();
    s.pushes.push_back(push);
  }

  const YamlValue sensors = root.At("sensors");
  if (!sensors.IsWord("nominal")) {
    sensors.AllowOnly({"tilt"});
    const YamlValue t = sensors.At("tilt");
    t.AllowOnly({"quantization", "noise_std", "offset"});
    TiltSensorParams tilt_sensor = robot.plant.tilt_sensor;
    if (tilt_sensor.type != TiltSensorParams::Type::kHall) t.Fail("overrides apply to the Hall sensor only");
    if (t.Has("quantization")) tilt_sensor.quantization = t.At("quantization").NonNegative();
    if (t.Has("noise_std")) tilt_sensor.noise_std = t.At("noise_std").NonNegative();
    if (t.Has("offset")) tilt_sensor.offset = t.At("offset").Vector2();
    s.tilt_sensor = tilt_sensor;
  }
  if (root.Has("mismatch")) {  // optional
    const YamlValue m = root.At("mismatch");
    m.AllowOnly({"pendulum_length", "pendulum_mass", "friction", "rotor_inertia"});
    // Each key is optional; a factor outside its range is a typo or a different robot, not a mismatch.
    const auto factor = [&m](const char* key, double low, double high, double* target) {
      if (!m.Has(key)) return;
      const YamlValue v = m.At(key);
      const double k = v.Number();
      if (!(k >= low && k <= high)) {
        std::ostringstream rule;
        rule << "must lie in [" << low << ", " << high << "] (a factor)";
        v.Fail(rule.str());
      }
      *target = k;
    };
    factor("pendulum_length", 0.5, 2.0, &s.pendulum_length_scale);
    factor("pendulum_mass", 0.2, 5.0, &s.pendulum_mass_scale);
    factor("friction", 0.1, 5.0, &s.friction_scale);
    factor("rotor_inertia", 0.1, 10.0, &s.rotor_inertia_scale);
  }
  return s;
}

PlantParams ScenarioPlant(const Scenario& scenario, const PlantParams& plant) {
  PlantParams pp = plant;
  if (scenario.tilt_sensor) pp.tilt_sensor = *scenario.tilt_sensor;
  const double k = scenario.pendulum_length_scale;
  pp.model.pendulum.length *= k;
  pp.model.pendulum.com *= k;
  pp.model.pendulum.inertia *= k * k;
  pp.model.pendulum.mass *= scenario.pendulum_mass_scale;
  pp.model.pendulum.inertia *= scenario.pendulum_mass_scale;
  FrictionLawParams& f = pp.friction;
  for (Eigen::Vector2d* torque : {&f.coulomb, &f.viscous, &f.stribeck_torque, &f.ripple_amplitude}) {
    *torque *= scenario.friction_scale;
  }
  pp.model.arm.rotor_inertia *= scenario.rotor_inertia_scale;
  return pp;
}

Scenario LoadScenario(const std::string& path, const RobotFile& robot) {
  return ParseScenario(internal::ReadTextFile(path), path, robot);
}

}  // namespace scara
