// Fitting the paper's 5-segment friction polygon (Fig. 5) to steady-state (velocity, torque) measurements
// with Ceres (docs/identification.md).
//
// The polygon is continuous and piecewise linear with breakpoints v_0 < ... < v_5. Constant torques can only
// hold steady speeds on the rising part of the friction curve, so the measurements leave a gap around zero
// velocity: v_0 and v_5 sit at the fastest measured speeds, v_2 and v_3 at the slowest of each direction, and
// the middle segment bridges the gap. One breakpoint inside each direction's range (v_1, v_4, parametrised by
// a sigmoid so that they stay in their interval) and all six torques are fitted together. The polygon is NOT
// forced to be odd-symmetric: harmonic-drive friction is often direction-dependent (the paper's Fig. 4 is not
// symmetric either), and a symmetric one is the special case the data can still choose. A robust (Cauchy)
// loss keeps outliers — a measurement taken before the transient had died away, a stick-slip episode — from
// pulling the curve.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scara/model/friction_model.h"

namespace scara {

struct FrictionSample {
  double velocity = 0;  // rad/s, steady joint velocity
  double torque = 0;    // N m, the constant torque that held it (= the friction torque in steady state)
};

// The static friction of a joint: the torque at which it breaks away from rest, per direction.
struct BreakawayTorque {
  double negative = 0;  // N m, magnitude, moving in the negative direction
  double positive = 0;  // N m
  double negative_std = 0, positive_std = 0;  // N m, standard error of the means
  int negative_count = 0, positive_count = 0;
};

struct PolygonFitOptions {
  double robust_scale = 0.05;  // N m, Cauchy loss scale (about the measurement noise)
  // Breakaway-anchored polygon only: the speed at which the middle segment reaches the breakaway torque. The
  // default is about 4 encoder counts per 2 ms sample, the slowest motion the controllers' rate estimate
  // resolves.
  double sticking_velocity = 0.03;  // rad/s
  int max_iterations = 200;
  int min_points_per_segment = 1;  // in each segment that holds measurements (all but the middle one)
};

struct PolygonFit {
  PolygonFriction::Joint polygon;        // the fitted curve
  std::array<double, 6> velocity_std{};  // rad/s, 1-sigma of the breakpoints (outer ones fixed: 0)
  std::array<double, 6> torque_std{};    // N m, 1-sigma of the torques at the breakpoints
  double rms_residual = 0;               // N m, over all samples
  double max_abs_residual = 0;           // N m
  int iterations = 0;
  std::vector<int> points_per_segment;  // measurements in each of the 5 segments (the middle one: 0)
};

// Throws scara::Error (naming `what`) for too few points, non-finite data, velocities that do not span both
// directions at more than one speed each or leave a segment with fewer than options.min_points_per_segment
// points, or a solver failure.
PolygonFit FitFrictionPolygon(const std::vector<FrictionSample>& samples, const PolygonFitOptions& options,
                              const std::string& what);

// The breakaway-anchored polygon: breakpoints at the fastest and the slowest measured speed of each
// direction and at +-options.sticking_velocity; the middle segment rises to the measured breakaway torques,
// the next ones bridge the unmeasurable falling branch to the slowest steady measurement, and the outer
// ones' torques are fitted (Ceres, same robust loss) to the steady data. This is the polygon the controllers
// should use: near rest, where a balancing robot lives, it compensates the static friction that the paper's
// polygon (fitted to the steady data alone) misses. Also throws when the sticking velocity is not below the
// slowest measured speed, or a breakaway torque is not positive and finite.
PolygonFit FitFrictionPolygon(const std::vector<FrictionSample>& samples, const BreakawayTorque& breakaway,
                              const PolygonFitOptions& options, const std::string& what);

}  // namespace scara
