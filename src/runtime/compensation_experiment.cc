#include "scara/runtime/compensation_experiment.h"

#include <cmath>
#include <memory>
#include <numbers>

#include "scara/common/error.h"
#include "scara/control/dynamic_compensation.h"
#include "scara/control/supervisor.h"
#include "scara/estimation/estimator.h"
#include "scara/hw/simulated_robot.h"
#include "scara/plant/plant.h"

namespace scara {

CompensationResult RunCompensationExperiment(const RobotFile& robot, const PlantParams& plant_params,
                                             const FrictionModel& friction,
                                             const CompensationExperimentOptions& o) {
  const ArmParams& arm = robot.model.arm;
  SCARA_THROW_UNLESS(o.duration > o.settle_time && o.settle_time >= 0,
                     "compensation experiment: duration (" << o.duration << " s) must exceed settle_time ("
                                                           << o.settle_time << " s) >= 0");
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
  const double T = robot.control.sample_period;
  Plant plant(plant_params.WithoutPendulum());
  auto reference = [&](double t, Eigen::Vector2d* q, Eigen::Vector2d* dq, Eigen::Vector2d* ddq) {
    for (int j = 0; j < 2; ++j) {
      const double w = 2 * std::numbers::pi * o.frequency[j];
      // Starts at rest (the encoder rate estimate starts at zero): q_ref = c - a cos(w t).
      (*q)[j] = o.center[j] - o.amplitude[j] * std::cos(w * t);
      (*dq)[j] = o.amplitude[j] * w * std::sin(w * t);
      (*ddq)[j] = o.amplitude[j] * w * w * std::cos(w * t);
    }
  };
  State<double> x0 = State<double>::Zero();
  {
    Eigen::Vector2d q, dq, ddq;
    reference(0.0, &q, &dq, &ddq);
    x0.head<2>() = q;
    x0.segment<2>(4) = dq;
  }
  plant.Reset(x0);
  SimulatedRobot hw(plant, T, 0);
  Estimator estimator(robot.control.estimation, robot.model, T);
  Supervisor supervisor(arm);
  const ArmTrackingController tracking(robot.model, friction, robot.control.friction_lookahead,
                                       o.tracking_bandwidth);

  CompensationResult r;
  r.friction = friction.Name();
  r.max_tracking_error.setZero();
  const long n = std::lround(o.duration / T);
  Eigen::Vector2d abs_dev = Eigen::Vector2d::Zero(), abs_des = Eigen::Vector2d::Zero(),
                  sq_dev = Eigen::Vector2d::Zero();
  long counted = 0;
  for (long k = 0; k < n && !plant.halted(); ++k) {
    const double t = plant.time();
    const StateEstimate e = estimator.Update(hw.Read(), Eigen::Vector2d::Zero());
    Eigen::Vector2d q_ref, dq_ref, ddq_ref;
    reference(t, &q_ref, &dq_ref, &ddq_ref);
    const ArmTrackingController::Output c = tracking.Compute(e.q, e.dq, q_ref, dq_ref, ddq_ref);
    const Eigen::Vector2d& ddq_s = c.ddq_desired;
    const Eigen::Vector2d tau = supervisor.Limit(c.tau);
    const Eigen::Vector2d dq_before = plant.state().segment<2>(4);
    hw.Write(tau);
    const Eigen::Vector2d ddq = (plant.state().segment<2>(4) - dq_before) / T;
    r.t.push_back(t);
    r.ddq_desired.push_back(ddq_s);
    r.ddq.push_back(ddq);
    if (t >= o.settle_time) {
      const Eigen::Vector2d dev = ddq - ddq_s;
      abs_dev += dev.cwiseAbs();
      sq_dev += dev.cwiseProduct(dev);
      abs_des += ddq_s.cwiseAbs();
      ++counted;
      r.max_tracking_error =
          r.max_tracking_error.cwiseMax((plant.state().head<2>() - q_ref).cwiseAbs());
    }
  }
  SCARA_THROW_UNLESS(!plant.halted() && counted > 0,
                     "compensation experiment: the plant halted at t = "
                         << plant.time() << " s" << (plant.events().empty() ? "" : ": " + plant.events().back().Describe()));
  r.mean_relative_deviation = abs_dev.cwiseQuotient(abs_des);
  r.rms_deviation = (sq_dev / counted).cwiseSqrt();
  return r;
}

CompensationComparison CompareFrictionCompensations(const RobotFile& robot, const std::string& friction_file,
                                                    const CompensationExperimentOptions& options) {
  SCARA_THROW_UNLESS(robot.control.friction_compensation.enabled,
                     (friction_file.empty() ? robot.path + ": key 'control.friction_compensation'" : friction_file)
                         << " is 'none': the polygon case needs a polygon");
  SCARA_THROW_UNLESS(std::isfinite(options.duration) && options.duration > 2 && options.duration <= 600,
                     "compensation experiment: the duration (--duration) must lie in (2, 600] s, got "
                         << options.duration);
  CompensationComparison c;
  c.params = robot.path;
  c.friction_file = friction_file;
  c.options = options;
  const NoFriction none;
  const std::shared_ptr<const FrictionModel> polygon =
      MakeFrictionCompensationModel(robot.control.friction_compensation);
  // The law this run of the plant drew (same seed as the experiment's plant).
  const SteadyStateFriction truth = Plant(robot.plant.WithoutPendulum()).friction_law();
  const std::vector<std::pair<std::string, const FrictionModel*>> cases = {
      {"none", &none}, {"polygon", polygon.get()}, {"true_law", &truth}};
  for (const auto& [name, model] : cases) {
    c.names.push_back(name);
    c.cases.push_back(RunCompensationExperiment(robot, robot.plant, *model, options));
  }
  return c;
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
