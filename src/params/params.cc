#include "scara/params/params.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <functional>
#include <numbers>
#include <sstream>

#include "scara/common/error.h"
#include "yaml_reader.h"

namespace scara {
namespace {

using internal::YamlValue;

// Reports a broken physical rule for the dotted key `key` with the offending value.
using Reporter =
    std::function<void(const std::string& key, const std::string& rule, const std::string& value)>;

std::string Str(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void Check(bool ok, const Reporter& report, const std::string& key, const std::string& rule, double value) {
  if (!ok) report(key, rule, Str(value));
}

void CheckFinitePositive(double v, const Reporter& r, const std::string& key) {
  Check(std::isfinite(v), r, key, "must be finite", v);
  Check(v > 0, r, key, "must be > 0", v);
}
void CheckFiniteNonNegative(double v, const Reporter& r, const std::string& key) {
  Check(std::isfinite(v), r, key, "must be finite", v);
  Check(v >= 0, r, key, "must be >= 0", v);
}

// --- physical rules, written once --------------------------------------------------------------------

void CheckModel(const ModelParams& p, const Reporter& r, const std::string& robot, const std::string& pend) {
  for (int i = 0; i < 2; ++i) {
    const std::string k = robot + ".link" + std::to_string(i + 1);
    const LinkParams& l = p.arm.link[i];
    CheckFinitePositive(l.length, r, k + ".length");
    CheckFiniteNonNegative(l.com, r, k + ".com");
    Check(l.com <= l.length, r, k + ".com",
          "the centre of mass must lie on the link (com <= length = " + Str(l.length) + ")", l.com);
    CheckFinitePositive(l.mass, r, k + ".mass");
    CheckFinitePositive(l.inertia, r, k + ".inertia");
  }
  for (int j = 0; j < 2; ++j) {
    const std::string idx = "[" + std::to_string(j) + "]";
    Check(std::isfinite(p.arm.gear_ratio[j]) && p.arm.gear_ratio[j] >= 1 && p.arm.gear_ratio[j] <= 1e4, r,
          robot + ".gear_ratio" + idx, "must be a ratio in [1, 10000]", p.arm.gear_ratio[j]);
    Check(p.arm.rotor_inertia[j] <= 1.0, r, robot + ".rotor_inertia" + idx,
          "must be at most 1 kg m^2 (a motor rotor; is the unit right?)", p.arm.rotor_inertia[j]);
    CheckFiniteNonNegative(p.arm.rotor_inertia[j], r, robot + ".rotor_inertia" + idx);
    CheckFinitePositive(p.arm.torque_limit[j], r, robot + ".torque_limit" + idx);
    CheckFinitePositive(p.arm.velocity_limit[j], r, robot + ".velocity_limit" + idx);
    Check(std::isfinite(p.arm.joint_min[j]) && std::isfinite(p.arm.joint_max[j]), r,
          robot + ".joint_limit" + idx, "limits must be finite", p.arm.joint_min[j]);
    Check(p.arm.joint_min[j] < p.arm.joint_max[j], r, robot + ".joint_limit" + idx,
          "the lower limit must be below the upper limit " + Str(p.arm.joint_max[j]), p.arm.joint_min[j]);
  }
  const PendulumParams& q = p.pendulum;
  CheckFinitePositive(q.mass, r, pend + ".mass");
  CheckFinitePositive(q.length, r, pend + ".length");
  CheckFiniteNonNegative(q.com, r, pend + ".com");
  Check(q.com <= q.length, r, pend + ".com",
        "the centre of mass must lie on the pendulum (com <= length = " + Str(q.length) + ")", q.com);
  CheckFinitePositive(q.inertia, r, pend + ".inertia");
  Check(q.inertia >= q.mass * q.com * q.com, r, pend + ".inertia",
        "the inertia about the pivot must be at least mass*com^2 = " + Str(q.mass * q.com * q.com) +
            " (parallel-axis theorem)",
        q.inertia);
  // Only finiteness here: tests flip gravity to make the pendulum's upright position stable (an energy
  // check over seconds); the file loader demands gravity > 0.
  Check(std::isfinite(p.gravity), r, "gravity", "must be finite", p.gravity);
}

void CheckWorkspace(const WorkspaceParams& w, const ArmParams& arm, const Reporter& r) {
  CheckFiniteNonNegative(w.reach_min, r, "workspace.reach[0]");
  CheckFinitePositive(w.reach_max, r, "workspace.reach[1]");
  Check(w.reach_min < w.reach_max, r, "workspace.reach[0]", "must be below reach[1] = " + Str(w.reach_max),
        w.reach_min);
  const double outer = arm.link[0].length + arm.link[1].length;
  const double inner = std::fabs(arm.link[0].length - arm.link[1].length);
  Check(w.reach_max <= outer, r, "workspace.reach[1]",
        "must not exceed the arm's reach l1 + l2 = " + Str(outer), w.reach_max);
  Check(w.reach_min >= inner, r, "workspace.reach[0]",
        "must not be inside the arm's inner reach |l1 - l2| = " + Str(inner), w.reach_min);
  Check(std::isfinite(w.x_min) && std::isfinite(w.x_max) && w.x_min < w.x_max, r, "workspace.box.x",
        "must be finite with x_min < x_max = " + Str(w.x_max), w.x_min);
  Check(std::isfinite(w.y_min) && std::isfinite(w.y_max) && w.y_min < w.y_max, r, "workspace.box.y",
        "must be finite with y_min < y_max = " + Str(w.y_max), w.y_min);
  // The box must meet the annulus: its nearest point to joint 1 within reach[1], its farthest beyond
  // reach[0].
  const double nx = std::clamp(0.0, w.x_min, w.x_max), ny = std::clamp(0.0, w.y_min, w.y_max);
  const double fx = std::max(std::fabs(w.x_min), std::fabs(w.x_max)),
               fy = std::max(std::fabs(w.y_min), std::fabs(w.y_max));
  Check(std::hypot(nx, ny) <= w.reach_max && std::hypot(fx, fy) >= w.reach_min, r, "workspace.box",
        "the box and the reach annulus must overlap (the workspace would be empty); nearest box point at",
        std::hypot(nx, ny));
}

void CheckPlant(const PlantParams& p, const Reporter& r, const std::string& robot, const std::string& pend) {
  CheckModel(p.model, r, robot, pend);
  Check(std::isfinite(p.substep) && p.substep > 0 && p.substep <= 1e-4, r, "plant.substep",
        "must lie in (0, 1e-4] s", p.substep);
  const FrictionLawParams& f = p.friction;
  if (f.enabled) {
    Check(std::isfinite(f.variation) && f.variation >= 0 && f.variation < 1, r, "plant.friction.variation",
          "must lie in [0, 1)", f.variation);
    for (int j = 0; j < 2; ++j) {
      const std::string idx = "[" + std::to_string(j) + "]";
      const std::string k = "plant.friction.";
      CheckFiniteNonNegative(f.coulomb[j], r, k + "coulomb" + idx);
      CheckFiniteNonNegative(f.viscous[j], r, k + "viscous" + idx);
      CheckFiniteNonNegative(f.stribeck_torque[j], r, k + "stribeck_torque" + idx);
      CheckFinitePositive(f.stribeck_velocity[j], r, k + "stribeck_velocity" + idx);
      CheckFiniteNonNegative(f.ripple_amplitude[j], r, k + "ripple_amplitude" + idx);
      Check(f.ripple_amplitude[j] <= f.coulomb[j] * (1 - f.variation), r, k + "ripple_amplitude" + idx,
            "must not exceed coulomb*(1 - variation) = " + Str(f.coulomb[j] * (1 - f.variation)) +
                " (friction would change sign with position)",
            f.ripple_amplitude[j]);
      CheckFinitePositive(f.ripple_period[j], r, k + "ripple_period" + idx);
    }
  }
  if (p.elasticity.enabled) {
    for (int j = 0; j < 2; ++j) {
      const std::string idx = "[" + std::to_string(j) + "]";
      CheckFinitePositive(p.elasticity.stiffness[j], r, "plant.elasticity.stiffness" + idx);
      CheckFiniteNonNegative(p.elasticity.damping[j], r, "plant.elasticity.damping" + idx);
      Check(p.model.arm.rotor_inertia[j] > 0, r, "robot.rotor_inertia[" + std::to_string(j) + "]",
            "must be > 0 when plant.elasticity is on (the motor side needs an inertia)",
            p.model.arm.rotor_inertia[j]);
      // RK4 is stable to h w ~ 2.8; keep the motor-side spring mode w = sqrt(K / (n^2 Jr)) well resolved.
      const double b = p.model.arm.ReflectedRotorInertia()[j];
      if (b > 0 && p.elasticity.stiffness[j] > 0) {
        const double w = std::sqrt(p.elasticity.stiffness[j] / b);
        Check(w * p.substep <= 0.5, r, "plant.elasticity.stiffness[" + std::to_string(j) + "]",
              "is too stiff for the substep: sqrt(K / (n^2 Jr)) * plant.substep must be <= 0.5, i.e. K <= " +
                  Str(0.25 * b / (p.substep * p.substep)) + " N m/rad",
              p.elasticity.stiffness[j]);
      }
    }
  }
  for (int j = 0; j < 2; ++j) {
    const double c = p.joint_encoder.counts_per_rev[j];
    Check(std::isfinite(c) && c >= 1 && c == std::floor(c), r,
          "plant.sensors.joint_encoder.counts_per_rev[" + std::to_string(j) + "]",
          "must be a whole number >= 1", c);
  }
  const TiltSensorParams& t = p.tilt_sensor;
  if (t.type == TiltSensorParams::Type::kHall) {
    CheckFiniteNonNegative(t.quantization, r, "plant.sensors.tilt.quantization");
    CheckFiniteNonNegative(t.noise_std, r, "plant.sensors.tilt.noise_std");
  } else {
    Check(t.counts_per_rev >= 1, r, "plant.sensors.tilt.counts_per_rev", "must be a whole number >= 1",
          t.counts_per_rev);
  }
  Check(t.offset.allFinite(), r, "plant.sensors.tilt.offset", "must be finite", t.offset[0]);
  Check(std::isfinite(p.fall_tilt) && p.fall_tilt > 0 && p.fall_tilt < 1.5, r, "plant.fall_tilt",
        "must lie in (0, 1.5) rad (the projection angles are singular at pi/2)", p.fall_tilt);
  CheckWorkspace(p.workspace, p.model.arm, r);
}

void CheckPolygon(const FrictionPolygonParams& p, const Reporter& r, const std::string& key);

// The estimator's rules, which depend on the sample period alone.
void CheckEstimation(const EstimationParams& e, double sample_period, const Reporter& r) {
  Check(std::isfinite(sample_period) && sample_period >= 1e-4 && sample_period <= 0.05, r,
        "control.sample_period", "must lie in [1e-4, 0.05] s", sample_period);
  const double nyquist = 0.5 / sample_period;
  Check(std::isfinite(e.joint_rate_cutoff) && e.joint_rate_cutoff > 0 && e.joint_rate_cutoff < nyquist, r,
        "control.estimation.joint_rate_cutoff", "must lie in (0, " + Str(nyquist) + ") Hz (below Nyquist)",
        e.joint_rate_cutoff);
  if (e.tilt_rate == EstimationParams::TiltRate::kFilteredDifference) {
    Check(std::isfinite(e.tilt_rate_cutoff) && e.tilt_rate_cutoff > 0 && e.tilt_rate_cutoff < nyquist, r,
          "control.estimation.tilt_rate.cutoff", "must lie in (0, " + Str(nyquist) + ") Hz (below Nyquist)",
          e.tilt_rate_cutoff);
  } else {
    CheckFinitePositive(e.process_noise, r, "control.estimation.tilt_rate.process_noise");
    CheckFinitePositive(e.measurement_noise, r, "control.estimation.tilt_rate.measurement_noise");
  }
  Check(e.tilt_offset.allFinite(), r, "control.estimation.tilt_offset", "must be finite", e.tilt_offset[0]);
}

void CheckControl(const ControlParams& c, const Reporter& r) {
  CheckEstimation(c.estimation, c.sample_period, r);
  Check(c.computation_delay == 0 || c.computation_delay == 1, r, "control.computation_delay",
        "must be 0 or 1 samples", c.computation_delay);
  for (int i = 0; i < 4; ++i) {
    CheckFinitePositive(c.lqr.q[i], r, "control.lqr.Q[" + std::to_string(i) + "]");
  }
  CheckFinitePositive(c.lqr.r, r, "control.lqr.R");
  Check(std::isfinite(c.friction_lookahead) && c.friction_lookahead >= 0 && c.friction_lookahead <= 0.1, r,
        "control.friction_lookahead", "must lie in [0, 0.1] s", c.friction_lookahead);
  CheckPolygon(c.friction_compensation, r, "control.friction_compensation");
  const OcpParams& m = c.mpc.problem;
  const NmpcSolverOptions& so = c.mpc.solver;
  const MpcSchedule& sc = c.mpc.schedule;
  Check(m.horizon >= 2 && m.horizon <= 200, r, "control.mpc.horizon", "must lie in [2, 200] intervals", m.horizon);
  Check(std::isfinite(m.interval) && m.interval >= c.sample_period && m.interval <= 0.2, r, "control.mpc.interval",
        "must lie in [control.sample_period, 0.2] s", m.interval);
  Check(std::isfinite(sc.solver_period) && sc.solver_period >= c.sample_period && sc.solver_period <= m.interval, r,
        "control.mpc.solver_period", "must lie in [control.sample_period, control.mpc.interval] s", sc.solver_period);
  Check(m.first_interval == 0 || (std::isfinite(m.first_interval) && m.first_interval >= c.sample_period &&
                                   m.first_interval <= m.interval),
        r, "control.mpc.first_interval", "must be 0 (control.mpc.interval) or lie in [control.sample_period, control.mpc.interval] s",
        m.first_interval);
  Check(m.rk4_steps >= 1 && m.rk4_steps <= 20, r, "control.mpc.rk4_steps", "must lie in [1, 20]", m.rk4_steps);
  Check(std::isfinite(sc.max_plan_age) && sc.max_plan_age >= 2 * sc.solver_period &&
            sc.max_plan_age <= m.first_interval_s() + (m.horizon - 1) * m.interval,
        r, "control.mpc.max_plan_age", "must lie in [2 control.mpc.solver_period, the horizon's length] s",
        sc.max_plan_age);
  for (const auto& [value, key] :
       {std::pair{m.w_tilt, "tilt"}, std::pair{m.w_tilt_rate, "tilt_rate"}, std::pair{m.w_pivot, "pivot"},
        std::pair{m.w_pivot_velocity, "pivot_velocity"}, std::pair{m.w_joint_rate, "joint_rate"}}) {
    Check(std::isfinite(value) && value >= 0, r, std::string("control.mpc.weights.") + key, "must be >= 0", value);
  }
  CheckFinitePositive(m.w_torque, r, "control.mpc.weights.torque");
  CheckFinitePositive(m.w_tilt, r, "control.mpc.weights.tilt");
  CheckFinitePositive(m.w_pivot, r, "control.mpc.weights.pivot");
  Check(std::isfinite(m.tilt_bound) && m.tilt_bound >= 0 && m.tilt_bound < 1.5, r, "control.mpc.tilt_bound",
        "must lie in (0, 1.5) rad or be 'none'", m.tilt_bound);
  Check(std::isfinite(m.workspace_penalty) && m.workspace_penalty >= 0, r, "control.mpc.workspace_penalty",
        "must be > 0 or 'hard'", m.workspace_penalty);
  Check(std::isfinite(m.workspace_penalty_width) && m.workspace_penalty_width >= 0 && m.workspace_penalty_width <= 0.1 &&
            (m.workspace_penalty_width == 0 || m.workspace_penalty > 0),
        r, "control.mpc.workspace_penalty_width",
        "must lie in [0, 0.1] m, and be 0 with workspace_penalty 'hard'", m.workspace_penalty_width);
  Check(std::isfinite(so.max_solve_time) && so.max_solve_time > 0 && so.max_solve_time <= 1.0, r,
        "control.mpc.max_solve_time", "must lie in (0, 1] s", so.max_solve_time);
  Check(so.max_iterations >= 1 && so.max_iterations <= 3000, r, "control.mpc.max_iterations", "must lie in [1, 3000]",
        so.max_iterations);
  Check(std::isfinite(so.tolerance) && so.tolerance > 0 && so.tolerance < 1, r, "control.mpc.tolerance",
        "must lie in (0, 1)", so.tolerance);
  const SafeStopParams& ss = c.safe_stop;
  for (const auto& [value, key] : {std::pair{ss.max_tilt, "max_tilt"}, std::pair{ss.workspace_margin, "workspace_margin"},
                                   std::pair{ss.joint_limit_margin, "joint_limit_margin"},
                                   std::pair{ss.max_joint_step, "max_joint_step"},
                                   std::pair{ss.max_tilt_step, "max_tilt_step"}}) {
    if (value) {
      Check(std::isfinite(*value) && *value >= 0, r, std::string("control.safe_stop.") + key,
            "must be >= 0 or 'off'", *value);
    }
  }
  if (ss.max_tilt) {
    Check(*ss.max_tilt > 0 && *ss.max_tilt < 1.5, r, "control.safe_stop.max_tilt", "must lie in (0, 1.5) rad or be 'off'",
          *ss.max_tilt);
  }
  for (int j = 0; j < 2; ++j) {
    Check(std::isfinite(ss.braking_damping[j]) && ss.braking_damping[j] > 0, r,
          "control.safe_stop.braking_damping[" + std::to_string(j) + "]", "must be > 0 N m s/rad",
          ss.braking_damping[j]);
  }
  CheckFinitePositive(ss.rest_velocity, r, "control.safe_stop.rest_velocity");
  Check(std::isfinite(ss.max_braking_time) && ss.max_braking_time > 0 && ss.max_braking_time <= 10, r,
        "control.safe_stop.max_braking_time", "must lie in (0, 10] s", ss.max_braking_time);
  const RealTimeParams& rt = c.realtime;
  Check(rt.priority >= 1 && rt.priority <= 99, r, "control.realtime.priority", "must lie in [1, 99]", rt.priority);
  Check(rt.loop_cpu >= -1 && rt.loop_cpu < 1024, r, "control.realtime.loop_cpu", "must be a CPU number or -1",
        rt.loop_cpu);
  Check(rt.solver_cpu >= -1 && rt.solver_cpu < 1024, r, "control.realtime.solver_cpu", "must be a CPU number or -1",
        rt.solver_cpu);
  Check(rt.watchdog_samples >= 1 && rt.watchdog_samples <= 1000, r, "control.realtime.watchdog_samples",
        "must lie in [1, 1000]", rt.watchdog_samples);
  Check(std::isfinite(rt.command_timeout) && rt.command_timeout >= c.sample_period && rt.command_timeout <= 1.0, r,
        "control.realtime.command_timeout", "must lie in [control.sample_period, 1] s", rt.command_timeout);
  Check(std::isfinite(rt.mpc_max_solve_time) && rt.mpc_max_solve_time > 0 && rt.mpc_max_solve_time < c.sample_period,
        r, "control.realtime.mpc_max_solve_time", "must lie in (0, control.sample_period) s", rt.mpc_max_solve_time);
  Check(std::isfinite(rt.mpc_prepare_margin) && rt.mpc_prepare_margin >= 0 && rt.mpc_prepare_margin < c.sample_period,
        r, "control.realtime.mpc_prepare_margin", "must lie in [0, control.sample_period) s", rt.mpc_prepare_margin);
}

void CheckPolygon(const FrictionPolygonParams& p, const Reporter& r, const std::string& key) {
  if (p.enabled) {
    for (int j = 0; j < 2; ++j) {
      const std::string k = key + ".joint" + std::to_string(j + 1);
      for (int i = 0; i < 6; ++i) {
        Check(std::isfinite(p.velocity[j][i]), r, k + ".velocity", "must be finite", p.velocity[j][i]);
        Check(std::isfinite(p.torque[j][i]), r, k + ".torque", "must be finite", p.torque[j][i]);
        Check(i == 0 || p.velocity[j][i] > p.velocity[j][i - 1], r, k + ".velocity",
              "breakpoints must increase strictly", p.velocity[j][i]);
      }
    }
  }
}

Reporter HandReporter(const std::string& where) {
  return [where](const std::string& key, const std::string& rule, const std::string& value) {
    throw Error(where + ": key '" + key + "': " + rule + ", got " + value);
  };
}

// --- reading -----------------------------------------------------------------------------------------

// Reads a link's keys into `l`; with `partial`, only the keys present (plant.true_parameters).
void ReadLink(const YamlValue& v, LinkParams& l, bool partial) {
  v.AllowOnly({"length", "com", "mass", "inertia"});
  auto want = [&](const char* key) { return !partial || v.Has(key); };
  if (want("length")) l.length = v.At("length").Number();
  if (want("com")) l.com = v.At("com").Number();
  if (want("mass")) l.mass = v.At("mass").Number();
  if (want("inertia")) l.inertia = v.At("inertia").Number();
}

// Reads robot keys into `arm`; with `partial`, only the keys present (plant.true_parameters).
void ReadArm(const YamlValue& v, ArmParams& arm, bool partial) {
  v.AllowOnly(
      {"link1", "link2", "gear_ratio", "rotor_inertia", "torque_limit", "velocity_limit", "joint_limit"});
  auto want = [&](const char* key) { return !partial || v.Has(key); };
  for (int i = 0; i < 2; ++i) {
    const std::string key = "link" + std::to_string(i + 1);
    if (want(key.c_str())) ReadLink(v.At(key), arm.link[i], partial);
  }
  if (want("gear_ratio")) arm.gear_ratio = v.At("gear_ratio").Vector2();
  if (want("rotor_inertia")) arm.rotor_inertia = v.At("rotor_inertia").Vector2();
  if (want("torque_limit")) arm.torque_limit = v.At("torque_limit").Vector2();
  if (want("velocity_limit")) arm.velocity_limit = v.At("velocity_limit").Vector2();
  if (want("joint_limit")) {
    const YamlValue jl = v.At("joint_limit");
    if (!jl.node().IsSequence() || jl.node().size() != 2) {
      jl.Fail("expected two [lower, upper] pairs, one per joint");
    }
    for (std::size_t j = 0; j < 2; ++j) {
      const YamlValue pair = jl.Index(j, 2, "a [lower, upper] pair per joint");
      const Eigen::Vector2d lim = pair.Vector2();
      arm.joint_min[j] = lim[0];
      arm.joint_max[j] = lim[1];
    }
  }
}

void ReadPendulum(const YamlValue& v, PendulumParams& p, bool partial) {
  v.AllowOnly({"mass", "length", "com", "inertia"});
  auto want = [&](const char* key) { return !partial || v.Has(key); };
  if (want("mass")) p.mass = v.At("mass").Number();
  if (want("length")) p.length = v.At("length").Number();
  if (want("com")) p.com = v.At("com").Number();
  if (want("inertia")) p.inertia = v.At("inertia").Number();
}

WorkspaceParams ReadWorkspace(const YamlValue& v) {
  v.AllowOnly({"reach", "box"});
  WorkspaceParams w;
  const Eigen::Vector2d reach = v.At("reach").Vector2();
  w.reach_min = reach[0];
  w.reach_max = reach[1];
  const YamlValue box = v.At("box");
  box.AllowOnly({"x", "y"});
  const Eigen::Vector2d x = box.At("x").Vector2();
  const Eigen::Vector2d y = box.At("y").Vector2();
  w.x_min = x[0];
  w.x_max = x[1];
  w.y_min = y[0];
  w.y_max = y[1];
  return w;
}

FrictionLawParams ReadFrictionLaw(const YamlValue& v) {
  FrictionLawParams f;
  if (v.IsWord("none")) return f;
  v.AllowOnly({"coulomb", "viscous", "stribeck_torque", "stribeck_velocity", "ripple_amplitude",
               "ripple_period", "variation"});
  f.enabled = true;
  f.coulomb = v.At("coulomb").Vector2();
  f.viscous = v.At("viscous").Vector2();
  f.stribeck_torque = v.At("stribeck_torque").Vector2();
  f.stribeck_velocity = v.At("stribeck_velocity").Vector2();
  f.ripple_amplitude = v.At("ripple_amplitude").Vector2();
  f.ripple_period = v.At("ripple_period").Vector2();
  f.variation = v.At("variation").Number();
  return f;
}

ElasticityParams ReadElasticity(const YamlValue& v) {
  ElasticityParams e;
  if (v.IsWord("none")) return e;
  v.AllowOnly({"stiffness", "damping"});
  e.enabled = true;
  e.stiffness = v.At("stiffness").Vector2();
  e.damping = v.At("damping").Vector2();
  return e;
}

void ReadSensors(const YamlValue& v, PlantParams& p) {
  v.AllowOnly({"joint_encoder", "tilt"});
  const YamlValue enc = v.At("joint_encoder");
  enc.AllowOnly({"counts_per_rev"});
  p.joint_encoder.counts_per_rev = enc.At("counts_per_rev").Vector2();
  const YamlValue tilt = v.At("tilt");
  const std::string type = tilt.At("type").String();
  TiltSensorParams& t = p.tilt_sensor;
  if (type == "hall") {
    tilt.AllowOnly({"type", "quantization", "noise_std", "offset"});
    t.type = TiltSensorParams::Type::kHall;
    t.quantization = tilt.At("quantization").Number();
    t.noise_std = tilt.At("noise_std").Number();
    t.offset = tilt.At("offset").Vector2();
  } else if (type == "encoder") {
    tilt.AllowOnly({"type", "counts_per_rev", "offset"});
    t.type = TiltSensorParams::Type::kEncoder;
    const std::int64_t counts = tilt.At("counts_per_rev").Integer();
    if (counts < 1 || counts > (1 << 30))
      tilt.At("counts_per_rev").Fail("must be a whole number in [1, 2^30]");
    t.counts_per_rev = static_cast<int>(counts);
    t.quantization = 2 * std::numbers::pi / t.counts_per_rev;
    t.noise_std = 0;
    t.offset = tilt.At("offset").Vector2();
  } else {
    tilt.At("type").Fail("expected 'hall' or 'encoder'");
  }
}

FrictionPolygonParams ReadFrictionPolygon(const YamlValue& fc) {
  FrictionPolygonParams out;
  if (fc.IsWord("none")) return out;
  fc.AllowOnly({"joint1", "joint2"});
  out.enabled = true;
  for (int j = 0; j < 2; ++j) {
    const YamlValue jv = fc.At("joint" + std::to_string(j + 1));
    jv.AllowOnly({"velocity", "torque"});
    const std::vector<double> vel = jv.At("velocity").Numbers(), tau = jv.At("torque").Numbers();
    if (vel.size() != 6) jv.At("velocity").Fail("expected 6 breakpoints (5 segments)");
    if (tau.size() != 6) jv.At("torque").Fail("expected 6 torques, one per breakpoint");
    std::copy(vel.begin(), vel.end(), out.velocity[j].begin());
    std::copy(tau.begin(), tau.end(), out.torque[j].begin());
  }
  return out;
}

// One of the words of EnumNames<E>; anything else fails naming the words.
template <typename E>
E ReadChoice(const YamlValue& v) {
  const std::optional<E> value = ParseEnum<E>(v.String());
  if (!value) v.Fail("expected " + EnumNameChoice<E>());
  return *value;
}

MpcParams ReadMpc(const YamlValue& v) {
  v.AllowOnly({"horizon", "interval", "first_interval", "rk4_steps", "weights", "tilt_bound", "workspace_penalty",
               "workspace_penalty_width", "hessian",
               "linear_solver", "mode", "solver_period", "local_feedback", "delay_compensation",
               "max_plan_age", "warm_start", "warm_start_feedback", "advanced_step", "max_solve_time",
               "max_iterations", "tolerance", "prepare_next_solve", "stopped_solve"});
  MpcParams m;
  m.problem.horizon = static_cast<int>(v.At("horizon").Integer());
  m.problem.interval = v.At("interval").Number();
  m.problem.first_interval = v.At("first_interval").Number();
  m.problem.rk4_steps = static_cast<int>(v.At("rk4_steps").Integer());
  const YamlValue w = v.At("weights");
  w.AllowOnly({"tilt", "tilt_rate", "pivot", "pivot_velocity", "joint_rate", "torque"});
  m.problem.w_tilt = w.At("tilt").Number();
  m.problem.w_tilt_rate = w.At("tilt_rate").Number();
  m.problem.w_pivot = w.At("pivot").Number();
  m.problem.w_pivot_velocity = w.At("pivot_velocity").Number();
  m.problem.w_joint_rate = w.At("joint_rate").Number();
  m.problem.w_torque = w.At("torque").Number();
  m.problem.tilt_bound = v.At("tilt_bound").IsWord("none") ? 0.0 : v.At("tilt_bound").Number();
  m.problem.workspace_penalty = v.At("workspace_penalty").IsWord("hard") ? 0.0 : v.At("workspace_penalty").Number();
  m.problem.workspace_penalty_width = v.At("workspace_penalty_width").Number();
  m.solver.hessian = ReadChoice<MpcParams::Hessian>(v.At("hessian"));
  m.solver.linear_solver = ReadChoice<MpcParams::LinearSolver>(v.At("linear_solver"));
  m.schedule.mode = ReadChoice<MpcParams::Mode>(v.At("mode"));
  m.schedule.solver_period = v.At("solver_period").Number();
  m.schedule.local_feedback = ReadChoice<MpcParams::LocalFeedback>(v.At("local_feedback"));
  m.schedule.delay_compensation = v.At("delay_compensation").Bool();
  m.schedule.max_plan_age = v.At("max_plan_age").Number();
  m.schedule.prepare_next_solve = v.At("prepare_next_solve").Bool();
  m.schedule.stopped_solve = ReadChoice<MpcParams::StoppedSolve>(v.At("stopped_solve"));
  m.solver.warm_start = v.At("warm_start").Bool();
  m.solver.warm_start_feedback = v.At("warm_start_feedback").Bool();
  m.solver.advanced_step = v.At("advanced_step").Bool();
  m.solver.max_solve_time = v.At("max_solve_time").Number();
  m.solver.max_iterations = static_cast<int>(v.At("max_iterations").Integer());
  m.solver.tolerance = v.At("tolerance").Number();
  return m;
}

// A number, or the word "off": nullopt.
std::optional<double> NumberOrOff(const YamlValue& v) {
  if (v.IsWord("off")) return std::nullopt;
  return v.Number();
}

SafeStopParams ReadSafeStop(const YamlValue& v) {
  v.AllowOnly({"max_tilt", "workspace_margin", "joint_limit_margin", "max_joint_step", "max_tilt_step",
               "braking_damping", "rest_velocity", "max_braking_time"});
  SafeStopParams p;
  p.max_tilt = NumberOrOff(v.At("max_tilt"));
  p.workspace_margin = NumberOrOff(v.At("workspace_margin"));
  p.joint_limit_margin = NumberOrOff(v.At("joint_limit_margin"));
  p.max_joint_step = NumberOrOff(v.At("max_joint_step"));
  p.max_tilt_step = NumberOrOff(v.At("max_tilt_step"));
  p.braking_damping = v.At("braking_damping").Vector2();
  p.rest_velocity = v.At("rest_velocity").Number();
  p.max_braking_time = v.At("max_braking_time").Number();
  return p;
}

RealTimeParams ReadRealTime(const YamlValue& v) {
  v.AllowOnly({"priority", "loop_cpu", "solver_cpu", "watchdog_samples", "command_timeout", "mpc_max_solve_time",
               "mpc_prepare_margin"});
  RealTimeParams p;
  p.priority = static_cast<int>(v.At("priority").Integer());
  p.loop_cpu = static_cast<int>(v.At("loop_cpu").Integer());
  p.solver_cpu = static_cast<int>(v.At("solver_cpu").Integer());
  p.watchdog_samples = static_cast<int>(v.At("watchdog_samples").Integer());
  p.command_timeout = v.At("command_timeout").Number();
  p.mpc_max_solve_time = v.At("mpc_max_solve_time").Number();
  p.mpc_prepare_margin = v.At("mpc_prepare_margin").Number();
  return p;
}

ControlParams ReadControl(const YamlValue& v) {
  v.AllowOnly({"sample_period", "computation_delay", "estimation", "lqr", "friction_compensation",
               "friction_lookahead", "mpc", "safe_stop", "realtime"});
  ControlParams c;
  c.sample_period = v.At("sample_period").Number();
  const std::int64_t delay = v.At("computation_delay").Integer();
  if (delay != 0 && delay != 1) v.At("computation_delay").Fail("must be 0 or 1 samples");
  c.computation_delay = static_cast<int>(delay);
  const YamlValue e = v.At("estimation");
  e.AllowOnly({"joint_rate_cutoff", "tilt_rate", "tilt_offset"});
  c.estimation.joint_rate_cutoff = e.At("joint_rate_cutoff").Number();
  c.estimation.tilt_offset = e.At("tilt_offset").Vector2();
  const YamlValue tr = e.At("tilt_rate");
  const std::string method = tr.At("method").String();
  if (method == "filtered_difference") {
    tr.AllowOnly({"method", "cutoff"});
    c.estimation.tilt_rate = EstimationParams::TiltRate::kFilteredDifference;
    c.estimation.tilt_rate_cutoff = tr.At("cutoff").Number();
  } else if (method == "kalman") {
    tr.AllowOnly({"method", "process_noise", "measurement_noise"});
    c.estimation.tilt_rate = EstimationParams::TiltRate::kKalman;
    c.estimation.process_noise = tr.At("process_noise").Number();
    c.estimation.measurement_noise = tr.At("measurement_noise").Number();
  } else {
    tr.At("method").Fail("expected 'filtered_difference' or 'kalman'");
  }
  const YamlValue lqr = v.At("lqr");
  lqr.AllowOnly({"Q", "R"});
  const std::vector<double> q = lqr.At("Q").Numbers();
  if (q.size() != 4) lqr.At("Q").Fail("expected 4 weights (angle, angle rate, position, velocity)");
  c.lqr.q = Eigen::Vector4d(q[0], q[1], q[2], q[3]);
  c.lqr.r = lqr.At("R").Number();
  c.friction_lookahead = v.At("friction_lookahead").Number();
  c.friction_compensation = ReadFrictionPolygon(v.At("friction_compensation"));
  c.mpc = ReadMpc(v.At("mpc"));
  c.safe_stop = ReadSafeStop(v.At("safe_stop"));
  c.realtime = ReadRealTime(v.At("realtime"));
  return c;
}

// Finds the node of a dotted key (with [i] indices) for the line number of a rule violation.
std::string LocateKey(const YamlValue& root, const std::string& key) {
  YAML::Node node = root.node();
  std::string rest = key;
  while (!rest.empty()) {
    const std::size_t dot = rest.find('.');
    std::string part = rest.substr(0, dot);
    rest = dot == std::string::npos ? "" : rest.substr(dot + 1);
    int index = -1;
    const std::size_t br = part.find('[');
    if (br != std::string::npos) {
      index = std::stoi(part.substr(br + 1));
      part = part.substr(0, br);
    }
    if (!node.IsMap() || !node[part].IsDefined()) return root.file();
    node = node[part];
    if (index >= 0 && node.IsSequence() && static_cast<int>(node.size()) > index) node = node[index];
  }
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? root.file() + ":" + std::to_string(mark.line + 1) : root.file();
}

// Reports a broken rule with the file and line of its key.
Reporter FileReporter(const YamlValue& root) {
  return [root](const std::string& key, const std::string& rule, const std::string& value) {
    throw Error(LocateKey(root, key) + ": key '" + key + "': " + rule + ", got " + value);
  };
}

}  // namespace

PlantParams PlantParams::Ideal() const {
  PlantParams p = *this;
  p.friction.enabled = false;
  p.elasticity.enabled = false;
  p.tilt_sensor.type = TiltSensorParams::Type::kHall;
  p.tilt_sensor.quantization = 0;
  p.tilt_sensor.noise_std = 0;
  p.tilt_sensor.offset.setZero();
  p.joint_encoder.counts_per_rev.setZero();  // 0: exact joint angles (no quantisation)
  return p;
}

void Validate(const ModelParams& p, const std::string& where) {
  CheckModel(p, HandReporter(where), "robot", "pendulum");
}

void Validate(const ControlParams& p, const std::string& where) { CheckControl(p, HandReporter(where)); }

void Validate(const EstimationParams& p, double sample_period, const std::string& where) {
  CheckEstimation(p, sample_period, HandReporter(where));
}

void Validate(const PlantParams& p, const std::string& where) {
  PlantParams checked = p;
  // An ideal plant reads exact joint angles (counts_per_rev = 0); that is not a user-facing setting.
  if ((checked.joint_encoder.counts_per_rev.array() == 0).all())
    checked.joint_encoder.counts_per_rev.setOnes();
  CheckPlant(checked, HandReporter(where), "plant.robot", "plant.pendulum");
}

RobotFile ParseRobotFile(const std::string& yaml_text, const std::string& name) {
  const YamlValue root = internal::ParseYaml(yaml_text, name);
  root.AllowOnly({"gravity", "robot", "workspace", "pendulum", "control", "plant"});
  RobotFile file;
  file.path = name;
  ModelParams& m = file.model;
  m.gravity = root.At("gravity").Positive();
  ReadArm(root.At("robot"), m.arm, /*partial=*/false);
  ReadPendulum(root.At("pendulum"), m.pendulum, /*partial=*/false);
  file.workspace = ReadWorkspace(root.At("workspace"));
  file.control = ReadControl(root.At("control"));

  const YamlValue plant = root.At("plant");
  plant.AllowOnly({"seed", "substep", "fall_tilt", "true_parameters", "friction", "elasticity", "sensors"});
  PlantParams& p = file.plant;
  p.model = m;
  p.workspace = file.workspace;
  const std::int64_t seed = plant.At("seed").Integer();
  if (seed < 0) plant.At("seed").Fail("must be a whole number >= 0");
  p.seed = static_cast<std::uint64_t>(seed);
  p.substep = plant.At("substep").Number();
  p.fall_tilt = plant.At("fall_tilt").Number();
  const YamlValue truth = plant.At("true_parameters");
  std::string plant_robot = "robot", plant_pend = "pendulum";
  if (!truth.IsWord("nominal")) {
    if (!truth.IsMap())
      truth.Fail("expected 'nominal' or a mapping with 'robot' and/or 'pendulum' overrides");
    truth.AllowOnly({"robot", "pendulum"});
    if (truth.Has("robot")) {
      ReadArm(truth.At("robot"), p.model.arm, /*partial=*/true);
      plant_robot = "plant.true_parameters.robot";
    }
    if (truth.Has("pendulum")) {
      ReadPendulum(truth.At("pendulum"), p.model.pendulum, /*partial=*/true);
      plant_pend = "plant.true_parameters.pendulum";
    }
  }
  p.friction = ReadFrictionLaw(plant.At("friction"));
  p.elasticity = ReadElasticity(plant.At("elasticity"));
  ReadSensors(plant.At("sensors"), p);

  const Reporter file_reporter = FileReporter(root);
  CheckModel(m, file_reporter, "robot", "pendulum");
  CheckWorkspace(file.workspace, m.arm, file_reporter);
  CheckControl(file.control, file_reporter);
  CheckPlant(p, file_reporter, plant_robot, plant_pend);
  return file;
}

FrictionPolygonParams LoadFrictionPolygonFile(const std::string& path) {
  const YamlValue root = internal::LoadYamlFile(path);
  root.AllowOnly({"friction_compensation"});
  const FrictionPolygonParams p = ReadFrictionPolygon(root.At("friction_compensation"));
  const Reporter file_reporter = FileReporter(root);
  CheckPolygon(p, file_reporter, "friction_compensation");
  return p;
}

RobotFile LoadRobotFile(const std::string& path) {
  return ParseRobotFile(internal::ReadTextFile(path), path);
}

}  // namespace scara
