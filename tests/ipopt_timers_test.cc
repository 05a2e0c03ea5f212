// The replacement of Ipopt 3.11's timers (ocp/src/ipopt_timers.h), linked into this test as into every
// executable of the project: it takes the place of libipopt.so's own (Ipopt's statistics read 0 while off,
// and time again when switched on), Ipopt still solves, and the NMPC's deadline, which uses its own clock,
// still stops a solve.
#include <gtest/gtest.h>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "../ocp/src/ipopt_timers.h"
#include "scara/model/arm_kinematics.h"
#include "scara/ocp/nmpc_solver.h"
#include "test_util.h"

namespace scara {
namespace {

// min (x - 1)^2 + (y - 2)^2  subject to  x + y = 1:  x = 0, y = 1.
class TwoVariables final : public Ipopt::TNLP {
 public:
  double x = NAN, y = NAN;
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = 2;
    m = 1;
    nnz_jac_g = 2;
    nnz_h_lag = 2;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    x_l[0] = x_l[1] = -1e19;
    x_u[0] = x_u[1] = 1e19;
    g_l[0] = g_u[0] = 1.0;
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* v, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    v[0] = v[1] = 5.0;
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* v, bool, Ipopt::Number& f) override {
    f = (v[0] - 1) * (v[0] - 1) + (v[1] - 2) * (v[1] - 2);
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* v, bool, Ipopt::Number* g) override {
    g[0] = 2 * (v[0] - 1);
    g[1] = 2 * (v[1] - 2);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* v, bool, Ipopt::Index, Ipopt::Number* g) override {
    g[0] = v[0] + v[1];
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* row,
                  Ipopt::Index* col, Ipopt::Number* values) override {
    if (values == nullptr) {
      row[0] = row[1] = 0;
      col[0] = 0;
      col[1] = 1;
    } else {
      values[0] = values[1] = 1.0;
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* row, Ipopt::Index* col,
              Ipopt::Number* values) override {
    if (values == nullptr) {
      row[0] = col[0] = 0;
      row[1] = col[1] = 1;
    } else {
      values[0] = values[1] = 2 * obj_factor;
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index, const Ipopt::Number* v, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    x = v[0];
    y = v[1];
  }
};

// Solves the two-variable problem and returns Ipopt's own record of the solve's wall-clock time.
double SolveAndReadIpoptsWallclock(TwoVariables* nlp) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  EXPECT_EQ(app->Initialize(""), Ipopt::Solve_Succeeded);
  EXPECT_EQ(app->OptimizeTNLP(nlp), Ipopt::Solve_Succeeded);
  EXPECT_NEAR(nlp->x, 0.0, 1e-8);
  EXPECT_NEAR(nlp->y, 1.0, 1e-8);
  return app->Statistics()->TotalWallclockTime();
}

TEST(IpoptTimers, ReplaceIpoptsOwnAndIpoptStillSolves) {
  ASSERT_FALSE(internal::IpoptTimingStatistics()) << "off by default";
  Ipopt::SmartPtr<TwoVariables> nlp = new TwoVariables;
  // Off: libipopt.so's statistics read this file's clocks, which return 0 (with its own they would not).
  EXPECT_EQ(SolveAndReadIpoptsWallclock(GetRawPtr(nlp)), 0.0);
  internal::SetIpoptTimingStatistics(true);
  const double on = SolveAndReadIpoptsWallclock(GetRawPtr(nlp));
  internal::SetIpoptTimingStatistics(false);
  EXPECT_GT(on, 0.0);
  EXPECT_LT(on, 1.0);
}

TEST(IpoptTimers, TheNmpcDeadlineStillStopsASolve) {
  ASSERT_FALSE(internal::IpoptTimingStatistics());
  const RobotFile& robot = testing::DefaultRobot();
  const Eigen::Vector2d p0(0.45, 0.1);
  State<double> x0 = State<double>::Zero();
  x0.head<2>() = InverseKinematics<double>(robot.model.arm, p0, Elbow::kPositive);
  x0[2] = 0.1;
  MpcParams hurried = robot.control.mpc;
  hurried.solver.max_solve_time = 1e-5;  // s: shorter than one iteration
  const OptimalControlProblem late_ocp(robot.model, robot.workspace, hurried.problem);
  NmpcSolver late(late_ocp, hurried.solver);
  const NmpcSolution& stopped = late.Solve(x0, p0, 0.0);
  EXPECT_EQ(stopped.status, SolveStatus::kDeadline) << stopped.ipopt_status;
  EXPECT_LT(stopped.iterations, 3);
  MpcParams unhurried = robot.control.mpc;
  unhurried.solver.max_solve_time = 10.0;
  const OptimalControlProblem ocp(robot.model, robot.workspace, unhurried.problem);
  NmpcSolver solver(ocp, unhurried.solver);
  const NmpcSolution& solved = solver.Solve(x0, p0, 0.0);
  EXPECT_TRUE(Usable(solved.status)) << solved.ipopt_status;
  EXPECT_GT(solved.solve_time, 0.0);
}

}  // namespace
}  // namespace scara
