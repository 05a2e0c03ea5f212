#include "scara/ident/compensation_experiment.h"

#include <cmath>
#include <memory>
#include <numbers>

#include "scara/common/error.h"
#include "scara/control/dynamic_compensation.h"
#include "scara/estimation/savitzky_golay.h"
#include "scara/hw/simulated_robot.h"
#include "scara/plant/plant.h"

namespace scara {

namespace {

// q_ref = c - a cos(w t) per joint, with its derivatives: it starts at rest at c - a.
void Reference(const CompensationExperimentOptions& o, double t, Eigen::Vector2d* q, Eigen::Vector2d* dq,
               Eigen::Vector2d* ddq) {
  for (int j = 0; j < 2; ++j) {
    const double w = 2 * std::numbers::pi * o.frequency[j];
    (*q)[j] = o.center[j] - o.amplitude[j] * std::cos(w * t);
    (*dq)[j] = o.amplitude[j] * w * std::sin(w * t);
    (*ddq)[j] = o.amplitude[j] * w * w * std::cos(w * t);
  }
}

void CheckOptions(const RobotFile& robot, const CompensationExperimentOptions& o) {
  const ArmParams& arm = robot.model.arm;
  SCARA_THROW_UNLESS(o.duration > o.settle_time && o.settle_time >= 0,
                     "compensation experiment: duration (" << o.duration << " s) must exceed settle_time ("
                                                           << o.settle_time << " s) >= 0");
  SCARA_THROW_UNLESS(o.acceleration_half_window >= 2 && 2 * o.acceleration_half_window * robot.control.sample_period <
                                                            o.duration - o.settle_time,
                     "compensation experiment: acceleration_half_window must be >= 2 samples and its window "
                     "shorter than the measured time, got " << o.acceleration_half_window);
  SCARA_THROW_UNLESS(o.tracking_bandwidth > 0, "compensation experiment: tracking_bandwidth must be > 0 rad/s, got "
                                                   << o.tracking_bandwidth);
  for (int j = 0; j < 2; ++j) {
    const double w = 2 * std::numbers::pi * o.frequency[j];
    SCARA_THROW_UNLESS(o.frequency[j] > 0 && o.amplitude[j] > 0,
                       "compensation experiment: joint " << j + 1 << " needs a positive amplitude and frequency");
    SCARA_THROW_UNLESS(o.center[j] - o.amplitude[j] > arm.joint_min[j] &&
                           o.center[j] + o.amplitude[j] < arm.joint_max[j],
                       "compensation experiment: joint " << j + 1 << " reference [" << o.center[j] - o.amplitude[j]
                                                         << ", " << o.center[j] + o.amplitude[j]
                                                         << "] rad leaves the joint range");
    SCARA_THROW_UNLESS(o.amplitude[j] * w < arm.velocity_limit[j],
                       "compensation experiment: joint " << j + 1 << " reference needs " << o.amplitude[j] * w
                                                         << " rad/s, above the velocity limit");
  }
}

}  // namespace

CompensationResult RunCompensationExperiment(ArmSession& session, const RobotFile& robot,
                                             const FrictionModel& friction, const CompensationExperimentOptions& o) {
  CheckOptions(robot, o);
  const ArmParams& arm = robot.model.arm;
  const double T = session.sample_period();
  const ArmTrackingController tracking(robot.model, friction, robot.control.friction_lookahead,
                                       o.tracking_bandwidth);
  Eigen::Vector2d q0, dq0, ddq0;
  Reference(o, 0.0, &q0, &dq0, &ddq0);
  session.SetRun("the compensation experiment's move to its start (" + friction.Name() + ")");
  session.MoveTo(q0);
  session.SetRun("the compensation experiment (" + friction.Name() + ")");
  CompensationResult r;
  r.friction = friction.Name();
  const long n = std::lround(o.duration / T);
  std::vector<Eigen::Vector2d> q, q_ref;
  std::vector<bool> valid;  // per sample: its torque acted over it (ArmSample::previous_command_applied)
  q.reserve(n);
  q_ref.reserve(n);
  const double t0 = session.last().t + T;
  for (long k = 0; k < n; ++k) {
    const ArmSample& s = session.Read();
    const double t = s.t - t0;
    Eigen::Vector2d qr, dqr, ddqr;
    Reference(o, t, &qr, &dqr, &ddqr);
    const ArmTrackingController::Output c = tracking.Compute(s.q, s.dq, qr, dqr, ddqr);
    session.Write(c.tau.cwiseMax(-arm.torque_limit).cwiseMin(arm.torque_limit));
    if (k > 0) valid.push_back(s.previous_command_applied);
    r.t.push_back(t);
    r.ddq_desired.push_back(c.ddq_desired);
    q.push_back(s.q);
    q_ref.push_back(qr);
  }
  valid.push_back(false);  // the last torque's fate is not read here: left out
  session.Brake();
  // The real acceleration from the encoders (zero-phase Savitzky-Golay second derivative), compared with the
  // demand through the same filter: ddq_s summed twice (its second difference is ddq_s exactly; the unknown
  // offset and slope are a line, which the cubic filter's second derivative maps to 0), then the same window.
  const int w = o.acceleration_half_window;
  r.ddq = SavitzkyGolayFilter(q, w, T, 2);
  std::vector<Eigen::Vector2d> q_s(r.ddq_desired.size());
  Eigen::Vector2d v = Eigen::Vector2d::Zero(), p = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < q_s.size(); ++k) {
    q_s[k] = p;
    v += r.ddq_desired[k] * T;
    p += v * T;
  }
  const std::vector<Eigen::Vector2d> ddq_s = SavitzkyGolayFilter(q_s, w, T, 2);
  Eigen::Vector2d abs_dev = Eigen::Vector2d::Zero(), abs_des = Eigen::Vector2d::Zero(),
                  sq_dev = Eigen::Vector2d::Zero();
  r.max_tracking_error.setZero();
  long counted = 0;
  const std::vector<bool> clear = WindowsOfValidSamples(valid, valid.size(), w);
  for (long k = w; k < n - w; ++k) {
    if (r.t[k] < o.settle_time) continue;
    if (!clear[k]) {  // a window over a sample whose torque did not act over it
      ++r.samples_left_out;
      continue;
    }
    const Eigen::Vector2d dev = r.ddq[k] - ddq_s[k];
    abs_dev += dev.cwiseAbs();
    sq_dev += dev.cwiseProduct(dev);
    abs_des += ddq_s[k].cwiseAbs();
    ++counted;
    r.max_tracking_error = r.max_tracking_error.cwiseMax((q[k] - q_ref[k]).cwiseAbs());
  }
  SCARA_THROW_UNLESS(counted > 0, "compensation experiment: no sample window without a late or lost command");
  r.samples_used = counted;
  r.mean_relative_deviation = abs_dev.cwiseQuotient(abs_des);
  r.rms_deviation = (sq_dev / counted).cwiseSqrt();
  return r;
}

namespace {
// The simulated robot of `plant_params` (pendulum off), at rest at the reference's start.
struct SimulatedArm {
  SimulatedArm(const RobotFile& robot, const PlantParams& plant_params, const CompensationExperimentOptions& o)
      : plant(plant_params.WithoutPendulum()), robot_if((Start(o), plant), robot.control.sample_period, 0) {}
  void Start(const CompensationExperimentOptions& o) {
    Eigen::Vector2d q0, dq0, ddq0;
    Reference(o, 0.0, &q0, &dq0, &ddq0);
    State<double> x0 = State<double>::Zero();
    x0.head<2>() = q0;
    plant.Reset(x0);
  }
  Plant plant;
  SimulatedRobot robot_if;
};
}  // namespace

CompensationResult RunCompensationExperiment(const RobotFile& robot, const PlantParams& plant_params,
                                             const FrictionModel& friction, const CompensationExperimentOptions& o) {
  CheckOptions(robot, o);
  SimulatedArm sim(robot, plant_params, o);
  ArmSession session(sim.robot_if, robot, ArmSessionParams{});
  CompensationResult r = RunCompensationExperiment(session, robot, friction, o);
  session.TorqueOff();
  return r;
}

CompensationComparison CompareFrictionCompensations(const RobotFile& robot, RobotInterface& arm,
                                                    const std::string& robot_name, const std::string& friction_file,
                                                    const CompensationExperimentOptions& options,
                                                    const FrictionModel* true_law) {
  SCARA_THROW_UNLESS(robot.control.friction_compensation.enabled,
                     (friction_file.empty() ? robot.path + ": key 'control.friction_compensation'" : friction_file)
                         << " is 'none': the polygon case needs a polygon");
  SCARA_THROW_UNLESS(std::isfinite(options.duration) && options.duration > 2 && options.duration <= 600,
                     "compensation experiment: the duration (--duration) must lie in (2, 600] s, got "
                         << options.duration);
  CheckOptions(robot, options);
  CompensationComparison c;
  c.params = robot.path;
  c.robot = robot_name;
  c.friction_file = friction_file;
  c.options = options;
  const NoFriction none;
  const std::shared_ptr<const FrictionModel> polygon =
      MakeFrictionCompensationModel(robot.control.friction_compensation);
  std::vector<std::pair<std::string, const FrictionModel*>> cases = {{"none", &none}, {"polygon", polygon.get()}};
  if (true_law) cases.emplace_back("true_law", true_law);
  ArmSession session(arm, robot, ArmSessionParams{});
  for (const auto& [name, model] : cases) {
    c.names.push_back(name);
    c.cases.push_back(RunCompensationExperiment(session, robot, *model, options));
  }
  session.TorqueOff();
  return c;
}

CompensationComparison CompareFrictionCompensations(const RobotFile& robot, const std::string& friction_file,
                                                    const CompensationExperimentOptions& options) {
  CheckOptions(robot, options);
  SimulatedArm sim(robot, robot.plant, options);
  const SteadyStateFriction truth = sim.plant.friction_law();  // the law this plant drew
  return CompareFrictionCompensations(robot, sim.robot_if, "the simulated robot of " + robot.path, friction_file,
                                      options, &truth);
}

void WriteCompensationCsv(std::ostream& out, const CompensationComparison& c) {
  out << "t";
  for (const std::string& n : c.names) out << ",ddq_s1_" << n << ",ddq_s2_" << n << ",ddq1_" << n << ",ddq2_" << n;
  out << "\n";
  for (std::size_t i = 0; i < c.cases[0].t.size(); ++i) {
    out << c.cases[0].t[i];
    for (const CompensationResult& r : c.cases) {
      out << "," << r.ddq_desired[i][0] << "," << r.ddq_desired[i][1] << "," << r.ddq[i][0] << "," << r.ddq[i][1];
    }
    out << "\n";
  }
}

}  // namespace scara
