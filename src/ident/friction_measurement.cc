#include "scara/ident/friction_measurement.h"

#include <algorithm>
#include <cmath>

#include "scara/common/error.h"
#include "scara/plant/plant.h"

namespace scara {

FrictionMeasurementPlan DefaultFrictionMeasurementPlan(const RobotFile& robot, int joint) {
  FrictionMeasurementPlan plan;
  const FrictionLawParams& f = robot.plant.friction;
  // From a little above the Coulomb level to the torque that the nominal law needs for ~1 rad/s.
  const double lo = f.enabled ? f.coulomb[joint] + 0.15 * f.viscous[joint] : 0.2;
  const double hi = f.enabled ? f.coulomb[joint] + 1.0 * f.viscous[joint] : 2.0;
  for (int i = 0; i < 14; ++i) plan.torque_levels.push_back(lo + (hi - lo) * i / 13.0);
  return plan;
}

std::vector<FrictionPoint> MeasureFriction(const PlantParams& plant_params, int joint,
                                           const FrictionMeasurementPlan& plan) {
  SCARA_THROW_UNLESS(joint == 0 || joint == 1, "MeasureFriction: joint must be 0 or 1, got " << joint);
  SCARA_THROW_UNLESS(!plan.torque_levels.empty() && plan.repeats >= 1,
                     "MeasureFriction: the plan needs torque levels and at least one repeat");
  const ArmParams& arm = plant_params.model.arm;
  const int other = 1 - joint;
  const double T = 0.002;  // s, the hold loop's sample period
  std::vector<FrictionPoint> out;
  for (int r = 0; r < plan.repeats; ++r) {
    PlantParams pp = plant_params.WithoutPendulum();
    pp.seed = plant_params.seed + static_cast<std::uint64_t>(r);
    Plant plant(pp);
    for (double level : plan.torque_levels) {
      for (double dir : {1.0, -1.0}) {
        // Start at the end of the range the run moves away from.
        State<double> x0 = State<double>::Zero();
        x0.head<2>() = plan.start_q;
        x0[joint] =
            dir > 0 ? arm.joint_min[joint] + plan.limit_margin : arm.joint_max[joint] - plan.limit_margin;
        plant.Reset(x0);
        const double q_hold = plan.start_q[other];
        const double far =
            dir > 0 ? arm.joint_max[joint] - plan.limit_margin : arm.joint_min[joint] + plan.limit_margin;
        const long n_kick = std::lround(plan.kick_duration / T);
        const long n_settle = std::lround(plan.settle_time / T);
        const long n_total = n_settle + std::lround(plan.average_time / T);
        double q_prev_other = q_hold, q_start = 0, t_start = 0;
        bool reached = false, hit_limit = false;
        for (long k = 0; k < n_total; ++k) {
          const Measurement m = plant.Read();
          const double q = m.q_encoder[joint];
          if ((dir > 0 && q >= far) || (dir < 0 && q <= far)) {
            hit_limit = true;
            break;
          }
          if (k == n_settle) {
            q_start = q;
            t_start = m.t;
            reached = true;
          }
          const double dq_other = (m.q_encoder[other] - q_prev_other) / T;
          q_prev_other = m.q_encoder[other];
          Eigen::Vector2d tau;
          tau[joint] = dir * (k < n_kick ? std::max(level, plan.kick_torque_factor * level) : level);
          tau[other] = -plan.hold_stiffness * (m.q_encoder[other] - q_hold) - plan.hold_damping * dq_other;
          plant.Advance(tau, T);
        }
        FrictionPoint p;
        p.joint = joint;
        p.repeat = r;
        p.torque = dir * level;
        if (reached && !hit_limit) {
          const Measurement m = plant.Read();
          p.velocity = (m.q_encoder[joint] - q_start) / (m.t - t_start);
          p.steady = std::fabs(p.velocity) > 1e-3;
        }
        out.push_back(p);
      }
    }
  }
  return out;
}

std::vector<FrictionSample> SteadySamples(const std::vector<FrictionPoint>& points, int joint) {
  std::vector<FrictionSample> out;
  for (const FrictionPoint& p : points) {
    if (p.joint == joint && p.steady) out.push_back({p.velocity, p.torque});
  }
  return out;
}

}  // namespace scara

namespace scara {

std::vector<FrictionSample> MeanSamples(const std::vector<FrictionPoint>& points, int joint) {
  std::vector<FrictionSample> out;
  std::vector<int> count;
  for (const FrictionPoint& p : points) {
    if (p.joint != joint || !p.steady) continue;
    std::size_t i = 0;
    while (i < out.size() && out[i].torque != p.torque) ++i;
    if (i == out.size()) {
      out.push_back({0.0, p.torque});
      count.push_back(0);
    }
    out[i].velocity += p.velocity;
    ++count[i];
  }
  for (std::size_t i = 0; i < out.size(); ++i) out[i].velocity /= count[i];
  return out;
}

}  // namespace scara
