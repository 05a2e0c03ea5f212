// The accuracy of the dynamic compensation (paper Fig. 7): with the pendulum taken off, the arm
// follows a demanded joint acceleration ddq_s through eq. 13, tau = M~ ddq_s + V~ + F~, on a robot behind the
// RobotInterface (an ArmSession: moved to the start, never reset); how closely the joints' real acceleration
// ddq — from the encoders, by a zero-phase Savitzky-Golay filter after the run — follows ddq_s (smoothed by
// the same window) shows how good the model and the friction compensation F~ are.
//
// ddq_s comes from a smooth multi-sine reference through a slow computed-torque loop,
// ddq_s = ddq_ref + kd (dq_ref - dq) + kp (q_ref - q), gains well below the reference's own content, so that
// the arm stays on its path and inside its range however wrong F~ is; the loop is the paper's (the LQR
// provides ddq_s there). The joint rates come from the encoders (ArmSession's filtered difference), and
// F~ is evaluated at dq + ddq_s * control.friction_lookahead as in every controller.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scara/hw/robot_interface.h"
#include "scara/ident/arm_session.h"
#include "scara/model/friction_model.h"
#include "scara/params/params.h"

namespace scara {

struct CompensationExperimentOptions {
  Eigen::Vector2d center = Eigen::Vector2d(0.0, 1.5);       // rad, the reference's mean pose
  // Per joint q_ref = center - a cos(2 pi f t); the defaults ask for peak accelerations of 12 and 27 rad/s^2,
  // the level of a balancing recovery, inside the torque limits (docs/identification.md sweeps them).
  Eigen::Vector2d amplitude = Eigen::Vector2d(0.3, 0.4);    // rad
  Eigen::Vector2d frequency = Eigen::Vector2d(1.0, 1.3);    // Hz (different, so both couplings appear)
  double duration = 10.0;                                   // s
  double tracking_bandwidth = 3.0;  // rad/s: kp = w^2, kd = 2 w (critically damped around the reference)
  double settle_time = 1.0;         // s left out at the start
  int acceleration_half_window = 10;  // samples each side of the Savitzky-Golay window for ddq (cubic)
};

struct CompensationResult {
  std::string friction;                       // the compensation's friction model
  Eigen::Vector2d mean_relative_deviation;    // mean |ddq - ddq_s| / mean |ddq_s| per joint, after settling
  Eigen::Vector2d rms_deviation;              // rad/s^2, rms of ddq - ddq_s
  Eigen::Vector2d max_tracking_error;         // rad, |q - q_ref|
  long samples_used = 0;       // after settling, windows without a late or lost command
  long samples_left_out = 0;   // after settling, windows over a sample whose command was late or lost
  // Per sample (period control.sample_period): time since the start, demanded and real joint acceleration
  // (rad/s^2; the real one 0 within half a window of either end).
  std::vector<double> t;
  std::vector<Eigen::Vector2d> ddq_desired, ddq;
};

// Runs the experiment on the robot behind `session` with the nominal model of `robot` and the friction
// compensation `friction`. Throws scara::Error for a reference that leaves the joint range or needs more than
// the velocity limit, for non-positive durations or gains, and IdentificationStopped when the safe stop ends
// it.
CompensationResult RunCompensationExperiment(ArmSession& session, const RobotFile& robot,
                                             const FrictionModel& friction,
                                             const CompensationExperimentOptions& options);
// The same on the simulated robot of `plant` (at rest at the reference's start).
CompensationResult RunCompensationExperiment(const RobotFile& robot, const PlantParams& plant,
                                             const FrictionModel& friction,
                                             const CompensationExperimentOptions& options);

// `scara-balance experiment compensation`: the experiment on one robot, one case after another, without
// friction compensation ("none"), with the polygon robot.control.friction_compensation ("polygon"), and, when
// `true_law` is given (a simulated robot's drawn law), with it ("true_law"). Throws scara::Error when the
// robot file has no polygon, for a duration outside (2, 600] s, and as RunCompensationExperiment.
struct CompensationComparison {
  std::string params;         // the robot file
  std::string robot;          // what was driven: "the simulated robot of FILE" or udp://HOST:PORT
  std::string friction_file;  // the polygon's file ("" when it is the robot file's)
  CompensationExperimentOptions options;
  std::vector<std::string> names;         // "none", "polygon" (, "true_law")
  std::vector<CompensationResult> cases;  // in the order of `names`
};
CompensationComparison CompareFrictionCompensations(const RobotFile& robot, RobotInterface& arm,
                                                    const std::string& robot_name, const std::string& friction_file,
                                                    const CompensationExperimentOptions& options,
                                                    const FrictionModel* true_law);
// On the simulated robot of `robot`, with its drawn law as the third case.
CompensationComparison CompareFrictionCompensations(const RobotFile& robot, const std::string& friction_file,
                                                    const CompensationExperimentOptions& options);
// CSV `t,ddq_s1_<name>,ddq_s2_<name>,ddq1_<name>,ddq2_<name>,...` for every case, one row per sample.
void WriteCompensationCsv(std::ostream& out, const CompensationComparison& c);

}  // namespace scara
