// The paper's friction measurement (Fig. 4), run as on the robot: the pendulum taken off, one joint driven
// with constant torques in both directions while the other is held still by the session's position
// controller, several repeats, the steady velocity measured from the encoder once the transient has died
// away, and every run braked before the joint limit. Everything goes through an ArmSession (a RobotInterface:
// the simulated robot, the robot stand-in over the link, or the real robot); nothing is reset: the arm is
// driven to each run's start and waits there at rest. The robot's friction is the truth; the measurement
// sees it through the encoders only.
#pragma once

#include <array>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "scara/ident/arm_session.h"
#include "scara/ident/polygon_fit.h"
#include "scara/params/params.h"

namespace scara {

struct FrictionMeasurementPlan {
  std::vector<double> torque_levels;  // N m, magnitudes; each is applied in both directions
  int repeats = 3;                    // runs per level and direction (and per breakaway start angle)
  double kick_duration = 0.1;  // s, a breakaway pulse before each constant torque, so that levels below
  double kick_torque_factor =
      2.5;                     //    the breakaway torque start moving too; the pulse is this times the level
  double settle_time = 2.5;    // s, the transient left out
  double average_time = 1.0;   // s, the window the steady velocity is measured over
  double limit_margin = 0.15;  // rad, a run starts and brakes this far from the joint limits
  Eigen::Vector2d start_q = Eigen::Vector2d(0.0, 1.5);  // rad, the pose the other joint is held at
  // The breakaway measurement: from rest, a slow torque ramp until the joint moves.
  double breakaway_ramp = 0.5;  // N m/s; the joint needs time to show motion, which biases faster ramps high
  int breakaway_positions = 9;  // start angles per direction and repeat, spread over the joint range
  double breakaway_first_motion = 1e-5;  // rad, below one encoder count at the joint: any count is motion
  double breakaway_confirm = 2e-3;       // rad: motion this large ends the ramp (a real breakaway)
  // A guess of the joint's friction, for the duration estimate only (how far each run goes, how long a ramp
  // takes): N m, N m s/rad, N m. Zero viscous: every steady run counted to the far end; zero breakaway: every
  // ramp counted up to the torque limit.
  double expected_coulomb = 0, expected_viscous = 0, expected_breakaway = 0;
};

// Checks a plan against the arm (levels > 0 and within the torque limit, the start angles inside the joint
// range, positive times); throws scara::Error naming the joint and the rule.
void ValidatePlan(const FrictionMeasurementPlan& plan, const ArmParams& arm, int joint);

// The default plan: 14 levels from just above the Coulomb level to what gives about 1 rad/s.
FrictionMeasurementPlan DefaultFrictionMeasurementPlan(const RobotFile& robot, int joint);

struct FrictionPoint {
  int joint = 0;  // 0 or 1
  int repeat = 0;
  double position = 0;  // rad, the start angle
  double torque = 0;    // N m, the constant torque
  double velocity = 0;  // rad/s, the steady velocity
  bool steady = false;  // the run reached the averaging window without hitting the limit and moved
};

// One breakaway run: from rest at `position`, the torque ramps in `direction` until the joint moves.
struct BreakawayPoint {
  int joint = 0;
  int repeat = 0;
  double position = 0;  // rad, the start angle
  double torque = 0;    // N m, signed: the ramp's torque at the last sample before the joint left rest
  bool moved = false;   // the joint broke away before the torque limit
};

// One line per run of a campaign, reported as the run begins.
struct RunProgress {
  std::string run;      // what is run, e.g. "joint 1 steady +2.36 N m, repeat 2/3"
  int index = 0;        // 0-based, over the whole campaign
  int total = 0;        // runs in the campaign
  double elapsed = 0;   // s of robot time since the campaign began
  double remaining = 0; // s, the campaign's estimated time left
};
using ProgressCallback = std::function<void(const RunProgress&)>;

// The campaign's runs in order, with the time each is expected to take: the same list that Measure* work
// through, so that the estimate printed before a campaign is the one its progress lines count down.
struct CampaignRun {
  enum class Kind { kSteady, kBreakaway } kind = Kind::kSteady;
  int joint = 0;
  int repeat = 0;
  double direction = 1;  // +1 / -1
  double level = 0;      // N m, steady runs
  double position = 0;   // rad, the start angle of the moving joint
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  // rad, the start pose
  double expected_duration = 0;  // s: the move to the start, the run, the brake
  std::string Describe(int repeats) const;
};
// `with_breakaway`: the breakaway ramps follow each joint's constant-torque runs. `from` is the pose the
// arm is in when the campaign starts.
std::vector<CampaignRun> PlanCampaign(const std::array<FrictionMeasurementPlan, 2>& plans, bool with_breakaway,
                                      const ArmSession& session, const Eigen::Vector2d& from);
double ExpectedDuration(const std::vector<CampaignRun>& runs);  // s


// A steady run: from rest at run.start, a breakaway kick and then run.level in run.direction, braked before
// the far joint limit; the steady velocity over the averaging window.
FrictionPoint MeasureSteady(ArmSession& session, const FrictionMeasurementPlan& plan, const CampaignRun& run);
// A breakaway run: from rest at run.start, a slow torque ramp in run.direction until the joint moves.
// Constant torques cannot hold speeds on the falling (Stribeck) branch of the friction curve near rest; the
// breakaway torque is what the polygon's middle segment rises to (docs/identification.md).
BreakawayPoint MeasureBreakaway(ArmSession& session, const FrictionMeasurementPlan& plan, const CampaignRun& run);
// Per direction the mean breakaway torque (and its standard error) over the runs that moved.
BreakawayTorque MeanBreakaway(const std::vector<BreakawayPoint>& points, int joint);

// The steady points of `points` for one joint, as fit input.
std::vector<FrictionSample> SteadySamples(const std::vector<FrictionPoint>& points, int joint);
// As the paper does: per torque level the mean velocity over the repeats that reached a steady state.
std::vector<FrictionSample> MeanSamples(const std::vector<FrictionPoint>& points, int joint);

// Every run of a friction measurement, as written to and read from a file: the input of the fit, whether
// it came from the plant or from the robot.
struct FrictionMeasurements {
  std::string robot;  // what was measured ("the simulated robot of FILE", udp://HOST:PORT); "" if not known
  std::string plan;   // what was run, in words (DescribePlans); "" if not known
  std::vector<FrictionPoint> steady;
  std::vector<BreakawayPoint> breakaway;
};

// The plans in words, for the measurement file: repeats, levels, settle and averaging times, breakaway.
std::string DescribePlans(const std::array<FrictionMeasurementPlan, 2>& plans, bool with_breakaway);

// Works through `runs` on `session`, appending each finished run to `out` (so that a stop, which throws
// IdentificationStopped, keeps the runs before it) and reporting each start to `progress` (may be empty).
void RunCampaign(ArmSession& session, const std::array<FrictionMeasurementPlan, 2>& plans,
                 const std::vector<CampaignRun>& runs, FrictionMeasurements* out,
                 const ProgressCallback& progress);

// CSV with the header `kind,joint,repeat,position,torque,velocity,valid`: kind `steady` (a constant-torque
// run; valid = it reached a steady speed) or `breakaway` (a torque ramp from rest; velocity 0, valid = it
// moved); joint 1 or 2; position the start angle (rad); torque N m; velocity rad/s. Before the header, the
// provenance as comments: `# robot: ...` and `# plan: ...` (read back into robot and plan).
void WriteFrictionMeasurements(std::ostream& out, const FrictionMeasurements& m);
// Throws scara::Error naming the file, the line and the rule for a file that is not such a measurement.
FrictionMeasurements ReadFrictionMeasurements(const std::string& path);

}  // namespace scara
