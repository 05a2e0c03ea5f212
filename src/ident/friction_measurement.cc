#include "scara/ident/friction_measurement.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "scara/common/error.h"
#include "scara/io/csv.h"
#include "scara/model/arm_dynamics.h"

namespace scara {

FrictionMeasurementPlan DefaultFrictionMeasurementPlan(const RobotFile& robot, int joint) {
  FrictionMeasurementPlan plan;
  const FrictionLawParams& f = robot.plant.friction;
  // From a little above the Coulomb level to the torque that the nominal law needs for ~1 rad/s.
  const double lo = f.enabled ? f.coulomb[joint] + 0.15 * f.viscous[joint] : 0.2;
  const double hi = f.enabled ? f.coulomb[joint] + 1.0 * f.viscous[joint] : 2.0;
  for (int i = 0; i < 14; ++i) plan.torque_levels.push_back(lo + (hi - lo) * i / 13.0);
  if (f.enabled) {
    // A constant torque brings the joint to its steady speed with the time constant M_jj / (dF/dv) of the
    // viscous slope; three of them leave 5 % of the start's mismatch.
    const double m = ArmMassMatrix<double>(robot.model.arm, Vec2<double>(plan.start_q))(joint, joint);
    plan.settle_time = std::max(plan.settle_time, 3.0 * m / f.viscous[joint]);
    plan.expected_coulomb = f.coulomb[joint];
    plan.expected_viscous = f.viscous[joint];
    plan.expected_breakaway = f.coulomb[joint] + f.stribeck_torque[joint];
  }
  return plan;
}

void ValidatePlan(const FrictionMeasurementPlan& plan, const ArmParams& arm, int joint) {
  SCARA_THROW_UNLESS(joint == 0 || joint == 1, "friction measurement: joint must be 0 or 1, got " << joint);
  const std::string what = "friction measurement, joint " + std::to_string(joint + 1) + ": ";
  SCARA_THROW_UNLESS(!plan.torque_levels.empty(), what << "the plan needs at least one torque level");
  for (double level : plan.torque_levels) {
    SCARA_THROW_UNLESS(std::isfinite(level) && level > 0 && level <= arm.torque_limit[joint],
                       what << "a torque level must lie in (0, " << arm.torque_limit[joint]
                            << "] N m (the torque limit), got " << level);
  }
  SCARA_THROW_UNLESS(plan.repeats >= 1, what << "repeats must be >= 1, got " << plan.repeats);
  SCARA_THROW_UNLESS(plan.kick_duration >= 0 && plan.kick_torque_factor >= 1 && plan.settle_time > 0 &&
                         plan.average_time > 0,
                     what << "the kick must be >= 0 s at >= 1 times the level, settle and average times > 0 s");
  SCARA_THROW_UNLESS(plan.limit_margin > 0 && 2 * plan.limit_margin < arm.joint_max[joint] - arm.joint_min[joint],
                     what << "limit_margin must lie in (0, half the joint range), got " << plan.limit_margin << " rad");
  SCARA_THROW_UNLESS(plan.breakaway_positions >= 1 && plan.breakaway_ramp > 0 && plan.breakaway_first_motion > 0 &&
                         plan.breakaway_confirm > plan.breakaway_first_motion,
                     what << "the breakaway needs start positions, a positive ramp and "
                             "0 < breakaway_first_motion < breakaway_confirm");
}

std::string CampaignRun::Describe(int repeats) const {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2) << "joint " << joint + 1 << " ";
  if (kind == Kind::kSteady) {
    s << "steady " << (direction > 0 ? "+" : "-") << level << " N m";
  } else {
    s << "breakaway " << (direction > 0 ? "+" : "-") << " at " << position << " rad";
  }
  s << ", repeat " << repeat + 1 << "/" << repeats;
  return s.str();
}

std::vector<CampaignRun> PlanCampaign(const std::array<FrictionMeasurementPlan, 2>& plans, bool with_breakaway,
                                      const ArmSession& session, const Eigen::Vector2d& from) {
  const ArmParams& arm = session.arm();
  for (int j = 0; j < 2; ++j) ValidatePlan(plans[j], arm, j);
  const double T = session.sample_period();
  std::vector<CampaignRun> runs;
  Eigen::Vector2d at = from;  // where the arm is expected to be when each run begins its move
  auto add = [&](CampaignRun r, double run_time, double end_angle) {
    // The brake: about half a second to rest, then the rest time.
    r.expected_duration = session.MoveDuration(at, r.start) + run_time + 0.5 + session.rest_time();
    at = r.start;
    at[r.joint] = end_angle;
    runs.push_back(r);
  };
  for (int joint = 0; joint < 2; ++joint) {
    const FrictionMeasurementPlan& plan = plans[joint];
    const int other = 1 - joint;
    const double lo = arm.joint_min[joint] + plan.limit_margin, hi = arm.joint_max[joint] - plan.limit_margin;
    // A run of this joint from `position`, the other joint held at its start angle.
    auto make = [&](CampaignRun::Kind kind, int repeat, double dir, double position) {
      CampaignRun run;
      run.kind = kind;
      run.joint = joint;
      run.repeat = repeat;
      run.direction = dir;
      run.position = position;
      run.start[joint] = position;
      run.start[other] = plan.start_q[other];
      return run;
    };
    for (int r = 0; r < plan.repeats; ++r) {
      for (double level : plan.torque_levels) {
        for (double dir : {1.0, -1.0}) {
          CampaignRun run = make(CampaignRun::Kind::kSteady, r, dir, dir > 0 ? lo : hi);
          run.level = level;
          // The run ends where it got to after settle + average, or at the far end when it is fast.
          const double run_time = plan.settle_time + plan.average_time;
          const double v = plan.expected_viscous > 0
                               ? std::max(0.0, (level - plan.expected_coulomb) / plan.expected_viscous)
                               : std::numeric_limits<double>::infinity();
          const double travel = std::min(v * run_time, hi - lo);
          add(run, std::min(run_time, v > 0 ? (hi - lo) / v : run_time), run.position + dir * travel);
        }
      }
    }
    if (!with_breakaway) continue;
    const double ramp_torque =
        plan.expected_breakaway > 0 ? std::min(plan.expected_breakaway, arm.torque_limit[joint]) : arm.torque_limit[joint];
    for (int r = 0; r < plan.repeats; ++r) {
      for (int i = 0; i < plan.breakaway_positions; ++i) {
        for (double dir : {1.0, -1.0}) {
          const CampaignRun run = make(CampaignRun::Kind::kBreakaway, r, dir,
                                       lo + (hi - lo) * (i + 0.5) / plan.breakaway_positions);
          add(run, ramp_torque / plan.breakaway_ramp + T, run.position);
        }
      }
    }
  }
  return runs;
}

double ExpectedDuration(const std::vector<CampaignRun>& runs) {
  double d = 0;
  for (const CampaignRun& r : runs) d += r.expected_duration;
  return d;
}

FrictionPoint MeasureSteady(ArmSession& session, const FrictionMeasurementPlan& plan, const CampaignRun& run) {
  const ArmParams& arm = session.arm();
  const int joint = run.joint;
  const double T = session.sample_period();
  const double dir = run.direction;
  session.MoveTo(run.start);
  const double far =
      dir > 0 ? arm.joint_max[joint] - plan.limit_margin : arm.joint_min[joint] + plan.limit_margin;
  const long n_kick = std::lround(plan.kick_duration / T);
  const long n_settle = std::lround(plan.settle_time / T);
  const long n_total = n_settle + std::lround(plan.average_time / T);
  FrictionPoint p;
  p.joint = joint;
  p.repeat = run.repeat;
  p.position = session.last().q[joint];
  p.torque = dir * run.level;
  double q_start = 0, t_start = 0, q_end = 0, t_end = 0;
  bool reached = false, hit_limit = false;
  for (long k = 0; k <= n_total; ++k) {
    const ArmSample& s = session.Read();
    const double q = s.q[joint];
    Eigen::Vector2d tau = session.PositionTorque(s, run.start);  // holds the other joint
    const double stop_at = q + dir * session.StoppingDistance(s, joint);
    if ((dir > 0 && stop_at >= far) || (dir < 0 && stop_at <= far)) {
      hit_limit = true;
      tau[joint] = 0;
      session.Write(tau);
      break;
    }
    if (k == n_settle) {
      q_start = q;
      t_start = s.t;
      reached = true;
    }
    q_end = q;
    t_end = s.t;
    tau[joint] = dir * (k < n_kick ? std::max(run.level, plan.kick_torque_factor * run.level) : run.level);
    session.Write(tau);
  }
  session.Brake();
  if (reached && !hit_limit && t_end > t_start) {
    p.velocity = (q_end - q_start) / (t_end - t_start);
    p.steady = std::fabs(p.velocity) > 1e-3;
  }
  return p;
}

BreakawayPoint MeasureBreakaway(ArmSession& session, const FrictionMeasurementPlan& plan, const CampaignRun& run) {
  const ArmParams& arm = session.arm();
  const int joint = run.joint;
  const double T = session.sample_period();
  const long n_max = std::lround(std::ceil(arm.torque_limit[joint] / (plan.breakaway_ramp * T)));
  session.MoveTo(run.start);
  BreakawayPoint p;
  p.joint = joint;
  p.repeat = run.repeat;
  p.position = session.last().q[joint];
  const double q0 = p.position;
  for (long k = 0; k < n_max; ++k) {
    const ArmSample& s = session.Read();
    Eigen::Vector2d tau = session.PositionTorque(s, run.start);  // holds the other joint
    const double moved = std::fabs(s.q[joint] - q0);
    if (moved > plan.breakaway_confirm) {
      p.moved = true;
      tau[joint] = 0;
      session.Write(tau);
      break;
    }
    const double tau_k = run.direction * plan.breakaway_ramp * T * static_cast<double>(k);
    // Still at rest at this sample: the joint broke away under a torque no smaller than this one.
    if (moved <= plan.breakaway_first_motion) p.torque = tau_k;
    tau[joint] = tau_k;
    session.Write(tau);
  }
  session.Brake();
  return p;
}

void RunCampaign(ArmSession& session, const std::array<FrictionMeasurementPlan, 2>& plans,
                 const std::vector<CampaignRun>& runs, FrictionMeasurements* out,
                 const ProgressCallback& progress) {
  SCARA_THROW_UNLESS(out != nullptr, "RunCampaign: no output");
  const double remaining_total = ExpectedDuration(runs);
  double expected_done = 0;
  double t0 = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const CampaignRun& run = runs[i];
    const FrictionMeasurementPlan& plan = plans[run.joint];
    const std::string name = run.Describe(plan.repeats);
    session.SetRun(name);
    if (i == 0) t0 = session.last().t;
    if (progress) {
      RunProgress p;
      p.run = name;
      p.index = static_cast<int>(i);
      p.total = static_cast<int>(runs.size());
      p.elapsed = session.last().t - t0;
      p.remaining = remaining_total - expected_done;
      progress(p);
    }
    if (run.kind == CampaignRun::Kind::kSteady) {
      out->steady.push_back(MeasureSteady(session, plan, run));
    } else {
      out->breakaway.push_back(MeasureBreakaway(session, plan, run));
    }
    expected_done += run.expected_duration;
  }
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

std::string DescribePlans(const std::array<FrictionMeasurementPlan, 2>& plans, bool with_breakaway) {
  std::ostringstream s;
  s << std::setprecision(4);
  for (int j = 0; j < 2; ++j) {
    const FrictionMeasurementPlan& p = plans[j];
    s << (j ? "; " : "") << "joint " << j + 1 << ": " << p.repeats << " repeats of " << p.torque_levels.size()
      << " levels " << p.torque_levels.front() << ".." << p.torque_levels.back() << " N m, settle "
      << p.settle_time << " s, average " << p.average_time << " s";
    if (with_breakaway) {
      s << ", breakaway at " << p.breakaway_positions << " angles, " << p.breakaway_ramp << " N m/s";
    }
  }
  return s.str();
}

void WriteFrictionMeasurements(std::ostream& out, const FrictionMeasurements& m) {
  // Comments are one line each: a newline in a name would end them.
  auto one_line = [](std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    return text;
  };
  if (!m.robot.empty()) out << "# robot: " << one_line(m.robot) << "\n";
  if (!m.plan.empty()) out << "# plan: " << one_line(m.plan) << "\n";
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
  for (const std::string& c : t.comments) {
    if (c.rfind("robot: ", 0) == 0) m.robot = c.substr(7);
    if (c.rfind("plan: ", 0) == 0) m.plan = c.substr(6);
  }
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
