#include "scara/ident/friction_measurement.h"

#include <algorithm>
#include <cmath>
#include <iomanip>

#include "scara/common/error.h"
#include "scara/io/csv.h"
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
        p.position = x0[joint];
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

std::vector<BreakawayPoint> MeasureBreakaway(const PlantParams& plant_params, int joint,
                                             const FrictionMeasurementPlan& plan) {
  SCARA_THROW_UNLESS(joint == 0 || joint == 1, "MeasureBreakaway: joint must be 0 or 1, got " << joint);
  SCARA_THROW_UNLESS(plan.breakaway_positions >= 1 && plan.repeats >= 1 && plan.breakaway_ramp > 0 &&
                         plan.breakaway_first_motion > 0 &&
                         plan.breakaway_confirm > plan.breakaway_first_motion,
                     "MeasureBreakaway: the plan needs start positions, repeats, a positive ramp and "
                     "0 < breakaway_first_motion < breakaway_confirm");
  const ArmParams& arm = plant_params.model.arm;
  const int other = 1 - joint;
  const double T = 0.002;  // s, the hold loop's sample period
  const long n_max = std::lround(std::ceil(arm.torque_limit[joint] / (plan.breakaway_ramp * T)));
  std::vector<BreakawayPoint> out;
  for (int r = 0; r < plan.repeats; ++r) {
    PlantParams pp = plant_params.WithoutPendulum();
    pp.seed = plant_params.seed + static_cast<std::uint64_t>(r);
    Plant plant(pp);
    const double lo = arm.joint_min[joint] + plan.limit_margin;
    const double hi = arm.joint_max[joint] - plan.limit_margin;
    for (int i = 0; i < plan.breakaway_positions; ++i) {
      for (double dir : {1.0, -1.0}) {
        State<double> x0 = State<double>::Zero();
        x0.head<2>() = plan.start_q;
        x0[joint] = lo + (hi - lo) * (i + 0.5) / plan.breakaway_positions;
        plant.Reset(x0);
        const double q0 = plant.Read().q_encoder[joint];
        const double q_hold = plan.start_q[other];
        double q_prev_other = q_hold;
        BreakawayPoint p;
        p.joint = joint;
        p.repeat = r;
        p.position = x0[joint];
        for (long k = 0; k < n_max; ++k) {
          const Measurement m = plant.Read();
          const double moved = std::fabs(m.q_encoder[joint] - q0);
          if (moved > plan.breakaway_confirm) {
            p.moved = true;
            break;
          }
          const double tau_k = dir * plan.breakaway_ramp * T * static_cast<double>(k);
          // Still at rest at this sample: the joint broke away under a torque no smaller than this one.
          if (moved <= plan.breakaway_first_motion) p.torque = tau_k;
          const double dq_other = (m.q_encoder[other] - q_prev_other) / T;
          q_prev_other = m.q_encoder[other];
          Eigen::Vector2d tau;
          tau[joint] = tau_k;
          tau[other] = -plan.hold_stiffness * (m.q_encoder[other] - q_hold) - plan.hold_damping * dq_other;
          plant.Advance(tau, T);
        }
        out.push_back(p);
      }
    }
  }
  return out;
}

BreakawayTorque MeanBreakaway(const std::vector<BreakawayPoint>& points, int joint) {
  double sum[2] = {0, 0}, sq[2] = {0, 0};
  int n[2] = {0, 0};
  for (const BreakawayPoint& p : points) {
    if (p.joint != joint || !p.moved) continue;
    const int side = p.torque > 0 ? 1 : 0;
    sum[side] += std::fabs(p.torque);
    sq[side] += p.torque * p.torque;
    ++n[side];
  }
  auto mean = [&](int s) { return n[s] ? sum[s] / n[s] : 0.0; };
  auto sem = [&](int s) {
    if (n[s] < 2) return 0.0;
    const double var = std::max(0.0, (sq[s] - n[s] * mean(s) * mean(s)) / (n[s] - 1));
    return std::sqrt(var / n[s]);
  };
  BreakawayTorque b;
  b.negative = mean(0);
  b.positive = mean(1);
  b.negative_std = sem(0);
  b.positive_std = sem(1);
  b.negative_count = n[0];
  b.positive_count = n[1];
  return b;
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

void WriteFrictionMeasurements(std::ostream& out, const FrictionMeasurements& m) {
  out << std::setprecision(10) << "kind,joint,repeat,position,torque,velocity,valid\n";
  for (const FrictionPoint& p : m.steady) {
    out << "steady," << p.joint + 1 << "," << p.repeat << "," << p.position << "," << p.torque << ","
        << p.velocity << "," << (p.steady ? 1 : 0) << "\n";
  }
  for (const BreakawayPoint& p : m.breakaway) {
    out << "breakaway," << p.joint + 1 << "," << p.repeat << "," << p.position << "," << p.torque << ",0,"
        << (p.moved ? 1 : 0) << "\n";
  }
}

FrictionMeasurements ReadFrictionMeasurements(const std::string& path) {
  const CsvTable t = ReadCsvTable(path, {"kind", "joint", "repeat", "position", "torque", "velocity", "valid"},
                                  "friction measurement");
  FrictionMeasurements m;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const std::string& kind = t.rows[i][0];
    SCARA_THROW_UNLESS(kind == "steady" || kind == "breakaway",
                       path << ":" << t.line[i] << ": column 'kind': expected 'steady' or 'breakaway', got '"
                            << kind << "'");
    const double joint = t.Number(i, 1), repeat = t.Number(i, 2), valid = t.Number(i, 6);
    SCARA_THROW_UNLESS(joint == 1 || joint == 2,
                       path << ":" << t.line[i] << ": column 'joint': expected 1 or 2, got " << joint);
    SCARA_THROW_UNLESS(repeat >= 0 && repeat == std::floor(repeat),
                       path << ":" << t.line[i] << ": column 'repeat': expected a whole number >= 0, got "
                            << repeat);
    SCARA_THROW_UNLESS(valid == 0 || valid == 1,
                       path << ":" << t.line[i] << ": column 'valid': expected 0 or 1, got " << valid);
    if (kind == "steady") {
      FrictionPoint p;
      p.joint = static_cast<int>(joint) - 1;
      p.repeat = static_cast<int>(repeat);
      p.position = t.Number(i, 3);
      p.torque = t.Number(i, 4);
      p.velocity = t.Number(i, 5);
      p.steady = valid == 1;
      m.steady.push_back(p);
    } else {
      SCARA_THROW_UNLESS(t.Number(i, 5) == 0, path << ":" << t.line[i]
                                                   << ": column 'velocity': a breakaway run starts from rest, "
                                                      "expected 0, got "
                                                   << t.rows[i][5]);
      BreakawayPoint p;
      p.joint = static_cast<int>(joint) - 1;
      p.repeat = static_cast<int>(repeat);
      p.position = t.Number(i, 3);
      p.torque = t.Number(i, 4);
      p.moved = valid == 1;
      m.breakaway.push_back(p);
    }
  }
  SCARA_THROW_UNLESS(!m.steady.empty(), path << ": not a friction measurement: it holds no 'steady' run");
  return m;
}

}  // namespace scara
