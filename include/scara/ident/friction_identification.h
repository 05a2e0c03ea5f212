// `scara-balance identify friction` as a library call: measure a robot's friction (constant-torque runs,
// and for the anchored polygon the breakaway ramps) through its RobotInterface — the simulated robot of a
// robot file, the robot stand-in over the link, or the real robot —, or take a recorded measurement file,
// and fit the 5-segment polygon per joint (docs/identification.md). The result carries everything the
// command writes: the friction file the controllers read, the measurement, the per-level means, the polygon
// tables, and the campaign's account (where it ran, how long it took, and why it stopped if it did).
#pragma once

#include <array>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "scara/common/enum_names.h"
#include "scara/hw/robot_interface.h"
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
  int repeats = 3;  // runs per torque level and direction (and per breakaway start angle), in [1, 100]
  int levels = 14;  // constant torque levels per joint (DefaultFrictionMeasurementPlan's range), in [2, 100]
  int breakaway_positions = 9;  // breakaway start angles per joint, direction and repeat, in [1, 100]
  double breakaway_ramp = 0.5;  // N m/s, in (0, 10]
  ArmSessionParams session;     // the position controller between runs, and the interrupt
  ProgressCallback progress;    // one call as each run begins (may be empty)
};

// The measurement plans those options give for `robot` (DefaultFrictionMeasurementPlan, then the options).
std::array<FrictionMeasurementPlan, 2> FrictionPlans(const RobotFile& robot,
                                                     const FrictionIdentificationOptions& options);

// How a measurement campaign went.
struct FrictionCampaign {
  std::string robot;               // what was measured: "simulated (FILE)" or udp://HOST:PORT
  int runs_planned = 0, runs_done = 0;
  double expected_duration = 0;    // s, estimated before the start (PlanCampaign)
  double duration = 0;             // s of robot time from the first sample to the last
  double wall_time = 0;            // s on the wall clock
  struct Stop {
    StopReason reason = StopReason::kNone;
    double time = 0;               // s, robot clock
    std::string run;               // the run under way
    std::string message;
  };
  std::optional<Stop> stop;        // set when the safe stop (or the link) ended the campaign early
};

struct FrictionIdentification {
  std::string source;  // the robot file whose plant was measured, or the measurement file fitted
  std::string origin;  // where the data came from, in words (the friction file's header)
  PolygonKind polygon = PolygonKind::kAnchored;
  std::optional<FrictionCampaign> campaign;  // measured here (absent when a file was fitted)
  FrictionMeasurements data;
  std::array<std::vector<FrictionSample>, 2> means;  // per joint and torque level (MeanSamples)
  std::array<BreakawayTorque, 2> breakaway;          // anchored only
  std::array<PolygonFit, 2> fits;   // empty when the campaign stopped early
  bool fitted() const { return !campaign || !campaign->stop; }
};

// Measures the robot behind `arm` (pendulum off; `robot` gives its limits, safe stop and nominal friction
// for the levels; `robot_name` names it in the result) joint by joint and fits. A campaign stopped by the
// safe stop or a lost link returns with campaign->stop set, the runs measured so far, and no fit. Throws
// scara::Error for options out of range, a nominal robot without friction, or a fit that fails (naming the
// joint).
FrictionIdentification IdentifyFriction(const RobotFile& robot, RobotInterface& arm, const std::string& robot_name,
                                        const FrictionIdentificationOptions& options);
// The same on the simulated robot of `robot` (its plant without the pendulum, at rest at the plans' start
// pose, at control.sample_period).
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
