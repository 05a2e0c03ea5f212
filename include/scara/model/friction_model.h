// The friction-model interface F(q, dq) of eq. 12/13, and the models behind it.
//
// A FrictionModel gives the friction torque (joint side, N m) that opposes the motion at joint angles q and
// rates dq, so that the net torque on the links is tau - F(q, dq). The dynamic compensation adds F to the
// rigid-body torque. Implementations: NoFriction; PolygonFriction, the 5-segment piecewise-linear curve of
// the paper's Fig. 5 that controllers use; and SteadyStateFriction, the plant's friction law in steady
// sliding (the truth that identification should recover; sticking itself is handled by the plant).
#pragma once

#include <array>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "scara/params/params.h"

namespace scara {

class FrictionModel {
 public:
  virtual ~FrictionModel() = default;
  // Friction torque, N m, joint side, for joint angles q (rad) and rates dq (rad/s).
  virtual Eigen::Vector2d Torque(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const = 0;
  virtual std::string Name() const = 0;
};

class NoFriction final : public FrictionModel {
 public:
  Eigen::Vector2d Torque(const Eigen::Vector2d&, const Eigen::Vector2d&) const override {
    return Eigen::Vector2d::Zero();
  }
  std::string Name() const override { return "none"; }
};

// A continuous piecewise-linear friction curve per joint with kSegments segments: breakpoints velocity[0] <
// ... < velocity[kSegments] (rad/s) and the friction torques there (N m). Between breakpoints it
// interpolates; beyond the outer ones it extends the outer segments.
class PolygonFriction final : public FrictionModel {
 public:
  static constexpr int kSegments = 5;
  static constexpr int kPoints = kSegments + 1;
  struct Joint {
    std::array<double, kPoints> velocity;  // rad/s, strictly increasing
    std::array<double, kPoints> torque;    // N m
  };
  // Throws scara::Error (naming `where` and the joint) unless the breakpoints are finite and increasing.
  PolygonFriction(const std::array<Joint, 2>& joints, const std::string& where = "PolygonFriction");

  Eigen::Vector2d Torque(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const override;
  std::string Name() const override { return "polygon"; }
  const std::array<Joint, 2>& joints() const { return joints_; }
  // The curve of one joint at velocity v.
  static double Evaluate(const Joint& joint, double v);

 private:
  std::array<Joint, 2> joints_;
};

// The plant's friction law in steady sliding, see FrictionLawParams:
//   F_j(q, v) = sign(v) [ Fc + A sin(2 pi q / P) + Fs exp(-(v/vs)^2) ] + b v,   F_j(q, 0) = 0.
class SteadyStateFriction final : public FrictionModel {
 public:
  explicit SteadyStateFriction(const FrictionLawParams& params);
  Eigen::Vector2d Torque(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const override;
  std::string Name() const override { return "steady_state_law"; }

  // One joint, sliding in `direction` (+1 or -1) when v = 0 (the limit v -> 0 from that side).
  double Sliding(int joint, double q, double v, double direction) const;
  // The same with the Coulomb and Stribeck part's sign fixed to `direction` whatever the sign of v: what an
  // integrator uses within one step of a joint known to slide that way (so that a step that overshoots zero
  // velocity keeps braking, and the crossing can be located, instead of the friction flipping inside the
  // step).
  double SlidingInDirection(int joint, double q, double v, double direction) const;
  // The largest friction torque the joint can hold at rest (breakaway), N m: Fc + A sin(2 pi q / P) + Fs.
  double Breakaway(int joint, double q) const;
  const FrictionLawParams& params() const { return params_; }

 private:
  FrictionLawParams params_;
};

}  // namespace scara
