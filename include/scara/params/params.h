// Parameters of the robot, the pendulum and the simulated plant, and their loading from YAML.
//
// SI units and radians throughout. Every loader rejects a missing key, an unknown key, a value of the
// wrong type, a non-finite value and a physically impossible one with a scara::Error that names the file,
// the key (dotted path) and the rule it broke. See config/scara.yaml for the annotated default file.
#pragma once

#include <array>
#include <optional>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "scara/common/enum_names.h"

namespace scara {

// One arm link. `com` is the distance from the link's joint to its centre of mass along the link.
struct LinkParams {
  double length = 0;   // m, joint to joint (link 2: elbow to pivot)
  double com = 0;      // m, joint to centre of mass
  double mass = 0;     // kg
  double inertia = 0;  // kg m^2, about the centre of mass, vertical axis
};

// The two-joint SCARA arm; joint-side quantities unless a name says otherwise.
struct ArmParams {
  std::array<LinkParams, 2> link;
  Eigen::Vector2d gear_ratio = Eigen::Vector2d::Ones();      // motor turns per joint turn
  Eigen::Vector2d rotor_inertia = Eigen::Vector2d::Zero();   // kg m^2, motor side (reflected: n^2 Jr)
  Eigen::Vector2d torque_limit = Eigen::Vector2d::Zero();    // N m, joint side
  Eigen::Vector2d velocity_limit = Eigen::Vector2d::Zero();  // rad/s
  Eigen::Vector2d joint_min = Eigen::Vector2d::Zero();       // rad
  Eigen::Vector2d joint_max = Eigen::Vector2d::Zero();       // rad

  // n_i^2 Jr_i, kg m^2: the rotor inertia seen at joint i.
  Eigen::Vector2d ReflectedRotorInertia() const {
    return gear_ratio.cwiseProduct(gear_ratio).cwiseProduct(rotor_inertia);
  }
};

// The free-standing pendulum, treated as a slender axisymmetric body (no inertia about its own axis).
struct PendulumParams {
  double mass = 0;     // kg
  double length = 0;   // m, pivot to tip
  double com = 0;      // m, pivot to centre of mass
  double inertia = 0;  // kg m^2, about the pivot, transverse axis
};

// Everything the rigid-body model needs: the arm, the pendulum and gravity.
struct ModelParams {
  ArmParams arm;
  PendulumParams pendulum;
  double gravity = 9.81;  // m/s^2, along -z of the world frame
};

// Pivot (end-effector) workspace in the world frame: an annulus around joint 1 and a box.
struct WorkspaceParams {
  double reach_min = 0;         // m
  double reach_max = 0;         // m
  double x_min = 0, x_max = 0;  // m
  double y_min = 0, y_max = 0;  // m
};

// The plant's friction law per joint (joint side), see docs/model.md "Friction":
//   steady state  F(q, v) = sign(v) [ Fc (1 + r(q)) + Fs exp(-(v/vs)^2) ] + b v,  r(q) = (A/Fc) sin(2 pi q /
//   P)
// and sticking at v = 0 while the torque needed to stay put is below the breakaway level.
struct FrictionLawParams {
  bool enabled = false;
  Eigen::Vector2d coulomb = Eigen::Vector2d::Zero();            // Fc, N m
  Eigen::Vector2d viscous = Eigen::Vector2d::Zero();            // b, N m s/rad
  Eigen::Vector2d stribeck_torque = Eigen::Vector2d::Zero();    // Fs, N m, extra breakaway torque at v = 0
  Eigen::Vector2d stribeck_velocity = Eigen::Vector2d::Ones();  // vs, rad/s
  Eigen::Vector2d ripple_amplitude = Eigen::Vector2d::Zero();   // A, N m
  Eigen::Vector2d ripple_period = Eigen::Vector2d::Ones();      // P, rad of joint angle
  double variation = 0;  // relative run-to-run spread of Fc, b, Fs (uniform in [1-variation, 1+variation])
};

// Two-mass joint elasticity (harmonic drive flexspline): motor and link coupled by a spring and damper.
struct ElasticityParams {
  bool enabled = false;
  Eigen::Vector2d stiffness = Eigen::Vector2d::Zero();  // N m/rad, joint side
  Eigen::Vector2d damping = Eigen::Vector2d::Zero();    // N m s/rad, joint side
};

struct JointEncoderParams {
  Eigen::Vector2d counts_per_rev = Eigen::Vector2d::Constant(4096);  // motor side, counts per motor turn
};

// The tilt sensor in the end effector. It measures the pendulum's projection angles in the end-effector
// frame (which turns with q1 + q2).
struct TiltSensorParams {
  enum class Type { kHall, kEncoder };
  Type type = Type::kHall;
  double quantization = 0;  // rad, Hall: step of the converter (0: none); encoder: 2 pi / counts_per_rev
  double noise_std = 0;     // rad, white Gaussian noise on each angle (Hall only)
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();  // rad, constant offset of (alpha_E, beta_E)
  int counts_per_rev = 0;                            // encoder only
};

// The simulated robot. Its arm and pendulum are its own (by default equal to the nominal ones; the
// parameter file may make them differ, see `plant.true_parameters`).
struct PlantParams {
  ModelParams model;
  FrictionLawParams friction;
  ElasticityParams elasticity;
  JointEncoderParams joint_encoder;
  TiltSensorParams tilt_sensor;
  WorkspaceParams workspace;
  double substep = 1e-4;   // s, RK4 step, at most 1e-4
  double fall_tilt = 0.5;  // rad, the pendulum counts as fallen past this |alpha| or |beta|
  std::uint64_t seed = 1;  // seeds the friction variation and the sensor noise
  // Whether the pendulum stands in the notch. Identification runs take it off (as on the real robot): then
  // the arm moves alone and the tilt stays 0. Not a file key: experiments set it.
  bool pendulum_mounted = true;

  // The exact rigid-body plant: friction, elasticity and every sensor effect switched off.
  PlantParams Ideal() const;
  // The same plant with the pendulum taken off.
  PlantParams WithoutPendulum() const {
    PlantParams p = *this;
    p.pendulum_mounted = false;
    return p;
  }
};

// State estimation from the measurements (docs/control.md "Estimation").
struct EstimationParams {
  enum class TiltRate { kFilteredDifference, kKalman };
  double joint_rate_cutoff = 0;  // Hz, first-order low-pass on the differentiated encoder angles
  TiltRate tilt_rate = TiltRate::kFilteredDifference;
  double tilt_rate_cutoff = 0;   // Hz, filtered difference: first-order low-pass on the differentiated tilt
  double process_noise = 0;      // rad/s^2, Kalman: std of the unmodelled tilt acceleration (white)
  double measurement_noise = 0;  // rad, Kalman: std of one tilt sample (noise and quantisation)
  Eigen::Vector2d tilt_offset = Eigen::Vector2d::Zero();  // rad, (alpha_E, beta_E) calibration, subtracted
};

// Weights of the per-plane LQR, states (angle, angle rate, pivot position, pivot velocity), input the pivot
// acceleration: J = sum x^T Q x + r u^2.
struct LqrParams {
  Eigen::Vector4d q = Eigen::Vector4d::Zero();  // 1/rad^2, s^2/rad^2, 1/m^2, s^2/m^2
  double r = 1;                                 // s^4/m^2
};

// A 5-segment friction polygon per joint (the paper's Fig. 5): breakpoint velocities and torques.
struct FrictionPolygonParams {
  bool enabled = false;
  std::array<std::array<double, 6>, 2> velocity{};  // rad/s, strictly increasing per joint
  std::array<std::array<double, 6>, 2> torque{};    // N m
};

// The receding-horizon NMPC on the full coupled model (ocp/README.md, docs/control.md "NMPC"), three things
// kept apart (as Drake's MathematicalProgram and SolverOptions, OCS2's OptimalControlProblem and
// mpc::Settings): the problem (OcpParams, what OptimalControlProblem is built from), how it is solved
// (NmpcSolverOptions, NmpcSolver's) and when the controller solves and how it follows the plans between
// solves (MpcSchedule, MpcController's). The robot file keeps them in one block, control.mpc.
//
// The problem. Stage cost per second of horizon, integrated over each shooting interval (rectangle rule):
//   l = w_tilt |theta|^2 + w_tilt_rate |dtheta|^2 + w_pivot |p - x0|^2 + w_pivot_velocity |dp|^2
//     + w_joint_rate |dq|^2 + w_torque |tau|^2
// plus a terminal cost from the Riccati solution of the linearised coupled model at the set point.
struct OcpParams {
  int horizon = 25;        // shooting intervals N
  double interval = 0.03;  // s, length of intervals 1..N-1
  // s, length of interval 0, the one whose torque the controller applies next; 0: `interval`. The horizon is
  // first_interval + (N - 1) interval seconds.
  double first_interval = 0;
  // s, the length interval 0 has: first_interval, or interval when that is 0.
  double first_interval_s() const { return first_interval > 0 ? first_interval : interval; }
  int rk4_steps = 1;       // RK4 steps per interval
  // Defaults as in config/scara.yaml (the loader requires every key; these serve code that builds params).
  double w_tilt = 2000;           // 1/(rad^2 s)
  double w_tilt_rate = 100;       // 1/((rad/s)^2 s)
  double w_pivot = 1000;          // 1/(m^2 s)
  double w_pivot_velocity = 100;  // 1/((m/s)^2 s)
  double w_joint_rate = 0.1;      // 1/((rad/s)^2 s)
  double w_torque = 0.1;          // 1/((N m)^2 s)
  double tilt_bound = 0.4;       // rad, |alpha|, |beta| at every node; 0: none
  double workspace_penalty = 0;  // per m of workspace violation (exact L1 penalty on slacks); 0: hard
  double workspace_penalty_width = 0;  // m, > 0: the penalty smoothed over this width, in the cost (no slacks)
};

// How Ipopt solves it.
struct NmpcSolverOptions {
  enum class Hessian { kGaussNewton, kExact, kLimitedMemory };
  // The factorisation of Ipopt's KKT systems: MUMPS (Ipopt's own), or SuiteSparse's CAMD + LDL behind Ipopt's
  // MA27 interface (ocp/src/kkt_ldlt.h).
  enum class LinearSolver { kMumps, kLdl };
  Hessian hessian = Hessian::kGaussNewton;
  LinearSolver linear_solver = LinearSolver::kLdl;
  bool warm_start = true;        // from the previous solution shifted in time (false: every solve cold)
  // The shifted warm start moved to the solve's own x_0 by the shifted plan's sensitivity to its initial
  // state (its time-varying LQR with every constraint's curvature, plan_feedback.h), rolled out through the
  // model: the first Newton step's work done by a Riccati pass (in PrepareNext's time when prepared).
  bool warm_start_feedback = true;
  // Advanced step (Zavala and Biegler's asNMPC): PrepareNext solves the next problem for the state the
  // shifted plan predicts, in the time between solves, so that the solve itself starts from that optimum
  // moved to its measured x_0 by its gains.
  bool advanced_step = false;
  double max_solve_time = 0.5;   // s, wall clock per solve; a later solve is not applied (the LQR's is)
  int max_iterations = 100;      // Ipopt iterations per solve
  double tolerance = 1e-4;       // Ipopt tol and constr_viol_tol (acceptable_tol: x 10)
};

// When the controller solves, and how it follows a plan between solves.
struct MpcSchedule {
  enum class Mode { kSynchronous, kPipelined, kAsynchronous, kThreaded };
  // The local feedback while a plan is followed (every mode: a sample whose own solve is not usable;
  // pipelined, asynchronous and threaded: also between solves; docs/control.md
  // "Following a plan"): the plan's own time-varying LQR (plan_feedback.h; saturated torques get none), the
  // same with every active constraint's curvature (the solution's sensitivity), the equilibrium LQR of the
  // set point at the sample period, or none (the plan's torque alone).
  enum class LocalFeedback { kPlan, kPlanConstrained, kEquilibrium, kNone };
  // The answer to a sample whose solve stopped at its deadline after at least one iteration from a warm start
  // (NmpcSolution::kept), law kIterate: synchronous, the first torque of the point it stopped at; pipelined,
  // the plan of that point with its gains (a warm-started interior-point iterate is close to the solution,
  // and is for this sample's state). Or, kPlan, the last plan, as for any other unusable solve.
  enum class StoppedSolve { kIterate, kPlan };
  Mode mode = Mode::kSynchronous;
  double solver_period = 0.01;   // s, asynchronous mode: a solve starts this often and its plan is used from
                                 // one solver period later (the time the solver thread is given); threaded
                                 // mode: solves start at most this often (controller time)
  LocalFeedback local_feedback = LocalFeedback::kPlan;
  bool delay_compensation = true;  // asynchronous and threaded modes: solve from the state predicted for when
                                   // the plan takes over
  // Synchronous and pipelined modes: after each sample's command, while time is left before the next,
  // prepare the next solve (NmpcSolver::PrepareNext: its shifted start with the gains that move it to the
  // solve's x_0, or without warm_start_feedback every interval Jacobian but the first; with advanced_step
  // that start solved first for the state it predicts).
  bool prepare_next_solve = true;
  StoppedSolve stopped_solve = StoppedSolve::kIterate;
  double max_plan_age = 0.05;    // s, a plan older than this is not followed (the LQR's command is); threaded:
                                 // also the solve deadline when shorter than max_solve_time
};

// The robot file's control.mpc block: the three parts.
struct MpcParams {
  using Hessian = NmpcSolverOptions::Hessian;
  using LinearSolver = NmpcSolverOptions::LinearSolver;
  using Mode = MpcSchedule::Mode;
  using LocalFeedback = MpcSchedule::LocalFeedback;
  using StoppedSolve = MpcSchedule::StoppedSolve;
  OcpParams problem;
  NmpcSolverOptions solver;
  MpcSchedule schedule;
};

// The robot file's words for the NMPC's choices (control.mpc.*), also the command line's and the summaries'.
template <>
struct EnumNames<MpcParams::Hessian> {
  static constexpr std::array<std::pair<MpcParams::Hessian, const char*>, 3> kNames{
      {{MpcParams::Hessian::kGaussNewton, "gauss_newton"},
       {MpcParams::Hessian::kExact, "exact"},
       {MpcParams::Hessian::kLimitedMemory, "lbfgs"}}};
};
template <>
struct EnumNames<MpcParams::Mode> {
  static constexpr std::array<std::pair<MpcParams::Mode, const char*>, 4> kNames{
      {{MpcParams::Mode::kSynchronous, "synchronous"},
       {MpcParams::Mode::kPipelined, "pipelined"},
       {MpcParams::Mode::kAsynchronous, "asynchronous"},
       {MpcParams::Mode::kThreaded, "threaded"}}};
};
template <>
struct EnumNames<MpcParams::StoppedSolve> {
  static constexpr std::array<std::pair<MpcParams::StoppedSolve, const char*>, 2> kNames{
      {{MpcParams::StoppedSolve::kIterate, "iterate"}, {MpcParams::StoppedSolve::kPlan, "plan"}}};
};
template <>
struct EnumNames<MpcParams::LinearSolver> {
  static constexpr std::array<std::pair<MpcParams::LinearSolver, const char*>, 2> kNames{
      {{MpcParams::LinearSolver::kMumps, "mumps"}, {MpcParams::LinearSolver::kLdl, "ldl"}}};
};
template <>
struct EnumNames<MpcParams::LocalFeedback> {
  static constexpr std::array<std::pair<MpcParams::LocalFeedback, const char*>, 4> kNames{
      {{MpcParams::LocalFeedback::kPlan, "plan"},
       {MpcParams::LocalFeedback::kPlanConstrained, "plan_constrained"},
       {MpcParams::LocalFeedback::kEquilibrium, "equilibrium"},
       {MpcParams::LocalFeedback::kNone, "none"}}};
};

// The supervisor's safe stop (control.safe_stop), armed whenever the loop runs on a robot (run --robot):
// when a trigger fires, the supervisor brakes the joints to rest (tau = -D dq within the torque limits, a
// stop category 1), then asks the drives off and ends the run. A trigger set to "off" in the file is nullopt.
struct SafeStopParams {
  std::optional<double> max_tilt = 0.35;            // rad, max(|alpha|, |beta|) of the estimate: fallen
  std::optional<double> workspace_margin = 0.03;    // m, the estimated pivot this far outside the workspace
  std::optional<double> joint_limit_margin = 0.05;  // rad, an encoder angle this close to its joint limit
  std::optional<double> max_joint_step = 0.05;      // rad, an encoder angle's change in one sample: sensor fault
  std::optional<double> max_tilt_step = 0.05;       // rad, a Hall reading's change in one sample: sensor fault
  Eigen::Vector2d braking_damping = Eigen::Vector2d(20.0, 8.0);  // N m s/rad, D of the braking torque
  double rest_velocity = 0.02;                      // rad/s: both joints slower: at rest, drives off
  double max_braking_time = 1.0;                    // s: drives off after this even when not at rest
};

// The real-time runner on a robot (control.realtime; docs/realtime.md).
struct RealTimeParams {
  int priority = 80;            // SCHED_FIFO priority of the loop thread (1..99), when permitted
  int loop_cpu = 1;             // CPU the loop runs on; -1: any
  int solver_cpu = 0;           // CPU of the threaded NMPC's solver thread; -1: any
  int watchdog_samples = 10;    // no valid state from the robot for this many samples: stop, end the run
  double command_timeout = 0.02;  // s, each command's timeout_us: the robot stops when the next comes later
  double mpc_max_solve_time = 0.001;   // s, wall clock, the synchronous NMPC's deadline per solve on a robot
  // s, the pipelined NMPC: its solve for the next sample ends this long before that sample's state is due
  // (the loop's own work; the solve does not start an iteration that would not fit its deadline)
  double mpc_prepare_margin = 0.0001;
};

struct ControlParams {
  double sample_period = 0.002;  // s
  int computation_delay = 0;     // samples (0 or 1) between a measurement and the torque computed from it
  EstimationParams estimation;
  LqrParams lqr;
  FrictionPolygonParams friction_compensation;  // the controllers' friction model F~
  double friction_lookahead = 0;                // s: F~ is evaluated at dq + ddq_desired * friction_lookahead
  MpcParams mpc;
  SafeStopParams safe_stop;
  RealTimeParams realtime;
};

// A whole robot file: the nominal model the controllers use, the workspace, the controllers' settings and
// the plant.
struct RobotFile {
  std::string path;  // the file it was read from
  ModelParams model;
  WorkspaceParams workspace;
  ControlParams control;
  PlantParams plant;
};

// Loads and validates a robot file. Throws scara::Error naming file, key and rule on any problem.
RobotFile LoadRobotFile(const std::string& path);
// A friction file as `scara-balance identify friction` writes it: the key `friction_compensation` with a
// polygon per joint (the format of control.friction_compensation). Throws scara::Error naming file and key.
FrictionPolygonParams LoadFrictionPolygonFile(const std::string& path);
// The same from YAML text; `name` stands for the file in error messages.
RobotFile ParseRobotFile(const std::string& yaml_text, const std::string& name);

// Physical validity checks, shared by the loader and by code that builds parameters by hand.
// Each throws scara::Error whose message starts with `where` (e.g. "config/scara.yaml: robot").
void Validate(const ModelParams& p, const std::string& where);
void Validate(const PlantParams& p, const std::string& where);
void Validate(const ControlParams& p, const std::string& where);
void Validate(const EstimationParams& p, double sample_period, const std::string& where);

}  // namespace scara
