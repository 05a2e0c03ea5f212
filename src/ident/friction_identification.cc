#include "scara/ident/friction_identification.h"

#include <chrono>
#include <iomanip>

#include "scara/common/error.h"
#include "scara/hw/simulated_robot.h"
#include "scara/hw/udp_robot.h"
#include "scara/plant/plant.h"

namespace scara {

namespace {
void CheckOptions(const FrictionIdentificationOptions& o) {
  SCARA_THROW_UNLESS(o.repeats >= 1 && o.repeats <= 100,
                     "friction identification: repeats (--repeats) must lie in [1, 100], got " << o.repeats);
  SCARA_THROW_UNLESS(o.levels >= 2 && o.levels <= 100,
                     "friction identification: torque levels (--levels) must lie in [2, 100], got " << o.levels);
  SCARA_THROW_UNLESS(o.breakaway_positions >= 1 && o.breakaway_positions <= 100,
                     "friction identification: breakaway start angles (--breakaway-positions) must lie in "
                     "[1, 100], got " << o.breakaway_positions);
  SCARA_THROW_UNLESS(o.breakaway_ramp > 0 && o.breakaway_ramp <= 10,
                     "friction identification: the breakaway ramp (--breakaway-ramp) must lie in (0, 10] N m/s, got "
                         << o.breakaway_ramp);
  SCARA_THROW_UNLESS(o.fit.sticking_velocity > 0,
                     "friction identification: the sticking velocity (--sticking-velocity) must be > 0 rad/s, got "
                         << o.fit.sticking_velocity);
}

FrictionIdentification Fit(FrictionIdentification id, const FrictionIdentificationOptions& options) {
  id.polygon = options.polygon;
  for (int j = 0; j < 2; ++j) {
    const std::string what = id.source + ", joint " + std::to_string(j + 1);
    id.means[j] = MeanSamples(id.data.steady, j);
    if (options.polygon == PolygonKind::kAnchored) {
      id.breakaway[j] = MeanBreakaway(id.data.breakaway, j);
      id.fits[j] = FitFrictionPolygon(id.means[j], id.breakaway[j], options.fit, what);
    } else {
      id.fits[j] = FitFrictionPolygon(id.means[j], options.fit, what);
    }
  }
  return id;
}
}  // namespace

std::array<FrictionMeasurementPlan, 2> FrictionPlans(const RobotFile& robot,
                                                     const FrictionIdentificationOptions& options) {
  CheckOptions(options);
  std::array<FrictionMeasurementPlan, 2> plans;
  for (int j = 0; j < 2; ++j) {
    FrictionMeasurementPlan& plan = plans[j];
    plan = DefaultFrictionMeasurementPlan(robot, j);
    const double lo = plan.torque_levels.front(), hi = plan.torque_levels.back();
    plan.torque_levels.clear();
    for (int i = 0; i < options.levels; ++i) plan.torque_levels.push_back(lo + (hi - lo) * i / (options.levels - 1));
    plan.repeats = options.repeats;
    plan.breakaway_positions = options.breakaway_positions;
    plan.breakaway_ramp = options.breakaway_ramp;
    ValidatePlan(plan, robot.model.arm, j);
  }
  return plans;
}

FrictionIdentification IdentifyFriction(const RobotFile& robot, RobotInterface& arm, const std::string& robot_name,
                                        const FrictionIdentificationOptions& options) {
  CheckOptions(options);
  SCARA_THROW_UNLESS(robot.plant.friction.enabled,
                     robot.path << ": key 'plant.friction' is 'none': there is no friction to identify");
  const std::array<FrictionMeasurementPlan, 2> plans = FrictionPlans(robot, options);
  FrictionIdentification id;
  id.source = robot_name;
  id.origin = robot_name + ", " + std::to_string(options.repeats) + " repeats";
  FrictionCampaign& c = id.campaign.emplace();
  c.robot = robot_name;
  id.data.robot = robot_name;
  id.data.plan = DescribePlans(plans, options.polygon == PolygonKind::kAnchored);
  const auto wall_start = std::chrono::steady_clock::now();
  ArmSession session(arm, robot, options.session);
  const bool breakaway = options.polygon == PolygonKind::kAnchored;
  double t_first = 0;
  try {
    // The first sample tells where the arm is; it is held there while the campaign is planned from it.
    const ArmSample& first = session.Read();
    t_first = first.t;
    const Eigen::Vector2d q0 = first.q;
    session.Write(session.PositionTorque(first, q0));
    const std::vector<CampaignRun> runs = PlanCampaign(plans, breakaway, session, q0);
    c.runs_planned = static_cast<int>(runs.size());
    c.expected_duration = ExpectedDuration(runs);
    RunCampaign(session, plans, runs, &id.data, options.progress);
    session.TorqueOff();
  } catch (const IdentificationStopped& e) {
    c.stop = FrictionCampaign::Stop{e.reason(), e.time(), e.run(), e.what()};
  } catch (const RobotLinkLost& e) {
    c.stop = FrictionCampaign::Stop{StopReason::kLinkLost, session.last().t, "", e.what()};
  }
  c.runs_done = static_cast<int>(id.data.steady.size() + id.data.breakaway.size());
  c.duration = session.last().t - t_first;
  c.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (c.stop) return id;
  return Fit(std::move(id), options);
}

FrictionIdentification IdentifyFriction(const RobotFile& robot, const FrictionIdentificationOptions& options) {
  const std::array<FrictionMeasurementPlan, 2> plans = FrictionPlans(robot, options);
  Plant plant(robot.plant.WithoutPendulum());
  State<double> x0 = State<double>::Zero();
  x0.head<2>() = plans[0].start_q;
  plant.Reset(x0);
  SimulatedRobot simulated(plant, robot.control.sample_period, 0);
  return IdentifyFriction(robot, simulated, "the simulated robot of " + robot.path, options);
}

FrictionIdentification FitFrictionMeasurements(const FrictionMeasurements& data, const std::string& source,
                                               const FrictionIdentificationOptions& options) {
  CheckOptions(options);
  FrictionIdentification id;
  id.source = source;
  id.origin = "the measurement file " + source + (data.robot.empty() ? "" : " (measured on " + data.robot + ")");
  id.data = data;
  return Fit(std::move(id), options);
}

void WriteFrictionFile(std::ostream& out, const FrictionIdentification& id) {
  out << std::setprecision(8)
      << "# Friction polygons (5 segments per joint, joint side) identified by `scara-balance identify "
         "friction`\n"
      << "# from " << id.origin << ", " << ToString(id.polygon) << " polygon.\n"
      << "friction_compensation:\n";
  for (int j = 0; j < 2; ++j) {
    out << "  joint" << j + 1 << ": {velocity: [";
    for (int k = 0; k < 6; ++k) out << (k ? ", " : "") << id.fits[j].polygon.velocity[k];
    out << "], torque: [";
    for (int k = 0; k < 6; ++k) out << (k ? ", " : "") << id.fits[j].polygon.torque[k];
    out << "]}   # rad/s, N m\n";
  }
}

void WriteFrictionMeansCsv(std::ostream& out, const FrictionIdentification& id) {
  out << "joint,torque,velocity\n";
  for (int j = 0; j < 2; ++j) {
    for (const FrictionSample& s : id.means[j]) out << j + 1 << "," << s.torque << "," << s.velocity << "\n";
  }
}

void WritePolygonCsv(std::ostream& out, const FrictionIdentification& id) {
  out << "joint,velocity,torque,velocity_std,torque_std\n";
  for (int j = 0; j < 2; ++j) {
    const PolygonFit& f = id.fits[j];
    for (int k = 0; k < 6; ++k) {
      out << j + 1 << "," << f.polygon.velocity[k] << "," << f.polygon.torque[k] << "," << f.velocity_std[k]
          << "," << f.torque_std[k] << "\n";
    }
  }
}

}  // namespace scara
