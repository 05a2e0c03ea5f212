// Timings of the model (double and ceres::Jet) and of the plant, as Google Benchmark fixtures
// (after Pinocchio's benchmark/timings.cpp). Run: build/benchmarks/model_benchmark
//
// BM_IdealPlantOneSecond reports, besides the time per simulated second, the counter
// "x_real_time": simulated seconds per wall-clock second on one core (the requirement is >= 200); the plant
// benchmarks use real time, so a busy machine shows up as a lower rate.
#include <benchmark/benchmark.h>

#include <random>

#include "scara/model/coupled_model.h"
#include "scara/params/params.h"
#include "scara/plant/plant.h"

namespace {

using scara::AutoDiff;
using scara::State;

const scara::RobotFile& Robot() {
  static const scara::RobotFile file = scara::LoadRobotFile(SCARA_SOURCE_DIR "/config/scara.yaml");
  return file;
}

State<double> SomeState() {
  State<double> x;
  x << 0.3, 1.2, 0.05, -0.04, 0.4, -0.7, 0.1, 0.2;
  return x;
}

void BM_CoupledDerivativeDouble(benchmark::State& st) {
  const scara::CoupledModel model(Robot().model);
  State<double> x = SomeState();
  const Eigen::Vector2d tau(1.0, -0.5);
  for (auto _ : st) {
    benchmark::DoNotOptimize(x);
    State<double> dx = model.Derivative<double>(x, tau);
    benchmark::DoNotOptimize(dx);
  }
}
BENCHMARK(BM_CoupledDerivativeDouble);

// The derivative with its full Jacobian with respect to state and torque (10 directions) via ceres::Jet.
void BM_CoupledDerivativeJet(benchmark::State& st) {
  const scara::CoupledModel model(Robot().model);
  const State<double> x0 = SomeState();
  State<AutoDiff> x;
  scara::Vec2<AutoDiff> tau;
  for (int i = 0; i < 8; ++i) x[i] = AutoDiff(x0[i], i);
  tau[0] = AutoDiff(1.0, 8);
  tau[1] = AutoDiff(-0.5, 9);
  for (auto _ : st) {
    benchmark::DoNotOptimize(x);
    State<AutoDiff> dx = model.Derivative<AutoDiff>(x, tau);
    benchmark::DoNotOptimize(dx);
  }
}
BENCHMARK(BM_CoupledDerivativeJet);

void BM_CoupledMassMatrixDouble(benchmark::State& st) {
  const scara::CoupledModel model(Robot().model);
  State<double> x = SomeState();
  for (auto _ : st) {
    benchmark::DoNotOptimize(x);
    auto M = model.MassMatrix<double>(x);
    benchmark::DoNotOptimize(M);
  }
}
BENCHMARK(BM_CoupledMassMatrixDouble);

// One simulated second of the plant, held torque changing every 2 ms (one control sample), the sensors read
// once per sample as a control loop does. Rates are per wall-clock second (UseRealTime).
void RunPlantSecond(benchmark::State& st, const scara::PlantParams& params) {
  scara::Plant plant(params);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State<double> x0 = State<double>::Zero();
  x0 << 0.0, 1.5, 0.01, -0.01, 0, 0, 0, 0;
  if (!params.pendulum_mounted) x0.segment<2>(2).setZero();
  for (auto _ : st) {
    plant.Reset(x0);
    for (int k = 0; k < 500; ++k) {
      plant.Advance(Eigen::Vector2d(2.0 * u(rng), u(rng)), 0.002);
      benchmark::DoNotOptimize(plant.Read());
    }
    benchmark::DoNotOptimize(plant.state());
  }
  st.counters["x_real_time"] =
      benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}

void BM_IdealPlantOneSecond(benchmark::State& st) { RunPlantSecond(st, Robot().plant.Ideal()); }
BENCHMARK(BM_IdealPlantOneSecond)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FullPlantOneSecond(benchmark::State& st) { RunPlantSecond(st, Robot().plant); }
BENCHMARK(BM_FullPlantOneSecond)->Unit(benchmark::kMillisecond)->UseRealTime();

// The identification's plant: the full plant with the pendulum taken off (the arm alone).
void BM_ArmAlonePlantOneSecond(benchmark::State& st) { RunPlantSecond(st, Robot().plant.WithoutPendulum()); }
BENCHMARK(BM_ArmAlonePlantOneSecond)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SensorRead(benchmark::State& st) {
  scara::Plant plant(Robot().plant);
  plant.Reset(SomeState());
  for (auto _ : st) {
    auto r = plant.Read();
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SensorRead);

}  // namespace

BENCHMARK_MAIN();
