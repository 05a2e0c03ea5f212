#include "scara/ident/friction_identification.h"

#include <iomanip>

#include "scara/common/error.h"

namespace scara {

namespace {
void CheckOptions(const FrictionIdentificationOptions& o) {
  SCARA_THROW_UNLESS(o.repeats >= 1 && o.repeats <= 100,
                     "friction identification: repeats (--repeats) must lie in [1, 100], got " << o.repeats);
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

FrictionIdentification IdentifyFriction(const RobotFile& robot, const FrictionIdentificationOptions& options) {
  CheckOptions(options);
  SCARA_THROW_UNLESS(robot.plant.friction.enabled,
                     robot.path << ": key 'plant.friction' is 'none': there is no friction to identify");
  FrictionIdentification id;
  id.source = robot.path;
  id.origin = "the plant of " + robot.path + ", " + std::to_string(options.repeats) + " repeats";
  for (int j = 0; j < 2; ++j) {
    FrictionMeasurementPlan plan = DefaultFrictionMeasurementPlan(robot, j);
    plan.repeats = options.repeats;
    for (const FrictionPoint& p : MeasureFriction(robot.plant, j, plan)) id.data.steady.push_back(p);
    if (options.polygon == PolygonKind::kAnchored) {
      for (const BreakawayPoint& p : MeasureBreakaway(robot.plant, j, plan)) id.data.breakaway.push_back(p);
    }
  }
  return Fit(std::move(id), options);
}

FrictionIdentification FitFrictionMeasurements(const FrictionMeasurements& data, const std::string& source,
                                               const FrictionIdentificationOptions& options) {
  CheckOptions(options);
  FrictionIdentification id;
  id.source = source;
  id.origin = "the measurement file " + source;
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
