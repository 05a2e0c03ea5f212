// The NMPC solve itself: at the upright rest over the set point the optimum is zero torque; from a tilt the
// plan brings the pendulum up within the limits; warm starts need fewer iterations; a problem built to hit
// the workspace and torque limits keeps them with the constraints active; injected failures and deadlines
// are reported as not usable.
#include <cmath>
#include <functional>
#include <vector>

#include <gtest/gtest.h>

#include "scara/model/arm_kinematics.h"
#include "scara/ocp/nmpc_solver.h"
#include "test_util.h"

namespace scara {
namespace {

MpcParams Unhurried() {
  MpcParams p = testing::DefaultRobot().control.mpc;
  p.solver.max_solve_time = 10.0;  // no deadline: these tests are about the solution, not its speed
  p.solver.max_iterations = 200;
  return p;
}

State<double> RestOver(const Eigen::Vector2d& p0, double alpha = 0, double beta = 0) {
  State<double> x = State<double>::Zero();
  x.head<2>() = InverseKinematics<double>(testing::DefaultRobot().model.arm, p0, Elbow::kPositive);
  x[2] = alpha;
  x[3] = beta;
  return x;
}

// The largest pivot x of a plan's nodes 1..N, m.
double LargestPivotX(const OptimalControlProblem& ocp, const NmpcSolution& s) {
  double largest = -1e9;
  for (int k = 1; k <= ocp.horizon(); ++k) {
    largest = std::max(largest, ocp.PathConstraint(s.z.segment<kStateSize>(ocp.state_index(k)))[1]);
  }
  return largest;
}

// A solver on the default problem without a deadline, and the pivot set point the tests use.
struct Fixture {
  const RobotFile& robot = testing::DefaultRobot();
  OptimalControlProblem ocp{robot.model, robot.workspace, Unhurried().problem};
  NmpcSolver solver{ocp, Unhurried().solver};
  Eigen::Vector2d p0{0.45, 0.1};
};

TEST(NmpcSolver, UprightRestOverTheSetPointNeedsNoTorque) {
  const RobotFile& robot = testing::DefaultRobot();
  MpcParams tight = Unhurried();
  tight.solver.tolerance = 1e-9;  // the property is about the optimum itself
  const OptimalControlProblem ocp(robot.model, robot.workspace, tight.problem);
  NmpcSolver solver(ocp, tight.solver);
  const Eigen::Vector2d p0(0.45, 0.1);
  // Started from a plan that is far from it (the solution for a tilted start), so that the optimum has to
  // be found: the cold start at rest would already be it.
  State<double> tilted = RestOver(p0);
  tilted[2] = 0.1;
  tilted[7] = -0.5;
  ASSERT_TRUE(Usable(solver.Solve(tilted, p0, 0.0).status));
  const NmpcSolution& s = solver.Solve(RestOver(p0), p0, 0.0);
  ASSERT_TRUE(s.warm_started);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  for (int k = 0; k < ocp.horizon(); ++k) {
    EXPECT_LT(s.z.segment<2>(ocp.control_index(k)).cwiseAbs().maxCoeff(), 1e-6) << "interval " << k;
  }
  EXPECT_LT(s.max_violation, 1e-8);
}

TEST(NmpcSolver, RecoversATiltAndWarmStartsNeedFewerIterations) {
  Fixture f;
  const RobotFile& robot = f.robot;
  const OptimalControlProblem& ocp = f.ocp;
  NmpcSolver& solver = f.solver;
  const Eigen::Vector2d p0 = f.p0;
  const State<double> x = RestOver(p0, 0.08, -0.06);
  const NmpcSolution cold = solver.Solve(x, p0, 0.0);
  ASSERT_TRUE(Usable(cold.status)) << cold.ipopt_status;
  // The plan brings the pendulum up: the last node is near the reference, the first torque is large.
  const State<double> xN = cold.z.segment<kStateSize>(ocp.state_index(ocp.horizon()));
  EXPECT_LT(xN.segment<2>(2).cwiseAbs().maxCoeff(), 0.02);
  EXPECT_GT(cold.u0().norm(), 1.0);
  EXPECT_LT(cold.max_violation, 1e-6);
  // Follow the plan for one sample and solve again: warm from the shifted plan, and cold for comparison.
  const double T = robot.control.sample_period;
  const State<double> x1 = ocp.Integrate(x, cold.u0(), T);
  const NmpcSolution warm = solver.Solve(x1, p0, T);
  ASSERT_TRUE(Usable(warm.status)) << warm.ipopt_status;
  EXPECT_TRUE(warm.warm_started);
  NmpcSolver fresh(ocp, Unhurried().solver);
  const NmpcSolution cold1 = fresh.Solve(x1, p0, 0.0);
  EXPECT_FALSE(cold1.warm_started);
  // (The required 3x fewer warm iterations are judged over whole runs in benchmarks/, not on one solve.)
  EXPECT_LE(warm.iterations, cold1.iterations) << "warm " << warm.iterations << ", cold " << cold1.iterations;
  // A shift of more than one interval (60 ms: two nodes and a part) warm-starts and converges too.
  const NmpcSolution later = solver.Solve(ocp.Integrate(x1, cold.u0(), 0.0), p0, 0.06);
  EXPECT_TRUE(later.warm_started);
  EXPECT_TRUE(Usable(later.status)) << later.ipopt_status;
  EXPECT_LT((warm.u0() - cold1.u0()).norm(), 1e-3 * (1 + cold1.u0().norm()));  // the same optimum
}

// The exact Hessian (with the dynamics' and the workspace's curvature) and Gauss-Newton find the same optimum,
// here with the workspace constraint active; from the same warm start the exact one needs fewer iterations
// (Newton's quadratic convergence against Gauss-Newton's linear one).
TEST(NmpcSolver, ExactHessianFindsTheGaussNewtonOptimumInFewerIterations) {
  const RobotFile& robot = testing::DefaultRobot();
  MpcParams gn = Unhurried(), exact = Unhurried();
  gn.solver.tolerance = exact.solver.tolerance = 1e-8;  // compare the optima, not the stopping points
  exact.solver.hessian = MpcParams::Hessian::kExact;
  const OptimalControlProblem ocp_gn(robot.model, robot.workspace, gn.problem), ocp_exact(robot.model, robot.workspace, exact.problem);
  NmpcSolver solver_gn(ocp_gn, gn.solver), solver_exact(ocp_exact, exact.solver);
  const Eigen::Vector2d p0(robot.workspace.x_max - 0.04, 0.1);
  const State<double> x = RestOver(p0, 0.0, 0.05);  // leaning toward x_max
  const NmpcSolution a = solver_gn.Solve(x, p0, 0.0), b = solver_exact.Solve(x, p0, 0.0);
  ASSERT_TRUE(Usable(a.status)) << a.ipopt_status;
  ASSERT_TRUE(Usable(b.status)) << b.ipopt_status;
  EXPECT_NEAR(a.objective, b.objective, 1e-7 * (1 + std::abs(a.objective)));
  EXPECT_LT((a.z - b.z).cwiseAbs().maxCoeff(), 1e-4);
  // One sample later, each warm-started from its own (equal) plan.
  const State<double> x1 = ocp_gn.Integrate(x, a.u0(), robot.control.sample_period);
  const NmpcSolution wa = solver_gn.Solve(x1, p0, robot.control.sample_period);
  const NmpcSolution wb = solver_exact.Solve(x1, p0, robot.control.sample_period);
  ASSERT_TRUE(Usable(wa.status) && Usable(wb.status)) << wa.ipopt_status << ", " << wb.ipopt_status;
  EXPECT_LT(wb.iterations, wa.iterations);
  EXPECT_LT((wa.z - wb.z).cwiseAbs().maxCoeff(), 1e-4);
}

// The KKT factorisation (SuiteSparse's LDL^T behind Ipopt's MA27 interface, the default) against Ipopt's own
// MUMPS: the same optimum with the workspace constraint active, for the Gauss-Newton and the exact Hessian
// (indefinite: Ipopt's inertia correction sees the LDL^T's inertia) and the soft workspace, cold and warm.
TEST(NmpcSolver, TheLdlFactorisationFindsMumpsOptimum) {
  const RobotFile& robot = testing::DefaultRobot();
  const Eigen::Vector2d p0(robot.workspace.x_max - 0.04, 0.1);
  const State<double> x = RestOver(p0, 0.0, 0.05);  // leaning toward x_max
  struct Case {
    MpcParams::Hessian hessian;
    double penalty, width;  // per m, m: hard, slacks, smooth
  };
  for (const auto& [hessian, penalty, width] : {Case{MpcParams::Hessian::kGaussNewton, 0.0, 0.0},
                                                Case{MpcParams::Hessian::kExact, 0.0, 0.0},
                                                Case{MpcParams::Hessian::kGaussNewton, 1000.0, 0.0},
                                                Case{MpcParams::Hessian::kGaussNewton, 300.0, 0.005},
                                                Case{MpcParams::Hessian::kExact, 300.0, 0.005}}) {
    MpcParams ldl = Unhurried();
    ldl.solver.tolerance = 1e-8;
    ldl.solver.hessian = hessian;
    ldl.problem.workspace_penalty = penalty;
    ldl.problem.workspace_penalty_width = width;
    MpcParams mumps = ldl;
    ldl.solver.linear_solver = MpcParams::LinearSolver::kLdl;
    mumps.solver.linear_solver = MpcParams::LinearSolver::kMumps;
    const OptimalControlProblem ocp_ldl(robot.model, robot.workspace, ldl.problem), ocp_mumps(robot.model, robot.workspace, mumps.problem);
    NmpcSolver a(ocp_ldl, ldl.solver), b(ocp_mumps, mumps.solver);
    const std::string what = std::string(hessian == MpcParams::Hessian::kExact ? "exact" : "Gauss-Newton") +
                             (penalty == 0 ? "" : width == 0 ? ", workspace slacks" : ", smooth workspace");
    State<double> xi = x;
    double shift = 0;
    for (int solve = 0; solve < 2; ++solve) {  // cold, then warm one sample later
      const NmpcSolution sa = a.Solve(xi, p0, shift), sb = b.Solve(xi, p0, shift);
      ASSERT_TRUE(Usable(sa.status) && Usable(sb.status)) << what << ": " << sa.ipopt_status << ", " << sb.ipopt_status;
      EXPECT_EQ(sa.warm_started, solve == 1);
      EXPECT_NEAR(sa.objective, sb.objective, 1e-7 * (1 + std::abs(sb.objective))) << what;
      EXPECT_LT((sa.z - sb.z).cwiseAbs().maxCoeff(), 1e-5) << what << ", solve " << solve;
      shift = robot.control.sample_period;
      xi = ocp_ldl.Integrate(xi, sa.u0(), shift);
    }
  }
}

TEST(NmpcSolver, KeepsTheWorkspaceAndTorqueLimitsWithThemActive) {
  const RobotFile& robot = testing::DefaultRobot();
  OcpParams exact_penalty = Unhurried().problem;  // the L1 penalty on slacks: the hard plan where it is feasible
  exact_penalty.workspace_penalty_width = 0;
  const OptimalControlProblem ocp(robot.model, robot.workspace, exact_penalty);
  NmpcSolver solver(ocp, Unhurried().solver);
  // The set point 4 cm inside the box's x_max and the pendulum tilted toward it (beta > 0: toward +x): to
  // catch it the unconstrained plan takes the pivot 4.7 cm past the set point (measured with a 15 cm margin).
  const Eigen::Vector2d p0(robot.workspace.x_max - 0.04, 0.1);
  const State<double> x = RestOver(p0, 0.0, 0.05);  // leaning toward x_max
  const NmpcSolution edge = solver.Solve(x, p0, 0.0);
  ASSERT_TRUE(Usable(edge.status)) << edge.ipopt_status;
  const double largest_x = LargestPivotX(ocp, edge);
  EXPECT_LE(largest_x, robot.workspace.x_max + 1e-6);
  EXPECT_GT(largest_x, robot.workspace.x_max - 1e-4);  // active
  // A large tilt in the middle of the workspace: the plan uses the full torque of a joint.
  solver.Reset();
  const Eigen::Vector2d mid(0.45, 0.1);
  State<double> tilted = RestOver(mid);
  tilted[2] = 0.25;
  tilted[6] = 0.5;
  const NmpcSolution hard = solver.Solve(tilted, mid, 0.0);
  ASSERT_TRUE(Usable(hard.status)) << hard.ipopt_status;
  double largest_torque = 0;
  for (int k = 0; k < ocp.horizon(); ++k) {
    largest_torque = std::max(largest_torque, hard.z.segment<2>(ocp.control_index(k)).cwiseAbs()
                                                  .cwiseQuotient(robot.model.arm.torque_limit).maxCoeff());
  }
  EXPECT_LE(largest_torque, 1.0 + 1e-9);
  EXPECT_GT(largest_torque, 1.0 - 1e-4);  // active
}

TEST(NmpcSolver, InjectedFailuresAndDeadlinesAreNotUsable) {
  Fixture f;
  NmpcSolver& solver = f.solver;
  const Eigen::Vector2d p0 = f.p0;
  const State<double> x = RestOver(p0, 0.05);
  solver.InjectFault(InjectedFault::kFail, 1);
  EXPECT_FALSE(Usable(solver.Solve(x, p0, 0.0).status));
  solver.InjectFault(InjectedFault::kLate, 1);
  EXPECT_EQ(solver.Solve(x, p0, 0.0).status, SolveStatus::kDeadline);
  EXPECT_TRUE(Usable(solver.Solve(x, p0, 0.0).status));  // and back
}

// Two solvers through the same sequence of samples, one preparing each next solve in between (without the
// advanced step's solve), with the warm start moved to the new state by the plan's gains (prepared: the
// gains) or not (prepared: the Jacobians).
class PreparedNextSolve : public ::testing::TestWithParam<bool> {};

TEST_P(PreparedNextSolve, IsTheSameSolve) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, Unhurried().problem);
  NmpcSolverOptions options = Unhurried().solver;
  options.warm_start_feedback = GetParam();
  options.advanced_step = false;
  NmpcSolver prepared(ocp, options), plain(ocp, options);
  const Eigen::Vector2d p0(0.45, 0.1);
  const double T = robot.control.sample_period;
  EXPECT_FALSE(prepared.PrepareNext(p0, T));  // nothing to start from yet
  State<double> x = RestOver(p0, 0.05, -0.03);
  for (int k = 0; k < 6; ++k) {
    const NmpcSolution& a = prepared.Solve(x, p0, k == 0 ? 0.0 : T);
    const NmpcSolution& b = plain.Solve(x, p0, k == 0 ? 0.0 : T);
    ASSERT_TRUE(Usable(a.status) && Usable(b.status)) << k;
    EXPECT_EQ(a.prepared, k > 0) << k;
    EXPECT_FALSE(b.prepared);
    EXPECT_EQ(a.iterations, b.iterations) << k;
    EXPECT_EQ(a.status, b.status) << k;
    EXPECT_EQ((a.z - b.z).cwiseAbs().maxCoeff(), 0.0) << k;
    EXPECT_EQ((a.lambda - b.lambda).cwiseAbs().maxCoeff(), 0.0) << k;
    // The next sample: the plan's state one sample on, with a measurement error in the tilt rate.
    x = ocp.Integrate(x, a.u0(), T);
    x[6] += 0.01 * (k % 2 == 0 ? 1 : -1);
    EXPECT_TRUE(prepared.PrepareNext(p0, T));
  }
  // Prepared for another shift or set point: not used, and the solve is still the plain one's.
  ASSERT_TRUE(prepared.PrepareNext(p0, 2 * T));
  const NmpcSolution& c = prepared.Solve(x, p0, T);
  EXPECT_FALSE(c.prepared);
  const NmpcSolution& d = plain.Solve(x, p0, T);
  EXPECT_EQ((c.z - d.z).cwiseAbs().maxCoeff(), 0.0);
  ASSERT_TRUE(prepared.PrepareNext(Eigen::Vector2d(0.46, 0.1), T));
  EXPECT_FALSE(prepared.Solve(x, p0, T).prepared);
}

INSTANTIATE_TEST_SUITE_P(NmpcSolver, PreparedNextSolve, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? "MovedToTheNewState" : "AsShifted";
                         });

// Two solvers through the same 12 samples from a tilt toward p0, the first solve cold, the others shifted by
// one sample; the state carried on under b's first torque, its tilt rate jumped by `jump` rad/s each way
// (alternately up and down). At every sample both reach the same optimum, to what the tolerance (1e-4 on the
// KKT conditions) leaves of the torques (N m). `between(k, a's solution, x)` runs after the solves of sample
// k from state x. *iterations_a and *iterations_b: the warm solves' iterations.
void SolveSideBySide(const OptimalControlProblem& ocp, NmpcSolver& a, NmpcSolver& b,
                     const Eigen::Vector2d& p0, double jump,
                     const std::function<void(int, const NmpcSolution&, const State<double>&)>& between,
                     int* iterations_a, int* iterations_b) {
  const double T = testing::DefaultRobot().control.sample_period;
  State<double> x = RestOver(p0, 0.06, -0.04);
  *iterations_a = *iterations_b = 0;
  for (int k = 0; k < 12; ++k) {
    const NmpcSolution& sa = a.Solve(x, p0, k == 0 ? 0.0 : T);
    const NmpcSolution& sb = b.Solve(x, p0, k == 0 ? 0.0 : T);
    ASSERT_TRUE(Usable(sa.status) && Usable(sb.status))
        << k << ": " << sa.ipopt_status << ", " << sb.ipopt_status;
    EXPECT_EQ(sa.warm_started, k > 0) << k;
    if (k > 0) {
      *iterations_a += sa.iterations;
      *iterations_b += sb.iterations;
    }
    EXPECT_LT((sa.u0() - sb.u0()).norm(), 1e-2 * (1 + sb.u0().norm())) << k;
    between(k, sa, x);
    x = ocp.Integrate(x, sb.u0(), T);
    x[6] += jump * (k % 2 == 0 ? 1 : -1);
  }
}

// The warm start moved to the sample's state by the shifted plan's gains does the first Newton step's work
// for the jump of the estimate away from the plan: over samples whose state jumps (a tilt-rate error of
// 0.1 rad/s each way; a Hall sensor's step moves the filtered difference by 0.18 rad/s), it takes fewer
// iterations, to the same optimum.
TEST(NmpcSolver, TheWarmStartMovedToTheNewStateTakesFewerIterationsToTheSameOptimum) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, Unhurried().problem);
  NmpcSolverOptions options = Unhurried().solver;
  options.warm_start_feedback = true;
  NmpcSolver moved(ocp, options);
  options.warm_start_feedback = false;
  NmpcSolver shifted(ocp, options);
  int iterations_moved = 0, iterations_shifted = 0;
  SolveSideBySide(
      ocp, moved, shifted, Eigen::Vector2d(0.45, 0.1), 0.1,
      [](int, const NmpcSolution&, const State<double>&) {}, &iterations_moved, &iterations_shifted);
  // (Without a jump both take 3 per solve here, for the shift alone; the jump costs the shifted start more.)
  EXPECT_LE(iterations_moved, iterations_shifted - 8)
      << "moved " << iterations_moved << ", shifted " << iterations_shifted;
}

// The advanced step: PrepareNext solves the next problem for the state the shifted plan predicts, and the
// solve starts from that optimum moved to its own state. From the predicted state itself the solve has
// nothing left to do; from a state that jumped away from it by a tilt-rate error of 0.03 rad/s each way, it
// takes fewer iterations than from the shifted plan moved there (2 per solve against 3), to the same
// optimum. (With 0.1 rad/s the two take 3-4 per solve alike: the start is 5-7 times closer to the optimum,
// but the Gauss-Newton iterations' linear tail to the tolerance sets their number.)
TEST(NmpcSolver, TheAdvancedStepSolvesTheNextProblemAheadOfItsState) {
  const RobotFile& robot = testing::DefaultRobot();
  const OptimalControlProblem ocp(robot.model, robot.workspace, Unhurried().problem);
  NmpcSolverOptions options = Unhurried().solver;
  options.advanced_step = true;
  NmpcSolver advanced(ocp, options);
  options.advanced_step = false;
  NmpcSolver moved(ocp, options);
  const Eigen::Vector2d p0(0.45, 0.1);
  const double T = robot.control.sample_period;
  int iterations_advanced = 0, iterations_moved = 0;
  SolveSideBySide(
      ocp, advanced, moved, p0, 0.03,
      [&](int k, const NmpcSolution& a, const State<double>& x) {
        EXPECT_EQ(a.prepared, k > 0) << k;
        ASSERT_TRUE(advanced.PrepareNext(p0, T));
        ASSERT_TRUE(moved.PrepareNext(p0, T));
        const NmpcSolution& ahead = advanced.prepare_solution();
        ASSERT_TRUE(ahead.kept && Usable(ahead.status)) << k << ": " << ahead.ipopt_status;
        EXPECT_EQ(moved.prepare_solution().iterations, 0);  // none without the advanced step
        EXPECT_FALSE(moved.prepare_solution().kept);
        // The state the plan predicts: node 0 of the solution prepared ahead.
        const State<double> predicted = ahead.z.segment<kStateSize>(0);
        EXPECT_LT((predicted - ocp.Integrate(x, a.u0(), T)).cwiseAbs().maxCoeff(), 1e-9) << k;
      },
      &iterations_advanced, &iterations_moved);
  EXPECT_LE(iterations_advanced, iterations_moved - 8)
      << "advanced " << iterations_advanced << ", moved " << iterations_moved;
  // From the predicted state, the prepared optimum is the solution: Ipopt ends at its first iterate.
  ASSERT_TRUE(advanced.PrepareNext(p0, T));
  const Eigen::VectorXd ahead = advanced.prepare_solution().z;
  const NmpcSolution& c = advanced.Solve(ahead.segment<kStateSize>(0), p0, T);
  ASSERT_TRUE(Usable(c.status) && c.prepared) << c.ipopt_status;
  EXPECT_EQ(c.iterations, 0);
  EXPECT_LT((c.u0() - ahead.segment<kControlSize>(kStateSize)).cwiseAbs().maxCoeff(), 1e-9);
  // No time left: nothing is prepared, and the next solve starts from the shifted plan moved to its state.
  EXPECT_FALSE(advanced.PrepareNext(p0, T, 0.0));
  EXPECT_FALSE(advanced.Solve(ahead.segment<kStateSize>(0), p0, 2 * T).prepared);
}

TEST(NmpcSolver, RejectsOptionsOutOfRangeAndANegativeDeadline) {
  Fixture f;
  for (const auto& edit : std::vector<void (*)(NmpcSolverOptions*)>{
           [](NmpcSolverOptions* o) { o->max_solve_time = 0; }, [](NmpcSolverOptions* o) { o->max_iterations = 0; },
           [](NmpcSolverOptions* o) { o->tolerance = -1e-4; }, [](NmpcSolverOptions* o) { o->tolerance = NAN; }}) {
    NmpcSolverOptions o = Unhurried().solver;
    edit(&o);
    EXPECT_THROW(NmpcSolver(f.ocp, o), Error);
  }
  EXPECT_THROW(f.solver.Solve(RestOver(f.p0), f.p0, 0.0, true, -1e-3), Error);
}

TEST(NmpcSolver, ALongRunOfFailuresDoesNotLockItOut) {
  Fixture f;
  NmpcSolver& solver = f.solver;
  const Eigen::Vector2d p0 = f.p0;
  const State<double> x = RestOver(p0, 0.05);
  ASSERT_TRUE(Usable(solver.Solve(x, p0, 0.0).status));
  // 0.8 s of late solves (longer than the 0.75 s horizon): the last good plan is too old to shift.
  solver.InjectFault(InjectedFault::kLate, 400);
  double since = 0;
  for (int k = 0; k < 400; ++k) {
    since += 0.002;
    ASSERT_EQ(solver.Solve(x, p0, since).status, SolveStatus::kDeadline);
  }
  const NmpcSolution& s = solver.Solve(x, p0, since + 0.002);
  EXPECT_TRUE(Usable(s.status)) << s.ipopt_status;
  EXPECT_FALSE(s.warm_started);
}

TEST(NmpcSolver, PrimingChangesNothingButTheFirstSolvesTime) {
  // A primed solver's first solve is cold and the same solve as a fresh solver's, bit for bit; an injected
  // fault waits for it (priming does not consume it).
  Fixture f;
  NmpcSolver fresh(f.ocp, Unhurried().solver);
  const State<double> x = RestOver(f.p0, 0.04, -0.02);
  EXPECT_TRUE(f.solver.Prime(RestOver(Eigen::Vector2d(0.35, 0.05), 0.05), Eigen::Vector2d(0.35, 0.05)));
  const NmpcSolution& a = f.solver.Solve(x, f.p0, 0.0);
  const NmpcSolution& b = fresh.Solve(x, f.p0, 0.0);
  ASSERT_TRUE(Usable(a.status) && Usable(b.status));
  EXPECT_FALSE(a.warm_started);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ((a.z - b.z).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((a.lambda - b.lambda).cwiseAbs().maxCoeff(), 0.0);
  f.solver.InjectFault(InjectedFault::kFail, 1);
  EXPECT_TRUE(f.solver.Prime(x, f.p0));
  EXPECT_FALSE(Usable(f.solver.Solve(x, f.p0, 0.0).status));
  EXPECT_TRUE(Usable(f.solver.Solve(x, f.p0, 0.0).status));
}

TEST(NmpcSolver, TheUnhurriedSolveIgnoresTheDeadlineAndIsKeptAsTheNextWarmStart) {
  // A solver whose deadline no cold solve meets: its unhurried solve converges anyway (1 s), is the same
  // solve as a cold one without a deadline, is kept, and the next solve continues from it; an injected fault
  // waits for the next solve.
  const RobotFile& robot = testing::DefaultRobot();
  MpcParams tight = Unhurried();
  tight.solver.max_solve_time = 1e-6;  // s
  const OptimalControlProblem ocp(robot.model, robot.workspace, tight.problem);
  NmpcSolver solver(ocp, tight.solver);
  const Eigen::Vector2d p0(0.45, 0.1);
  const State<double> x = RestOver(p0, 0.04, -0.02);
  EXPECT_EQ(solver.Solve(x, p0, 0.0).status, SolveStatus::kDeadline);
  solver.InjectFault(InjectedFault::kFail, 1);
  const NmpcSolution& s = solver.SolveUnhurried(x, p0);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  EXPECT_FALSE(s.warm_started);
  EXPECT_TRUE(s.kept);
  const Eigen::VectorXd z = s.z;
  Fixture f;
  const NmpcSolution& reference = f.solver.Solve(x, p0, 0.0, false);
  ASSERT_TRUE(Usable(reference.status));
  EXPECT_LT((z - reference.z).cwiseAbs().maxCoeff(), 1e-9);
  const NmpcSolution& failed = solver.Solve(x, p0, 0.0);  // the injected fault
  EXPECT_FALSE(Usable(failed.status));
  EXPECT_TRUE(failed.warm_started);  // from the unhurried solve
  // A call that throws (a state that is not finite) leaves the deadline and the faults as they were.
  solver.InjectFault(InjectedFault::kFail, 1);
  EXPECT_THROW(solver.SolveUnhurried(State<double>::Constant(NAN), p0), Error);
  const SolveStatus faulted = solver.Solve(x, p0, 0.0).status;
  EXPECT_FALSE(Usable(faulted) || faulted == SolveStatus::kDeadline) << ToString(faulted);
  EXPECT_EQ(solver.Solve(x, p0, 0.0).status, SolveStatus::kDeadline);
  // With a deadline that allows iterations, the solve after an unhurried one at the same state is warm and
  // at the optimum already.
  ASSERT_TRUE(Usable(f.solver.SolveUnhurried(x, p0).status));
  const NmpcSolution& next = f.solver.Solve(x, p0, 0.0);
  ASSERT_TRUE(Usable(next.status)) << next.ipopt_status;
  EXPECT_TRUE(next.warm_started);
  EXPECT_LE(next.iterations, 2);
}

TEST(NmpcSolver, ADeadlineShorterThanTheSetUpStillMakesProgress) {
  // A cold start whose set-up alone exceeds the deadline stops at its first iterate, with nothing to go on
  // from; the solve after it takes its first iteration anyway and keeps that point, so that the solves
  // continue from each other and converge once the deadline allows, instead of stopping at the first
  // iterate for good.
  Fixture f;
  NmpcSolver& solver = f.solver;
  const Eigen::Vector2d p0 = f.p0;
  const State<double> x = RestOver(p0, 0.05);
  const double tight = 1e-6;  // s: less than any set-up
  const NmpcSolution& first = solver.Solve(x, p0, 0.0, true, tight);
  EXPECT_EQ(first.status, SolveStatus::kDeadline);
  EXPECT_EQ(first.iterations, 0);
  EXPECT_FALSE(first.kept);
  const NmpcSolution& second = solver.Solve(x, p0, 0.0, true, tight);
  EXPECT_EQ(second.status, SolveStatus::kDeadline);
  EXPECT_GE(second.iterations, 1);
  EXPECT_TRUE(second.kept);
  const NmpcSolution& third = solver.Solve(x, p0, 0.0, true, tight);  // from the kept point
  EXPECT_TRUE(third.warm_started);
  EXPECT_EQ(third.status, SolveStatus::kDeadline);
  const NmpcSolution& relaxed = solver.Solve(x, p0, 0.0);
  EXPECT_TRUE(Usable(relaxed.status)) << relaxed.ipopt_status;
  EXPECT_TRUE(relaxed.warm_started);
}

TEST(NmpcSolver, TheSmoothWorkspaceKeepsThePlanWithinAFewWidthsOfTheBound) {
  const RobotFile& robot = testing::DefaultRobot();
  const MpcParams p = Unhurried();
  const OptimalControlProblem ocp(robot.model, robot.workspace, p.problem);
  ASSERT_TRUE(ocp.smooth_workspace());  // the robot file's form
  const double w = p.problem.workspace_penalty_width;
  NmpcSolver solver(ocp, p.solver);
  const Eigen::Vector2d p0(robot.workspace.x_max - 0.04, 0.1);  // the edge case of the hard test
  const State<double> x = RestOver(p0, 0.0, 0.05);  // leaning toward x_max
  const NmpcSolution& s = solver.Solve(x, p0, 0.0);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  const double largest_x = LargestPivotX(ocp, s);
  // The hard plan touches x_max (KeepsTheWorkspaceAndTorqueLimitsWithThemActive); the smooth one stays near
  // it (measured: 3.5 mm inside, with w = 5 mm).
  EXPECT_LE(largest_x, robot.workspace.x_max + w) << "w = " << w;
  EXPECT_GT(largest_x, robot.workspace.x_max - 4 * w);
  EXPECT_NEAR(s.workspace_slack, std::max(0.0, largest_x - robot.workspace.x_max), 1e-12);
  // Started 2 cm past x_max: the hard problem is infeasible at node 1; the smooth one solves and reports
  // how far its plan leaves the workspace.
  solver.Reset();
  const NmpcSolution& o =
      solver.Solve(RestOver(Eigen::Vector2d(robot.workspace.x_max + 0.02, 0.1)),
                   Eigen::Vector2d(robot.workspace.x_max - 0.05, 0.1), 0.0);
  ASSERT_TRUE(Usable(o.status)) << o.ipopt_status;
  EXPECT_GT(o.workspace_slack, 1e-3);
}

TEST(NmpcSolver, SoftWorkspaceUsesNoSlackWhenTheHardProblemIsFeasible) {
  const RobotFile& robot = testing::DefaultRobot();
  MpcParams p = Unhurried();
  p.problem.workspace_penalty = 1e3;  // per m (1e4 left the start outside the box unsolved in 200 iterations)
  p.problem.workspace_penalty_width = 0;
  const OptimalControlProblem ocp(robot.model, robot.workspace, p.problem);
  ASSERT_EQ(ocp.num_slacks(), 3 * ocp.horizon());
  NmpcSolver solver(ocp, p.solver);
  const Eigen::Vector2d p0(robot.workspace.x_max - 0.04, 0.1);  // the edge case of the hard test
  const State<double> x = RestOver(p0, 0.0, 0.05);  // leaning toward x_max
  const NmpcSolution& s = solver.Solve(x, p0, 0.0);
  ASSERT_TRUE(Usable(s.status)) << s.ipopt_status;
  EXPECT_LT(s.workspace_slack, 1e-6);  // the exact penalty: no slack while the hard problem is feasible
  const double largest_x = LargestPivotX(ocp, s);
  EXPECT_LE(largest_x, robot.workspace.x_max + 1e-5);
  EXPECT_GT(largest_x, robot.workspace.x_max - 1e-3);
  // Started outside the box (2 cm past x_max), the hard problem is infeasible at node 1; the soft one
  // solves and reports the slack it needed.
  State<double> outside = RestOver(Eigen::Vector2d(robot.workspace.x_max + 0.02, 0.1));
  solver.Reset();
  const NmpcSolution& o = solver.Solve(outside, Eigen::Vector2d(robot.workspace.x_max - 0.05, 0.1), 0.0);
  ASSERT_TRUE(Usable(o.status)) << o.ipopt_status;
  EXPECT_GT(o.workspace_slack, 1e-3);
}

}  // namespace
}  // namespace scara
