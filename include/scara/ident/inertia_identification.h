// Identification of the arm's base inertial parameters (beyond the paper; docs/identification.md).
//
// The arm alone moves in the horizontal plane, so gravity does no work and its dynamics (arm_dynamics.h) are
// linear in four base parameters, kg m^2:
//   theta_1 = I1 + m1 lc1^2 + m2 l1^2 + n1^2 Jr1   (joint 1: link 1 and its rotor move together and cannot be
//                                                   told apart)
//   theta_2 = I2 + m2 lc2^2
//   theta_3 = m2 l1 lc2
//   theta_4 = n2^2 Jr2                              (the rotor of joint 2, seen only at joint 2)
//   M(q) = [[theta_1 + theta_2 + 2 theta_3 c2,  theta_2 + theta_3 c2], [., theta_2 + theta_4]]
// Every other combination of masses, centres of mass and inertias leaves the torques unchanged. The arm is
// driven along an exciting trajectory (a Fourier series per joint, tracked by computed torque on the
// nominal model); the encoder angles and the applied torques are recorded; both are smoothed and
// differentiated by the same zero-phase Savitzky-Golay filter; and Ceres fits theta together with a Coulomb
// level and a viscous coefficient per joint to the torque equation, leaving out slow samples (the Stribeck
// and sticking region, which that friction model does not describe).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scara/hw/robot_interface.h"
#include "scara/ident/arm_session.h"
#include "scara/params/params.h"

namespace scara {

// theta of an arm (the plant's true values, or the nominal ones).
Eigen::Vector4d ArmBaseParameters(const ArmParams& arm);
// An arm with the geometry (lengths, gears, limits) of `geometry` whose mass matrix has the base parameters
// `theta`: what the controllers' model becomes once identified. Throws scara::Error when no physical arm has
// them (theta_2, theta_4 <= 0, or a mass matrix that is not positive definite).
ArmParams ArmWithBaseParameters(const ArmParams& geometry, const Eigen::Vector4d& theta);

struct ExcitationOptions {
  double duration = 30.0;        // s
  double base_frequency = 0.1;   // Hz: the Fourier series' fundamental
  int harmonics = 5;             // per joint
  Eigen::Vector2d center = Eigen::Vector2d(0.0, 1.5);      // rad
  Eigen::Vector2d amplitude = Eigen::Vector2d(1.2, 1.0);   // rad, largest excursion from the centre
  double speed_fraction = 0.4;   // largest speed as a fraction of the velocity limit
  std::uint64_t seed = 7;        // the Fourier coefficients
  double tracking_bandwidth = 10.0;  // rad/s, the computed-torque loop (kp = w^2, kd = 2 w)
};

// What the identification sees: per sample (period T) the joint angle and the applied joint torque.
struct ExcitationRecord {
  double sample_period = 0;  // s
  std::vector<double> t;             // s, robot clock of each sample
  std::vector<Eigen::Vector2d> q;    // rad, motor-side angle over the gear ratio
  std::vector<Eigen::Vector2d> tau;  // N m, joint side, as applied (after the torque limits)
  // Per sample: its torque acted over it (ArmSample::previous_command_applied of the next sample). Windows
  // holding a sample that is not are left out of the fit. Empty: every sample did.
  std::vector<bool> valid;
};

// How the angles are sensed: exactly (noise-free), through the encoders (quantised), and with added white
// Gaussian noise of `angle_noise_std` rad (seeded).
struct AngleSensing {
  bool quantized = true;
  double angle_noise_std = 0;  // rad
  std::uint64_t seed = 11;
};

// Drives the arm behind `session` (pendulum off) to the trajectory's centre, then along the trajectory from
// rest, tracked by computed torque on the nominal model; records the encoder angles and the torques written;
// brakes to rest at the end. Throws scara::Error when the trajectory leaves the joint range, and
// IdentificationStopped when the safe stop ends it.
ExcitationRecord RecordExcitation(ArmSession& session, const RobotFile& robot, const ExcitationOptions& options);
// `encoder` as `sensing` says: the exact angles `exact` (one per sample; known only on a simulated robot)
// instead of the encoders', plus seeded white noise.
ExcitationRecord WithSensing(const ExcitationRecord& encoder, const std::vector<Eigen::Vector2d>* exact,
                             const AngleSensing& sensing);
// On the simulated robot of `plant` (at rest at the trajectory's centre), sensed as `sensing` says.
ExcitationRecord RecordExcitation(const RobotFile& robot, const PlantParams& plant,
                                  const ExcitationOptions& options, const AngleSensing& sensing);

// The defaults keep the harmonic drive's position ripple out of the fit: above 0.5 rad/s it lies at 8 Hz or
// more (one period per motor turn), where the 0.2 s filter attenuates it. With 0.1 s and 0.2 rad/s the ripple
// torque and the acceleration it causes pass into the data together and bias the rotor inertia 7 % low
// (docs/identification.md).
struct InertiaFitOptions {
  int half_window = 50;     // samples each side of the Savitzky-Golay filter (cubic); 101 samples = 0.2 s
  double min_speed = 0.5;   // rad/s: samples where a joint is slower are left out
  double robust_scale = 0;  // N m, Huber loss scale; 0: plain least squares
};

struct InertiaFit {
  Eigen::Vector4d theta = Eigen::Vector4d::Zero();      // kg m^2
  Eigen::Vector4d theta_std = Eigen::Vector4d::Zero();  // kg m^2, 1 sigma (Ceres covariance, residual-scaled)
  Eigen::Vector2d coulomb = Eigen::Vector2d::Zero();    // N m
  Eigen::Vector2d viscous = Eigen::Vector2d::Zero();    // N m s/rad
  double rms_residual = 0;                              // N m
  int samples_used = 0;
  double condition_number = 0;  // of the (column-scaled) regressor
};

// Fits the record. Throws scara::Error (naming `what`) for too short a record, too few fast samples, a
// regressor that does not excite all parameters, or a solver failure.
InertiaFit FitBaseParameters(const ExcitationRecord& record, const ArmParams& geometry,
                             const InertiaFitOptions& options, const std::string& what);

// `scara-balance identify inertia` as a library call: the fit from the encoders as they are, the plant's
// true and the nominal base parameters for comparison, and optionally the fit's error against angle noise.
struct InertiaIdentification {
  std::string source;  // the robot driven: "the simulated robot of FILE" or udp://HOST:PORT
  double wall_time = 0;  // s, the excitation on the wall clock
  double duration = 0;  // s, of the exciting trajectory
  Eigen::Vector4d true_theta = Eigen::Vector4d::Zero();     // kg m^2, the plant's
  Eigen::Vector4d nominal_theta = Eigen::Vector4d::Zero();  // kg m^2, the controllers' model's
  InertiaFit fit;                                           // from the encoders as they are
  struct SweepCase {
    std::string sensing;  // "exact" (noise-free angles) or "encoder" (quantised, plus the noise)
    double noise = 0;     // rad, std of the added angle noise
    InertiaFit fit;
    double WorstRelativeError(const Eigen::Vector4d& truth) const;
  };
  std::vector<SweepCase> noise_sweep;  // empty unless asked for
};

// Drives the robot behind `arm` (`robot` gives its limits, safe stop, nominal model, and the plant whose
// true values are reported for comparison) along the exciting trajectory and fits; with `sweep_noise`, also
// once per level of `noise_levels` (rad, each in [0, 0.1)) added to the same record's encoder angles. Throws
// scara::Error as RecordExcitation and FitBaseParameters do, for a duration outside [5, 600] s or a bad
// noise level, and IdentificationStopped when the safe stop ends the excitation.
InertiaIdentification IdentifyInertia(const RobotFile& robot, RobotInterface& arm, const std::string& robot_name,
                                      const ExcitationOptions& excitation, const InertiaFitOptions& fit,
                                      bool sweep_noise, const std::vector<double>& noise_levels);
// The same on the simulated robot of `robot`, where the sweep also fits the exact (noise-free) angles.
InertiaIdentification IdentifyInertia(const RobotFile& robot, const ExcitationOptions& excitation,
                                      const InertiaFitOptions& fit, bool sweep_noise,
                                      const std::vector<double>& noise_levels);

// The identified parameter file (YAML: base_parameters {theta, theta_std}, friction, plant_true_theta).
void WriteInertiaFile(std::ostream& out, const InertiaIdentification& id);
// CSV `sensing,noise,theta1..4,std1..4,err1..4` (err: relative to the plant's true theta), one row per case.
void WriteNoiseSweepCsv(std::ostream& out, const InertiaIdentification& id);

}  // namespace scara
