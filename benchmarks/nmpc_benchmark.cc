// The NMPC's pieces (Google Benchmark): the model and its derivative in double and Jet, one interval of RK4
// with its Jacobian, one evaluation of each Ipopt callback of the whole NLP (the Hessian Gauss-Newton and
// exact), one solve cold and warm for N in {10, 25, 40} (and with the exact Hessian at N = 25), and the
// plan's feedback gains. Run: build/benchmarks/nmpc_benchmark (scripts/bench writes out/bench/).
#include <benchmark/benchmark.h>

#include <coin/IpIpoptApplication.hpp>

#include "../ocp/src/ipopt_adapter.h"
#include "scara/model/arm_kinematics.h"
#include "scara/ocp/nmpc_solver.h"
#include "scara/params/params.h"

namespace {

const scara::RobotFile& Robot() {
  static const scara::RobotFile file = scara::LoadRobotFile(SCARA_SOURCE_DIR "/config/scara.yaml");
  return file;
}

// The robot file's problem on N uniform intervals over 0.75 s, with the hard workspace; horizon 0: the robot
// file's own problem (its grid and workspace penalty).
scara::MpcParams Params(int horizon, scara::MpcParams::Hessian hessian = scara::MpcParams::Hessian::kGaussNewton) {
  scara::MpcParams p = Robot().control.mpc;
  p.solver.hessian = hessian;
  if (horizon > 0) {
    p.problem.interval = 0.75 / horizon;  // the same 0.75 s of horizon at every N
    p.problem.first_interval = 0;
    p.problem.horizon = horizon;
    p.problem.workspace_penalty = 0;
  }
  p.solver.max_solve_time = 10.0;
  p.solver.max_iterations = 500;
  return p;
}

scara::State<double> TiltedState() {
  scara::State<double> x = scara::State<double>::Zero();
  x.head<2>() = scara::InverseKinematics<double>(Robot().model.arm, Eigen::Vector2d(0.45, 0.1),
                                                 scara::Elbow::kPositive);
  x[2] = 0.05;
  x[3] = -0.04;
  return x;
}

void BM_Step(benchmark::State& st) {
  const scara::OptimalControlProblem ocp(Robot().model, Robot().workspace, Params(25).problem);
  const scara::State<double> x = TiltedState();
  for (auto _ : st) benchmark::DoNotOptimize(ocp.Step(1, x, scara::Vec2<double>(1.0, -0.5)));
}
BENCHMARK(BM_Step);

void BM_StepWithJacobian(benchmark::State& st) {
  const scara::OptimalControlProblem ocp(Robot().model, Robot().workspace, Params(25).problem);
  const scara::State<double> x = TiltedState();
  scara::StageJacobian J;
  for (auto _ : st) benchmark::DoNotOptimize(ocp.Step(1, x, scara::Vec2<double>(1.0, -0.5), &J));
}
BENCHMARK(BM_StepWithJacobian);

// One call of each callback on a fresh point (new_x = true), N = 25; the last: eval_h with the exact Hessian.
void BM_Callback(benchmark::State& st) {
  const int which = static_cast<int>(st.range(0));
  const scara::MpcParams params =
      Params(25, which == 5 ? scara::MpcParams::Hessian::kExact : scara::MpcParams::Hessian::kGaussNewton);
  const scara::OptimalControlProblem ocp(Robot().model, Robot().workspace, params.problem);
  Ipopt::SmartPtr<scara::internal::OcpNlp> nlp = new scara::internal::OcpNlp(ocp, params.solver);
  const scara::State<double> x0 = TiltedState();
  nlp->SetProblem(x0, Eigen::Vector2d(0.45, 0.1), ocp.Terminal(Eigen::Vector2d(0.45, 0.1), scara::Elbow::kPositive));
  Ipopt::Index n, m, nnz_j, nnz_h;
  Ipopt::TNLP::IndexStyleEnum style;
  nlp->get_nlp_info(n, m, nnz_j, nnz_h, style);
  Eigen::VectorXd z(n);
  for (int k = 0; k <= ocp.horizon(); ++k) z.segment<8>(ocp.state_index(k)) = x0;
  std::vector<double> g(m), jac(nnz_j), hess(nnz_h), grad(n), lambda(m, 0.1);
  double f = 0;
  for (auto _ : st) {
    switch (which) {
      case 0: nlp->eval_f(n, z.data(), true, f); break;
      case 1: nlp->eval_grad_f(n, z.data(), true, grad.data()); break;
      case 2: nlp->eval_g(n, z.data(), true, m, g.data()); break;
      case 3: nlp->eval_jac_g(n, z.data(), true, m, nnz_j, nullptr, nullptr, jac.data()); break;
      case 4:
      case 5:
        nlp->eval_h(n, z.data(), true, 1.0, m, lambda.data(), true, nnz_h, nullptr, nullptr, hess.data());
        break;
    }
    benchmark::ClobberMemory();
  }
  const char* names[] = {"eval_f", "eval_grad_f", "eval_g", "eval_jac_g", "eval_h (Gauss-Newton)", "eval_h (exact)"};
  st.SetLabel(names[which]);
}
BENCHMARK(BM_Callback)->DenseRange(0, 5)->Unit(benchmark::kMicrosecond);

// The exact stage Hessian alone (SecondOrderAutoDiff through RK4, residual and path constraints).
void BM_StageLagrangianHessian(benchmark::State& st) {
  const scara::OptimalControlProblem ocp(Robot().model, Robot().workspace, Params(25).problem);
  const scara::State<double> x = TiltedState();
  const scara::State<double> nu = scara::State<double>::Constant(0.3);
  for (auto _ : st) {
    benchmark::DoNotOptimize(ocp.StageLagrangianHessian(1, x, scara::Vec2<double>(1.0, -0.5), Eigen::Vector2d(0.45, 0.1),
                                                        1.0, nu, Eigen::Vector3d(0.1, 0.2, 0.3)));
  }
}
BENCHMARK(BM_StageLagrangianHessian)->Unit(benchmark::kMicrosecond);

// One solve from the tilted state: cold (from the state held over the horizon), or warm (from the solution
// one 2 ms sample earlier, shifted, after the plant followed it); range 0: N (Params), range 2: 0 Gauss-Newton,
// 1 exact Hessian, both with the LDL^T (the default), 2 Gauss-Newton with MUMPS.
void BM_Solve(benchmark::State& st) {
  const int N = static_cast<int>(st.range(0));
  const bool warm = st.range(1) != 0;
  const bool exact = st.range(2) == 1;
  const bool mumps = st.range(2) == 2;
  scara::MpcParams params =
      Params(N, exact ? scara::MpcParams::Hessian::kExact : scara::MpcParams::Hessian::kGaussNewton);
  params.solver.linear_solver = mumps ? scara::MpcParams::LinearSolver::kMumps : scara::MpcParams::LinearSolver::kLdl;
  const scara::OptimalControlProblem ocp(Robot().model, Robot().workspace, params.problem);
  scara::NmpcSolver solver(ocp, params.solver);
  const Eigen::Vector2d p0(0.45, 0.1);
  const scara::State<double> x0 = TiltedState();
  const scara::NmpcSolution first = solver.Solve(x0, p0, 0.0, false);
  const scara::State<double> x1 = ocp.Integrate(x0, first.u0(), 0.002);
  double iterations = 0;
  for (auto _ : st) {
    if (warm) {
      st.PauseTiming();
      scara::NmpcSolver fresh(ocp, params.solver);  // rebuilt so that every timed solve starts from the same point
      fresh.Solve(x0, p0, 0.0, false);
      st.ResumeTiming();
      iterations += fresh.Solve(x1, p0, 0.002, true).iterations;
    } else {
      iterations += solver.Solve(x1, p0, 0.0, false).iterations;
    }
  }
  st.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  st.SetLabel(std::string(warm ? "warm" : "cold") + (exact ? ", exact Hessian" : ", Gauss-Newton") +
             (mumps ? ", MUMPS" : ", LDL"));
}
BENCHMARK(BM_Solve)->ArgsProduct({{0, 10, 25, 40}, {0, 1}, {0, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Solve)->ArgsProduct({{25}, {0, 1}, {1}})->Unit(benchmark::kMillisecond);

}  // namespace

// The local feedback's gains of one solution (every plan-making mode computes them after a usable solve:
// the synchronous one in Prepare, the threaded one in the solver's thread): range(0) the ConstraintCurvature
// (0 none, 1 torque limits, 2 all), range(1) N (Params; 0 the robot file's own problem).
void BM_PlanFeedbackGains(benchmark::State& st) {
  const int N = static_cast<int>(st.range(1));
  const scara::OptimalControlProblem ocp(Robot().model, Robot().workspace, Params(N).problem);
  scara::NmpcSolver solver(ocp, Params(N).solver);
  const Eigen::Vector2d p0(0.45, 0.1);
  const scara::NmpcSolution s = solver.Solve(TiltedState(), p0, 0.0, false);
  if (!scara::Usable(s.status)) st.SkipWithError("the solve failed");
  const auto curvature = static_cast<scara::ConstraintCurvature>(st.range(0));
  for (auto _ : st) {
    benchmark::DoNotOptimize(
        scara::PlanFeedbackGains(ocp, s.primal_dual(), p0, solver.terminal(), curvature));
  }
}
BENCHMARK(BM_PlanFeedbackGains)->ArgsProduct({{0, 1, 2}, {0, 25}})->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
