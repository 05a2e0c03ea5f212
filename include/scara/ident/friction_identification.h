// `scara-balance identify friction` as a library call: measure the plant's friction (constant-torque runs,
// and for the anchored polygon the breakaway ramps), or take a recorded measurement file, and fit the
// 5-segment polygon per joint (docs/identification.md). The result carries everything the command writes:
// the friction file the controllers read, the measurement, the per-level means and the polygon tables.
#pragma once

#include <array>
#include <ostream>
#include <string>
#include <vector>

#include "scara/common/enum_names.h"
#include "scara/ident/friction_measurement.h"
#include "scara/ident/polygon_fit.h"
#include "scara/params/params.h"

namespace scara {

// anchored: the middle segment rises to the measured breakaway torque at +-sticking velocity (for control);
// paper: fitted to the steady data alone, free inner breakpoints (Fig. 5).
enum class PolygonKind { kAnchored, kPaper };
template <>
struct EnumNames<PolygonKind> {
  static constexpr std::array<std::pair<PolygonKind, const char*>, 2> kNames{
      {{PolygonKind::kAnchored, "anchored"}, {PolygonKind::kPaper, "paper"}}};
};

struct FrictionIdentificationOptions {
  PolygonKind polygon = PolygonKind::kAnchored;
  PolygonFitOptions fit;
  int repeats = 3;  // runs of the plant per joint (each with its own friction variation), in [1, 100]
};

struct FrictionIdentification {
  std::string source;  // the robot file whose plant was measured, or the measurement file fitted
  std::string origin;  // where the data came from, in words (the friction file's header)
  PolygonKind polygon = PolygonKind::kAnchored;
  FrictionMeasurements data;
  std::array<std::vector<FrictionSample>, 2> means;  // per joint and torque level (MeanSamples)
  std::array<BreakawayTorque, 2> breakaway;          // anchored only
  std::array<PolygonFit, 2> fits;
};

// Measures the plant of `robot` (pendulum off) joint by joint and fits. Throws scara::Error for options out
// of range, a plant without friction, or a fit that fails (naming the joint).
FrictionIdentification IdentifyFriction(const RobotFile& robot, const FrictionIdentificationOptions& options);
// Fits a recorded measurement (ReadFrictionMeasurements) read from `source`.
FrictionIdentification FitFrictionMeasurements(const FrictionMeasurements& data, const std::string& source,
                                               const FrictionIdentificationOptions& options);

// The friction file (YAML `friction_compensation: {joint1: {velocity, torque}, joint2: ...}`), readable by
// LoadFrictionPolygonFile and `run --friction`.
void WriteFrictionFile(std::ostream& out, const FrictionIdentification& id);
// CSV `joint,torque,velocity`: the fit's input, one row per joint and level.
void WriteFrictionMeansCsv(std::ostream& out, const FrictionIdentification& id);
// CSV `joint,velocity,torque,velocity_std,torque_std`: the polygons' breakpoints with their 1-sigma.
void WritePolygonCsv(std::ostream& out, const FrictionIdentification& id);

}  // namespace scara
