// The NMPC in the closed loop, through the same hardware interface, estimator, friction compensation and
// supervisor as the LQR: it balances the full plant from a tilt; a solve made to fail or run late is
// replaced by the LQR's command for that sample, counted, and the MPC takes over again, with no sample
// missed. (Solve times are judged in benchmarks/, so the deadline here is generous.)
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "scara/control/controller.h"
#include "scara/control/mpc_controller.h"
#include "scara/model/arm_kinematics.h"
#include "scara/params/scenario.h"
#include "scara/runtime/closed_loop.h"
#include "json_fixture.h"
#include "mpc_test_util.h"
#include "test_util.h"

namespace scara {
namespace {

using testing::Robot;
using testing::Tilted;

TEST(MpcController, BalancesTheFullPlantFromATilt) {
  const RobotFile robot = Robot();
  MpcController mpc(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 4.0), mpc, fc);
  EXPECT_FALSE(r.summary.fell);
  EXPECT_TRUE(r.summary.balanced) << "final pivot error " << r.summary.final_pivot_error;
  EXPECT_EQ(mpc.fallbacks(), 0);
  EXPECT_EQ(r.summary.max_workspace_violation, 0.0);
  EXPECT_EQ(mpc.records().size(), r.log.size());  // one solve per sample
}

StateEstimate EstimateOf(const RobotFile& robot, const State<double>& x) {
  StateEstimate e;
  e.q = x.head<2>();
  e.theta_W = x.segment<2>(2);
  e.dq = x.segment<2>(4);
  e.dtheta_W = x.segment<2>(6);
  e.p_pivot_W = ForwardKinematics<double>(robot.model.arm, Vec2<double>(e.q));
  return e;
}

TEST(MpcController, FallsBackToThePlanThenTheLqrWhenSolvesFailOrAreLateAndTakesOverAgain) {
  const RobotFile robot = Robot();
  MpcController mpc(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  const double T = robot.control.sample_period;
  // The start-up solve's plan (node 0 at the first sample) covers the samples up to max_plan_age.
  const int covered = static_cast<int>(std::floor(robot.control.mpc.schedule.max_plan_age / T + 1e-9));
  // Faults from the first sample on: 3 failed solves; their samples follow the start-up solve's plan, then
  // the NMPC's own solves serve, with no sample missed.
  mpc.solver().InjectFault(InjectedFault::kFail, 3);
  Scenario s = Tilted(robot, 0.03);  // 15 samples
  ClosedLoopResult r = RunClosedLoop(robot, robot.plant.Ideal(), s, mpc, fc);
  ASSERT_EQ(r.log.size(), 16u);
  ASSERT_EQ(mpc.records().size(), 16u);
  for (int k = 0; k < 16; ++k) {
    EXPECT_EQ(mpc.records()[k].applied, k >= 3) << "sample " << k;
    EXPECT_EQ(r.log[k].law, k >= 3 ? ControlLaw::kMpc : ControlLaw::kPlan) << "sample " << k;  // logged per sample
  }
  EXPECT_EQ(mpc.fallbacks(), 0);
  // More failed solves than the plan covers: the plan, then the LQR's command (counted), then the NMPC.
  mpc.Reset();
  const int failed = covered + 5;
  mpc.solver().InjectFault(InjectedFault::kFail, failed);
  s = Tilted(robot, (failed + 10) * T);
  r = RunClosedLoop(robot, robot.plant.Ideal(), s, mpc, fc);
  ASSERT_EQ(r.log.size(), static_cast<std::size_t>(failed + 11));
  for (int k = 0; k <= failed + 10; ++k) {
    const ControlLaw expected = k <= covered ? ControlLaw::kPlan : k < failed ? ControlLaw::kLqr : ControlLaw::kMpc;
    EXPECT_EQ(r.log[k].law, expected) << "sample " << k;
  }
  EXPECT_EQ(mpc.fallbacks(), failed - covered - 1);
  // Late solves likewise. A solve stopped at its first iterate has no point of its own and follows the plan;
  // the next one takes an iteration regardless (NmpcSolver) and answers with the point it stopped at
  // (stopped_solve iterate); with stopped_solve plan every late solve follows the plan.
  for (const MpcParams::StoppedSolve stopped :
       {MpcParams::StoppedSolve::kIterate, MpcParams::StoppedSolve::kPlan}) {
    RobotFile variant = robot;
    variant.control.mpc.schedule.stopped_solve = stopped;
    MpcController late(variant);
    late.solver().InjectFault(InjectedFault::kLate, 4);
    s = Tilted(robot, 0.03);
    r = RunClosedLoop(variant, robot.plant.Ideal(), s, late, fc);
    ASSERT_EQ(r.log.size(), 16u);
    EXPECT_EQ(late.fallbacks(), 0);
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(late.records()[k].status, SolveStatus::kDeadline);
      EXPECT_EQ(late.records()[k].iterations, k % 2) << "sample " << k;
      const bool iterate = stopped == MpcParams::StoppedSolve::kIterate && k % 2 == 1;
      EXPECT_EQ(r.log[k].law, iterate ? ControlLaw::kIterate : ControlLaw::kPlan) << "sample " << k;
    }
    EXPECT_TRUE(late.records()[4].applied);
  }
  // The fallback's command is the LQR controller's on the same estimate (no plan without Start), and after
  // the NMPC took over its torques differ from the LQR's.
  LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const Setpoint setpoint{s.setpoint_W};
  const StateEstimate e = EstimateOf(robot, s.initial);
  mpc.Reset();
  mpc.solver().InjectFault(InjectedFault::kFail, 1);
  const ControlOutput fallback = mpc.Compute(e, setpoint);
  ASSERT_EQ(fallback.law, ControlLaw::kLqr);
  EXPECT_LT((fallback.tau_rigid_body - lqr.Compute(e, setpoint).tau_rigid_body).norm(), 1e-12);
  const ControlOutput own = mpc.Compute(e, setpoint);
  ASSERT_EQ(own.law, ControlLaw::kMpc);
  EXPECT_GT((own.tau_rigid_body - lqr.Compute(e, setpoint).tau_rigid_body).norm(), 1e-6);
}

TEST(MpcController, TheSynchronousSolveKeepsWithinTheComputeBudget) {
  // On the wall clock the loop hands Compute what is left of the answer's deadline: with nothing left the
  // solve stops at once and the LQR answers; with time again the NMPC does; a negative budget is an error.
  RobotFile robot = Robot();
  MpcController mpc(robot);
  mpc.Reset();
  const Scenario s = Tilted(robot, 1.0);
  const Setpoint setpoint{s.setpoint_W};
  mpc.SetComputeBudget(0.0);
  EXPECT_EQ(mpc.Compute(EstimateOf(robot, s.initial), setpoint).law, ControlLaw::kLqr);
  ASSERT_EQ(mpc.records().size(), 1u);
  EXPECT_FALSE(mpc.records()[0].applied);
  EXPECT_EQ(mpc.records()[0].status, SolveStatus::kDeadline);
  EXPECT_EQ(mpc.records()[0].deadline, 0.0);
  EXPECT_EQ(mpc.records()[0].sample, 0);
  mpc.SetComputeBudget(std::numeric_limits<double>::infinity());
  EXPECT_EQ(mpc.Compute(EstimateOf(robot, s.initial), setpoint).law, ControlLaw::kMpc);
  // The record carries the sample and the limit the solve had: max_solve_time when the budget is larger.
  EXPECT_EQ(mpc.records()[1].sample, 1);
  EXPECT_EQ(mpc.records()[1].deadline, robot.control.mpc.solver.max_solve_time);
  EXPECT_LE(mpc.records()[1].solve_time, mpc.records()[1].deadline);
  EXPECT_THROW(mpc.SetComputeBudget(-1e-3), Error);
}

TEST(MpcController, ASynchronousSolveStoppedAfterAnIterationAnswersWithTheFirstTorqueOfItsPoint) {
  // With no time left a solve stops at its first iterate, and the one after it takes an iteration regardless
  // (NmpcSolver). Warm-started, that stopped point's first torque is the command; cold, it is not used.
  const RobotFile robot = Robot();
  RobotFile following = robot;
  following.control.mpc.schedule.stopped_solve = MpcParams::StoppedSolve::kPlan;
  const Scenario s = Tilted(robot, 1.0);
  const Setpoint setpoint{s.setpoint_W};
  const StateEstimate e = EstimateOf(robot, s.initial);
  // Cold (no Start): the LQR answers both, the second's point measured (its dynamics do not hold yet).
  MpcController cold(robot);
  cold.Reset();
  cold.SetComputeBudget(0.0);
  EXPECT_EQ(cold.Compute(e, setpoint).law, ControlLaw::kLqr);
  EXPECT_EQ(cold.Compute(e, setpoint).law, ControlLaw::kLqr);
  ASSERT_EQ(cold.solver().last().iterations, 1);
  ASSERT_TRUE(cold.solver().last().kept);
  EXPECT_FALSE(cold.solver().last().warm_started);
  EXPECT_GT(cold.records()[1].max_violation, 1e-8);
  // Warm from the start-up solve, beside the same controller with stopped_solve plan.
  MpcController mpc(robot), plan(following);
  std::vector<ControlOutput> out[2];
  for (MpcController* c : {&mpc, &plan}) {
    c->Reset();
    c->Start(e, setpoint);
    c->SetComputeBudget(0.0);
    for (int k = 0; k < 3; ++k) {
      out[c == &plan].push_back(c->Compute(e, setpoint));
      if (k == 1) {
        ASSERT_EQ(c->solver().last().status, SolveStatus::kDeadline);
        ASSERT_EQ(c->solver().last().iterations, 1);
        ASSERT_TRUE(c->solver().last().warm_started);
        if (c == &mpc) {
          EXPECT_EQ(out[0][1].tau_rigid_body, c->solver().last().u0());
        }
      }
      c->Prepare(std::numeric_limits<double>::infinity());
    }
  }
  EXPECT_EQ(out[0][0].law, ControlLaw::kPlan);  // stopped at its first iterate: the start-up solve's plan
  EXPECT_EQ(out[0][1].law, ControlLaw::kIterate);
  EXPECT_EQ(out[1][1].law, ControlLaw::kPlan);
  EXPECT_GT((out[0][1].tau_rigid_body - out[1][1].tau_rigid_body).norm(), 1e-9);
  EXPECT_FALSE(mpc.records()[1].applied);
  // The third stops at its first iterate again and follows the plan: the start-up solve's in both, the
  // stopped point was not made one.
  EXPECT_EQ(out[0][2].law, ControlLaw::kPlan);
  EXPECT_EQ(out[0][2].tau_rigid_body, out[1][2].tau_rigid_body);
}

TEST(MpcController, TheSynchronousModeFollowsTheLastAppliedPlanWhileItsSolvesAreNotUsable) {
  RobotFile robot = Robot();
  MpcController mpc(robot);
  mpc.Reset();
  const Scenario s = Tilted(robot, 1.0);
  const Setpoint setpoint{s.setpoint_W};
  const double T = robot.control.sample_period;
  const double inf = std::numeric_limits<double>::infinity();
  // A solve applied but no Prepare after it: no plan was made, so a failed solve next gets the LQR.
  const State<double> x0 = s.initial;
  ASSERT_EQ(mpc.Compute(EstimateOf(robot, x0), setpoint).law, ControlLaw::kMpc);
  mpc.solver().InjectFault(InjectedFault::kFail, 1);
  EXPECT_EQ(mpc.Compute(EstimateOf(robot, x0), setpoint).law, ControlLaw::kLqr);
  EXPECT_EQ(mpc.fallbacks(), 1);
  // With no time left in Prepare the plan is not made either.
  mpc.Reset();
  ASSERT_EQ(mpc.Compute(EstimateOf(robot, x0), setpoint).law, ControlLaw::kMpc);
  mpc.Prepare(0.0);
  mpc.solver().InjectFault(InjectedFault::kFail, 1);
  EXPECT_EQ(mpc.Compute(EstimateOf(robot, x0), setpoint).law, ControlLaw::kLqr);
  // Prepare with time: the applied solve's plan is followed, with its local feedback, by the samples whose
  // solves fail, until it is older than max_plan_age; then the LQR's, counted.
  mpc.Reset();
  const ControlOutput first = mpc.Compute(EstimateOf(robot, x0), setpoint);
  ASSERT_EQ(first.law, ControlLaw::kMpc);
  mpc.Prepare(inf);
  mpc.solver().InjectFault(InjectedFault::kFail, 1000);
  // The next state exactly on the plan: the plan's own torque (the local feedback sees no error).
  State<double> x = mpc.ocp().Integrate(x0, first.tau_rigid_body, T);
  ControlOutput out = mpc.Compute(EstimateOf(robot, x), setpoint);
  ASSERT_EQ(out.law, ControlLaw::kPlan);
  EXPECT_LT((out.tau_rigid_body - first.tau_rigid_body).norm(), 1e-9);
  int followed = 0;
  while (out.law == ControlLaw::kPlan && followed < 1000) {
    ++followed;
    mpc.Prepare(inf);  // nothing applied: the plan stays
    x = mpc.ocp().Integrate(x, out.tau_rigid_body, T);
    out = mpc.Compute(EstimateOf(robot, x), setpoint);
  }
  EXPECT_EQ(out.law, ControlLaw::kLqr);
  EXPECT_EQ(mpc.fallbacks(), 1);
  // Solved at t = 0, followed for the samples t = T .. max_plan_age.
  const int samples = static_cast<int>(std::floor(robot.control.mpc.schedule.max_plan_age / T + 1e-9));
  EXPECT_NEAR(followed, samples, 1) << "max_plan_age " << robot.control.mpc.schedule.max_plan_age << " s";
  for (std::size_t k = 1; k < mpc.records().size(); ++k) EXPECT_FALSE(mpc.records()[k].applied);
  // Another set point: the plan is not followed.
  mpc.solver().InjectFault(InjectedFault::kNone, 0);
  mpc.Reset();
  ASSERT_EQ(mpc.Compute(EstimateOf(robot, x0), setpoint).law, ControlLaw::kMpc);
  mpc.Prepare(inf);
  mpc.solver().InjectFault(InjectedFault::kFail, 1);
  const Setpoint moved{setpoint.p_pivot_W + Eigen::Vector2d(0.01, 0.0)};
  EXPECT_EQ(mpc.Compute(EstimateOf(robot, x0), moved).law, ControlLaw::kLqr);
}

TEST(MpcController, TheSynchronousModeSolvesFromTheStatePredictedForWhenItsCommandTakesEffect) {
  // With a command delay d the sample's command acts from d after its state, the previous command until
  // then: from the second sample on, the solve's node 0 is the state predicted for then.
  const RobotFile robot = Robot();
  const Scenario s = Tilted(robot, 1.0);
  const Setpoint setpoint{s.setpoint_W};
  const StateEstimate first = EstimateOf(robot, s.initial);
  State<double> x1 = s.initial;
  x1[6] += 0.05;  // rad/s, the second sample's tilt rate
  const StateEstimate second = EstimateOf(robot, x1);
  const double d = 0.0013;  // s
  MpcController mpc(robot);
  mpc.Reset();
  mpc.SetCommandDelay(d);
  mpc.Start(first, setpoint);
  const OptimalControlProblem& ocp = mpc.solver().ocp();
  auto node0 = [&] { return State<double>(mpc.solver().last().z.segment<kStateSize>(ocp.state_index(0))); };
  // The first sample: nothing acted before its command, so its solve starts from its own state.
  const ControlOutput out0 = mpc.Compute(first, setpoint);
  ASSERT_EQ(out0.law, ControlLaw::kMpc);
  EXPECT_EQ(node0(), s.initial);
  mpc.Prepare(std::numeric_limits<double>::infinity());
  const ControlOutput out1 = mpc.Compute(second, setpoint);
  ASSERT_EQ(out1.law, ControlLaw::kMpc);
  const State<double> predicted = ocp.Integrate(x1, out0.tau_rigid_body, d);
  EXPECT_LT((node0() - predicted).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT((predicted - x1).cwiseAbs().maxCoeff(), 1e-5);  // the prediction moved the state
  // The command is the solve's first torque, and with the delay at 0 the solve starts from the state itself.
  EXPECT_EQ(out1.tau_rigid_body, mpc.solver().last().u0());
  mpc.SetCommandDelay(0.0);
  mpc.Prepare(std::numeric_limits<double>::infinity());
  mpc.Compute(second, setpoint);
  EXPECT_EQ(node0(), x1);
  // A delay is a time in [0, T].
  EXPECT_THROW(mpc.SetCommandDelay(-1e-4), Error);
  EXPECT_THROW(mpc.SetCommandDelay(std::nan("")), Error);
  EXPECT_THROW(mpc.SetCommandDelay(robot.control.sample_period * 1.01), Error);
  EXPECT_NO_THROW(mpc.SetCommandDelay(robot.control.sample_period));
}

// The controller as it is, except that it is never told the command delay (it solves from the state itself).
class DelayUnaware final : public Controller {
 public:
  explicit DelayUnaware(Controller& inner) : inner_(inner) {}
  std::string Name() const override { return inner_.Name(); }
  void Reset() override { inner_.Reset(); }
  void Start(const StateEstimate& e, const Setpoint& s) override { inner_.Start(e, s); }
  ControlOutput Compute(const StateEstimate& e, const Setpoint& s) override { return inner_.Compute(e, s); }
  void Prepare(double available_s) override { inner_.Prepare(available_s); }

 private:
  Controller& inner_;
};

TEST(MpcController, WithAOneSampleCommandDelayTheSynchronousModeKeepsTheEdgeOnlyByPredicting) {
  // The edge's catch (the pivot's peak 0.2-0.25 s in) with each command applied a sample after its state
  // (control.computation_delay 1): the loop tells the controller, which solves from the predicted state and
  // keeps the pivot inside; solving from the state itself, the pivot overshoots the edge by millimetres.
  RobotFile robot = Robot();
  robot.control.computation_delay = 1;
  Scenario s = LoadScenario(SCARA_SOURCE_DIR "/experiments/scenarios/edge_setpoint.yaml", robot);
  s.duration = 0.4;
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  MpcController predicting(robot);
  const ClosedLoopResult with = RunClosedLoop(robot, ScenarioPlant(s, robot.plant), s, predicting, fc);
  MpcController inner(robot);
  DelayUnaware unaware(inner);
  const ClosedLoopResult without = RunClosedLoop(robot, ScenarioPlant(s, robot.plant), s, unaware, fc);
  EXPECT_FALSE(with.summary.fell);
  EXPECT_FALSE(without.summary.fell);
  EXPECT_EQ(predicting.fallbacks(), 0);
  EXPECT_EQ(with.summary.max_workspace_violation, 0.0);
  EXPECT_GT(without.summary.max_workspace_violation, 5e-4) << "m";
}

TEST(MpcController, StartSolvesForTheStartUpStateSoThatTheFirstSampleIsTheNmpcs) {
  // On a robot the loop hands Start the state before the first sample (nothing moves until that sample's
  // command): the unhurried solve of that state, which a reference solver repeats.
  RobotFile robot = Robot();
  const Scenario s = Tilted(robot, 1.0);
  const Setpoint setpoint{s.setpoint_W};
  const StateEstimate start = EstimateOf(robot, s.initial);
  const double inf = std::numeric_limits<double>::infinity();
  const OptimalControlProblem reference_ocp(robot.model, robot.workspace, robot.control.mpc.problem);
  NmpcSolver reference(reference_ocp, robot.control.mpc.solver);
  ASSERT_TRUE(Usable(reference.SolveUnhurried(s.initial, setpoint.p_pivot_W).status));
  const Eigen::Vector2d u0 = reference.last().u0();
  // A controller in `mode`, Reset and Started.
  auto started = [&](MpcParams::Mode mode) {
    robot.control.mpc.schedule.mode = mode;
    auto mpc = std::make_unique<MpcController>(robot);
    mpc->Reset();
    mpc->Start(start, setpoint);
    return mpc;
  };
  {
    // Synchronous: the first sample's solve is warm, from it, and converged at once; a first solve that
    // fails follows its plan (at the start-up state, its own first torque), not for another set point.
    const auto owned = started(MpcParams::Mode::kSynchronous);
    MpcController& mpc = *owned;
    EXPECT_TRUE(mpc.records().empty());  // not a sample's solve
    EXPECT_EQ(mpc.Compute(start, setpoint).law, ControlLaw::kMpc);
    ASSERT_EQ(mpc.records().size(), 1u);
    EXPECT_TRUE(mpc.records()[0].warm_started);
    EXPECT_LE(mpc.records()[0].iterations, 2);
    EXPECT_THROW(mpc.Start(start, setpoint), Error);  // after a sample
    mpc.Reset();
    mpc.Start(start, setpoint);
    mpc.solver().InjectFault(InjectedFault::kFail, 1);
    const ControlOutput followed = mpc.Compute(start, setpoint);
    EXPECT_EQ(followed.law, ControlLaw::kPlan);
    EXPECT_LT((followed.tau_rigid_body - u0).norm(), 1e-9);
    EXPECT_EQ(mpc.fallbacks(), 0);
    mpc.Reset();
    mpc.Start(start, setpoint);
    mpc.solver().InjectFault(InjectedFault::kFail, 1);
    EXPECT_EQ(mpc.Compute(start, Setpoint{setpoint.p_pivot_W + Eigen::Vector2d(0.01, 0.0)}).law, ControlLaw::kLqr);
    // Without Start the first failed solve has no plan to follow.
    mpc.Reset();
    mpc.solver().InjectFault(InjectedFault::kFail, 1);
    EXPECT_EQ(mpc.Compute(start, setpoint).law, ControlLaw::kLqr);
  }
  {
    // Pipelined: the first sample is answered with it (its state is the start-up state: the first torque),
    // and the solve for the second sample goes on from it, one sample later.
    const auto owned = started(MpcParams::Mode::kPipelined);
    MpcController& mpc = *owned;
    const ControlOutput first = mpc.Compute(start, setpoint);
    EXPECT_EQ(first.law, ControlLaw::kMpc);
    EXPECT_LT((first.tau_rigid_body - u0).norm(), 1e-9);
    EXPECT_EQ(mpc.fallbacks(), 0);
    mpc.Prepare(inf);
    ASSERT_EQ(mpc.records().size(), 1u);
    EXPECT_TRUE(mpc.records()[0].applied);
    EXPECT_TRUE(mpc.records()[0].warm_started);
    EXPECT_EQ(mpc.solver().last().prepared, robot.control.mpc.schedule.prepare_next_solve);
  }
  {
    // Asynchronous: its plan serves from the first sample until the first solve's plan takes over.
    const auto owned = started(MpcParams::Mode::kAsynchronous);
    MpcController& mpc = *owned;
    const ControlOutput first = mpc.Compute(start, setpoint);
    EXPECT_EQ(first.law, ControlLaw::kPlan);
    EXPECT_LT((first.tau_rigid_body - u0).norm(), 1e-9);
    ASSERT_EQ(mpc.records().size(), 1u);
    EXPECT_TRUE(mpc.records()[0].warm_started);
    EXPECT_EQ(mpc.fallbacks(), 0);
  }
}

TEST(MpcController, PipelinedModeAnswersWithThePlanPreparedForThePredictedState) {
  RobotFile robot = Robot();
  robot.control.mpc.schedule.mode = MpcParams::Mode::kPipelined;
  MpcController mpc(robot);
  mpc.Reset();
  const Scenario s = Tilted(robot, 1.0);
  const Setpoint setpoint{s.setpoint_W};
  const double T = robot.control.sample_period;
  // Nothing prepared yet: the first sample is the LQR's.
  const State<double> x0 = s.initial;
  const ControlOutput first = mpc.Compute(EstimateOf(robot, x0), setpoint);
  EXPECT_EQ(first.law, ControlLaw::kLqr);
  EXPECT_TRUE(mpc.records().empty());
  mpc.Prepare(std::numeric_limits<double>::infinity());
  ASSERT_EQ(mpc.records().size(), 1u);
  ASSERT_TRUE(mpc.records()[0].applied);
  // The solve was for the state predicted one sample ahead under the first command; an estimate that is
  // exactly that state gets the solve's first torque (the local feedback sees no error).
  const State<double> x1 = mpc.ocp().Integrate(x0, first.tau_rigid_body, T);
  const OptimalControlProblem reference_ocp(robot.model, robot.workspace, robot.control.mpc.problem);
  NmpcSolver reference(reference_ocp, robot.control.mpc.solver);
  const NmpcSolution& expected = reference.Solve(x1, setpoint.p_pivot_W, 0.0);
  ASSERT_TRUE(Usable(expected.status));
  const ControlOutput second = mpc.Compute(EstimateOf(robot, x1), setpoint);
  EXPECT_EQ(second.law, ControlLaw::kMpc);
  EXPECT_LT((second.tau_rigid_body - expected.u0()).norm(), 1e-9);
  const State<double> x2 = mpc.ocp().Integrate(x1, second.tau_rigid_body, T);
  // No time to prepare: the solve misses its deadline, and the next samples follow the plan that served the
  // second sample, with its local feedback, until it is older than max_plan_age; then the LQR's, counted.
  mpc.Prepare(0.0);
  EXPECT_EQ(mpc.records().back().status, SolveStatus::kDeadline);
  const long fallbacks = mpc.fallbacks();
  int followed = 0;
  State<double> x = x2;
  ControlOutput out = mpc.Compute(EstimateOf(robot, x), setpoint);
  while (out.law == ControlLaw::kPlan && followed < 1000) {
    ++followed;
    x = mpc.ocp().Integrate(x, out.tau_rigid_body, T);
    out = mpc.Compute(EstimateOf(robot, x), setpoint);  // no Prepare in between: nothing new was solved
  }
  EXPECT_EQ(out.law, ControlLaw::kLqr);
  EXPECT_EQ(mpc.fallbacks(), fallbacks + 1);
  // The plan was solved from the state of the first sample's prediction (t = T) and served from t = T; it is
  // followed for the samples t = 2T .. T + max_plan_age.
  const int samples = static_cast<int>(std::floor(robot.control.mpc.schedule.max_plan_age / T + 1e-9));
  EXPECT_NEAR(followed, samples, 1) << "max_plan_age " << robot.control.mpc.schedule.max_plan_age << " s";
  // Another set point: the old plan is not followed.
  mpc.Reset();
  mpc.Compute(EstimateOf(robot, x0), setpoint);
  mpc.Prepare(std::numeric_limits<double>::infinity());
  ASSERT_EQ(mpc.Compute(EstimateOf(robot, x1), setpoint).law, ControlLaw::kMpc);
  const Setpoint moved{setpoint.p_pivot_W + Eigen::Vector2d(0.01, 0.0)};
  EXPECT_EQ(mpc.Compute(EstimateOf(robot, x2), moved).law, ControlLaw::kLqr);
}

TEST(MpcController, APipelinedSolveStoppedAfterAnIterationAnswersTheNextSampleWithThePlanOfItsPoint) {
  // With no time to prepare, the solve stops at its first iterate and the one after it takes an iteration
  // regardless (NmpcSolver): warm-started, the plan of the point it stopped at answers the next sample (law
  // iterate) and is not made the plan followed; with stopped_solve plan that sample follows the last plan.
  RobotFile robot = Robot();
  robot.control.mpc.schedule.mode = MpcParams::Mode::kPipelined;
  RobotFile following = robot;
  following.control.mpc.schedule.stopped_solve = MpcParams::StoppedSolve::kPlan;
  const Scenario s = Tilted(robot, 1.0);
  const Setpoint setpoint{s.setpoint_W};
  const StateEstimate e = EstimateOf(robot, s.initial);
  MpcController mpc(robot), plan(following);
  std::vector<ControlOutput> out[2];
  for (MpcController* c : {&mpc, &plan}) {
    c->Reset();
    c->Start(e, setpoint);
    for (int k = 0; k < 4; ++k) {
      out[c == &plan].push_back(c->Compute(e, setpoint));
      c->Prepare(0.0);
      if (k == 1) {
        ASSERT_EQ(c->solver().last().status, SolveStatus::kDeadline);
        ASSERT_EQ(c->solver().last().iterations, 1);
        ASSERT_TRUE(c->solver().last().warm_started);
      }
    }
  }
  const ControlLaw expected[2][4] = {
      {ControlLaw::kMpc, ControlLaw::kPlan, ControlLaw::kIterate, ControlLaw::kPlan},
      {ControlLaw::kMpc, ControlLaw::kPlan, ControlLaw::kPlan, ControlLaw::kPlan}};
  for (int v = 0; v < 2; ++v) {
    for (int k = 0; k < 4; ++k)
      EXPECT_EQ(out[v][k].law, expected[v][k]) << "variant " << v << ", sample " << k;
  }
  EXPECT_GT((out[0][2].tau_rigid_body - out[1][2].tau_rigid_body).norm(), 1e-9);
  // The fourth sample follows the start-up solve's plan in both: the stopped point's was not made it.
  EXPECT_EQ(out[0][3].tau_rigid_body, out[1][3].tau_rigid_body);
}

TEST(MpcController, PipelinedModeBringsThePendulumUpOnTheFullPlant) {
  RobotFile robot = Robot();
  robot.control.mpc.schedule.mode = MpcParams::Mode::kPipelined;
  MpcController mpc(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  // 1.5 s from a 0.05 / -0.04 rad tilt: the recovery itself (the pivot's return to the set point takes
  // longer; the synchronous mode's test balances the whole way).
  const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 1.5), mpc, fc);
  EXPECT_FALSE(r.summary.fell);
  EXPECT_EQ(mpc.fallbacks(), 0);  // the first sample is the start-up solve's
  EXPECT_EQ(r.summary.max_workspace_violation, 0.0);
  EXPECT_EQ(mpc.records().size(), r.log.size() - 1);  // one solve after each sample but the last
  // Each solve is recorded against the sample whose estimate it carried ahead: the one before it served.
  for (std::size_t k = 0; k < mpc.records().size(); ++k)
    ASSERT_EQ(mpc.records()[k].sample, static_cast<long>(k));
  for (std::size_t k = 0; k < r.log.size(); ++k) ASSERT_EQ(r.log[k].law, ControlLaw::kMpc) << "sample " << k;
  double late_tilt = 0;  // rad, the largest tilt over the last 0.5 s
  for (const LogRow& row : r.log) {
    if (row.t >= 1.0) late_tilt = std::max(late_tilt, row.x_true.segment<2>(2).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(late_tilt, 0.01);
}

TEST(MpcController, AsynchronousModeAppliesTheNewestPlanWithLocalFeedback) {
  RobotFile robot = Robot();
  robot.control.mpc.schedule.mode = MpcParams::Mode::kAsynchronous;
  robot.control.mpc.schedule.solver_period = 0.01;  // 5 samples
  MpcController mpc(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  const ClosedLoopResult r = RunClosedLoop(robot, robot.plant, Tilted(robot, 4.0), mpc, fc);
  EXPECT_TRUE(r.summary.balanced) << "final pivot error " << r.summary.final_pivot_error;
  // One solve per solver period; the control loop still ran every sample, each following a plan: until the
  // first solve's took over (one solver period) the start-up solve's.
  EXPECT_EQ(mpc.records().size(), (r.log.size() + 4) / 5);
  for (std::size_t k = 0; k < mpc.records().size(); ++k) {  // started by every fifth sample
    ASSERT_EQ(mpc.records()[k].sample, static_cast<long>(5 * k));
  }
  EXPECT_EQ(mpc.fallbacks(), 0);
  for (std::size_t k = 0; k < r.log.size(); ++k) ASSERT_EQ(r.log[k].law, ControlLaw::kPlan) << "sample " << k;
  // The first solve's plan, solved from the state predicted along the start-up plan, takes over at sample 5:
  // the torque there is not the start-up plan's continued (the plans differ by the solve's new information).
  EXPECT_GT((r.log[5].tau_rigid_body - r.log[4].tau_rigid_body).norm(), 0.0);
  // Between solves the torque changes every sample (the plan at the current time plus local feedback).
  EXPECT_GT((r.log[101].tau - r.log[102].tau).norm(), 1e-9);
}

// summary.json of an asynchronous run has every field and value of the reference file tests/data/ holds
// for `run --controller mpc --mpc-mode asynchronous --scenario experiments/scenarios/tilt_recovery.yaml
// --duration 1` (tests/data/, json_fixture.h): the solves' counts, iterations and plan ages are those of
// simulated time, the solve times are wall clock and not compared.
TEST(MpcController, AsynchronousSummaryKeepsTheFieldsAndValuesOfTheFixture) {
  RobotFile robot = testing::DefaultRobot();
  robot.control.mpc.schedule.mode = MpcParams::Mode::kAsynchronous;
  MpcController mpc(robot);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  Scenario s = LoadScenario(SCARA_SOURCE_DIR "/experiments/scenarios/tilt_recovery.yaml", robot);
  s.name = "experiments/scenarios/tilt_recovery.yaml";
  s.duration = 1;
  std::ostringstream out;
  WriteJson(out, ToJson(RunClosedLoop(robot, robot.plant, s, mpc, fc).summary));
  testing::ExpectSameFields(testing::ReadFixture("summary_mpc_asynchronous.json"), Json::parse(out.str()),
                            "summary");
}

}  // namespace
}  // namespace scara
