// One full control step of the paper's loop (estimation + LQR + inverse acceleration kinematics + dynamic
// and friction compensation + torque limits), as the closed loop runs it each sample. Requirement: well
// under 10 us. Run: build/benchmarks/control_benchmark
#include <benchmark/benchmark.h>

#include "scara/control/lqr_controller.h"
#include "scara/control/supervisor.h"
#include "scara/estimation/estimator.h"
#include "scara/params/params.h"
#include "scara/plant/plant.h"

namespace {

const scara::RobotFile& Robot() {
  static const scara::RobotFile file = scara::LoadRobotFile(SCARA_SOURCE_DIR "/config/scara.yaml");
  return file;
}

void RunControlStep(benchmark::State& st, const scara::EstimationParams& estimation) {
  const scara::RobotFile& robot = Robot();
  // Measurements from a plant, so that the inputs look like the real ones (quantised, noisy, moving).
  scara::Plant plant(robot.plant);
  scara::State<double> x0 = scara::State<double>::Zero();
  x0 << 0.1, 1.3, 0.01, -0.01, 0, 0, 0, 0;
  plant.Reset(x0);
  std::vector<scara::Measurement> samples;
  for (int k = 0; k < 256; ++k) {
    plant.Advance(Eigen::Vector2d(0.5, -0.3), 0.002);
    samples.push_back(plant.Read());
  }
  scara::Estimator estimator(estimation, robot.model, robot.control.sample_period);
  scara::LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const scara::FrictionCompensation friction(
      scara::MakeFrictionCompensationModel(robot.control.friction_compensation));
  scara::Supervisor supervisor(robot.model.arm);
  const scara::Setpoint setpoint{Eigen::Vector2d(0.45, 0.30)};
  Eigen::Vector2d last_acc = Eigen::Vector2d::Zero();
  std::size_t k = 0;
  for (auto _ : st) {
    const scara::StateEstimate e = estimator.Update(samples[k++ & 255], last_acc);
    const scara::ControlOutput out = lqr.Compute(e, setpoint);
    const Eigen::Vector2d tau = supervisor.Limit(
        friction.Apply(e.q, e.dq + out.ddq_desired * robot.control.friction_lookahead, out.tau_rigid_body));
    last_acc = out.pivot_acceleration_W;
    benchmark::DoNotOptimize(tau);
  }
}

void BM_LqrControlStepFilteredDifference(benchmark::State& st) {
  RunControlStep(st, Robot().control.estimation);
}
BENCHMARK(BM_LqrControlStepFilteredDifference);

void BM_LqrControlStepKalman(benchmark::State& st) {
  scara::EstimationParams e = Robot().control.estimation;
  e.tilt_rate = scara::EstimationParams::TiltRate::kKalman;
  e.process_noise = 0.05;
  e.measurement_noise = 0.003 / std::sqrt(12.0);
  RunControlStep(st, e);
}
BENCHMARK(BM_LqrControlStepKalman);

}  // namespace

BENCHMARK_MAIN();
