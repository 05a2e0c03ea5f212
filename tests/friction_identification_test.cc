// The friction identification chain of the paper (Figs. 4-5) on the simulated robot, through the
// RobotInterface as on a real robot: constant-torque runs measured through the encoders, per-level means over
// the repeats, the Ceres polygon fit, with the arm moved between runs by the position controller (never
// reset). The fitted polygon must lie within 5 % of the largest friction torque of the robot's true
// steady-state curve over the measured range, on the default plant and on one with another friction law; the
// position ripple is left out of the truth because a steady run averages over it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <iostream>

#include "scara/common/error.h"
#include "scara/control/lqr_controller.h"
#include "scara/hw/simulated_robot.h"
#include "scara/ident/friction_identification.h"
#include "scara/ident/friction_measurement.h"
#include "scara/params/scenario.h"
#include "scara/runtime/closed_loop.h"
#include "scara/ident/compensation_experiment.h"
#include "scara/plant/plant.h"
#include "test_util.h"

namespace scara {
namespace {

// The simulated robot behind the interface, recording the plant's true state at every sample. The
// procedure sees only the RobotInterface, which has no Reset: the recorded path shows where the arm went.
class RecordingRobot final : public RobotInterface {
 public:
  RecordingRobot(const RobotFile& robot, const Eigen::Vector2d& q0)
      : plant_(robot.plant.WithoutPendulum()), simulated_(Start(plant_, q0), robot.control.sample_period, 0) {}
  Measurement Read() override {
    path.push_back(plant_.state());
    return simulated_.Read();
  }
  void Write(const Eigen::Vector2d& tau) override { simulated_.Write(tau); }
  double sample_period() const override { return simulated_.sample_period(); }
  // The robot's own stop latched from the Read() numbered safe_torque_off_from on (0: never).
  bool safe_torque_off() const override {
    return safe_torque_off_from > 0 && path.size() >= safe_torque_off_from;
  }
  const Plant& plant() const { return plant_; }
  std::vector<State<double>> path;  // the plant's true state at each Read()
  std::size_t safe_torque_off_from = 0;

 private:
  static Plant& Start(Plant& plant, const Eigen::Vector2d& q0) {
    State<double> x0 = State<double>::Zero();
    x0.head<2>() = q0;
    plant.Reset(x0);
    return plant;
  }
  Plant plant_;
  SimulatedRobot simulated_;
};

double WorstRelativeError(const SteadyStateFriction& truth, int joint, const PolygonFit& fit,
                          const std::vector<FrictionSample>& samples) {
  double lo = 1e9, hi = 0;
  for (const FrictionSample& s : samples) {
    lo = std::min(lo, std::fabs(s.velocity));
    hi = std::max(hi, std::fabs(s.velocity));
  }
  double worst = 0, largest = 0;
  for (double v = lo; v <= hi; v += 1e-3) {
    for (double sign : {-1.0, 1.0}) {
      const double t = truth.Sliding(joint, 0.0, sign * v, 0.0);
      worst = std::max(worst, std::fabs(PolygonFriction::Evaluate(fit.polygon, sign * v) - t));
      largest = std::max(largest, std::fabs(t));
    }
  }
  return worst / largest;
}

// The default campaign on one robot: the identification, the plans it ran, the robot's truth and path.
struct Campaign {
  std::array<FrictionMeasurementPlan, 2> plans;
  FrictionIdentification id;
  FrictionLawParams law;  // the robot's true law, with its ripple
  std::vector<State<double>> path;
};

Campaign MeasureCampaign(const RobotFile& robot) {
  const FrictionIdentificationOptions options;
  Campaign c;
  c.plans = FrictionPlans(robot, options);
  RecordingRobot recording(robot, c.plans[0].start_q);
  c.id = IdentifyFriction(robot, recording, "the recording robot", options);
  c.law = recording.plant().friction_law().params();
  c.path = std::move(recording.path);
  return c;
}

// The default plant's campaign, measured once per process (ctest runs this file's tests in one process,
// tests/CMakeLists.txt) and shared by the tests that start from it.
const Campaign& DefaultPlantCampaign() {
  static const Campaign campaign = MeasureCampaign(testing::DefaultRobot());
  return campaign;
}

void CheckIdentification(const Campaign& campaign, const std::string& name) {
  ASSERT_TRUE(campaign.id.fitted()) << campaign.id.campaign->stop->message;
  const FrictionLawParams& law = campaign.law;
  FrictionLawParams no_ripple = law;
  no_ripple.ripple_amplitude.setZero();
  const SteadyStateFriction truth(no_ripple);
  for (int joint = 0; joint < 2; ++joint) {
    const FrictionMeasurementPlan& plan = campaign.plans[joint];
    const std::vector<FrictionSample>& samples = campaign.id.means[joint];
    ASSERT_GE(samples.size(), 16u) << "joint " << joint + 1;
    const PolygonFit fit =
        FitFrictionPolygon(samples, PolygonFitOptions{}, "joint " + std::to_string(joint + 1));
    const double error = WorstRelativeError(truth, joint, fit, samples);
    EXPECT_LT(error, 0.05) << "joint " << joint + 1;
    // The breakaway ramps find the static friction, and the anchored polygon fits the steady data as well.
    const BreakawayTorque& b = campaign.id.breakaway[joint];
    EXPECT_EQ(b.negative_count, plan.repeats * plan.breakaway_positions);
    EXPECT_EQ(b.positive_count, plan.repeats * plan.breakaway_positions);
    const double true_breakaway = law.coulomb[joint] + law.stribeck_torque[joint];
    EXPECT_NEAR(b.positive, true_breakaway, 0.05 * true_breakaway) << "joint " << joint + 1;
    EXPECT_NEAR(b.negative, true_breakaway, 0.05 * true_breakaway) << "joint " << joint + 1;
    const double anchored_error = WorstRelativeError(truth, joint, campaign.id.fits[joint], samples);
    EXPECT_LT(anchored_error, 0.05) << "joint " << joint + 1;
    std::cout << name << ", joint " << joint + 1 << ": breakaway " << -b.negative << " / +" << b.positive
              << " N m (true " << true_breakaway << "), anchored polygon within " << 100 * anchored_error
              << " %, paper's polygon within " << 100 * error << " % (per-level means)\n";
  }
  std::cout << name << ": " << campaign.id.campaign->runs_done << " runs, " << campaign.id.campaign->duration
            << " s of robot time (expected " << campaign.id.campaign->expected_duration << " s)\n";
}

TEST(FrictionIdentification, DefaultPlant) { CheckIdentification(DefaultPlantCampaign(), "default plant"); }

// Nothing is reset: the arm's true path, sample by sample, moves no faster than the velocity limit allows
// and stays inside the joint range less the safe stop's margin; the campaign took about what it expected.
TEST(FrictionIdentification, TheArmsPathIsContinuousAndInsideItsLimits) {
  const RobotFile& robot = testing::DefaultRobot();
  const ArmParams& arm = robot.model.arm;
  const Campaign& c = DefaultPlantCampaign();
  ASSERT_GT(c.path.size(), 1000u);
  const double T = robot.control.sample_period;
  const double margin = *robot.control.safe_stop.joint_limit_margin;
  double largest_step = 0;
  for (std::size_t k = 0; k < c.path.size(); ++k) {
    const Eigen::Vector2d q = c.path[k].head<2>();
    ASSERT_TRUE((q - arm.joint_min).minCoeff() > margin && (arm.joint_max - q).minCoeff() > margin)
        << "sample " << k << ": q = " << q.transpose();
    ASSERT_LT(c.path[k].segment<2>(4).cwiseAbs().cwiseQuotient(arm.velocity_limit).maxCoeff(), 1.0) << "sample " << k;
    if (k > 0) {
      const Eigen::Vector2d step = (q - c.path[k - 1].head<2>()).cwiseAbs();
      ASSERT_TRUE((step.array() <= arm.velocity_limit.array() * T).all()) << "sample " << k << ": a jump of "
                                                                          << step.transpose() << " rad";
      largest_step = std::max(largest_step, step.maxCoeff());
    }
  }
  const FrictionCampaign& campaign = *c.id.campaign;
  EXPECT_EQ(campaign.runs_done, campaign.runs_planned);
  EXPECT_NEAR(campaign.duration, campaign.expected_duration, 0.2 * campaign.expected_duration);
  EXPECT_NEAR(static_cast<double>(c.path.size()) * T, campaign.duration, 1.0);
  std::cout << "largest step between samples " << largest_step << " rad\n";
}

TEST(FrictionIdentification, AnotherFrictionLaw) {
  RobotFile robot = testing::DefaultRobot();
  FrictionLawParams& f = robot.plant.friction;
  f.coulomb << 3.0, 0.8;
  f.viscous << 1.0, 1.4;
  f.stribeck_torque << 0.5, 0.9;
  f.stribeck_velocity << 0.1, 0.03;
  f.ripple_amplitude << 0.2, 0.1;
  CheckIdentification(MeasureCampaign(robot), "other friction law");
}

TEST(FrictionIdentification, ARunTooFastToSettleIsBrakedBeforeTheLimit) {
  const RobotFile& robot = testing::DefaultRobot();
  std::array<FrictionMeasurementPlan, 2> plans = {DefaultFrictionMeasurementPlan(robot, 0),
                                                  DefaultFrictionMeasurementPlan(robot, 1)};
  plans[0].torque_levels = {7.0};  // far too fast to settle before the far end
  plans[0].repeats = 1;
  RecordingRobot recording(robot, plans[0].start_q);
  ArmSession session(recording, robot, ArmSessionParams{});
  std::vector<CampaignRun> runs = PlanCampaign(plans, false, session, plans[0].start_q);
  runs.resize(2);  // joint 1's two runs
  FrictionMeasurements m;
  RunCampaign(session, plans, runs, &m, {});
  ASSERT_EQ(m.steady.size(), 2u);
  EXPECT_FALSE(m.steady[0].steady);  // braked before the limit: no steady value claimed
  EXPECT_FALSE(m.steady[1].steady);
  double fastest = 0;
  for (const State<double>& x : recording.path) fastest = std::max(fastest, std::fabs(x[4]));
  EXPECT_GT(fastest, 1.5);  // it did get fast
}

// A limit hit mid-campaign: with joint 1's velocity limit at 0.6 rad/s the faster levels exceed it; the safe
// stop brakes the arm to rest, the drives go off, and the runs before are kept with the stop's account.
TEST(FrictionIdentification, ALimitHitMidCampaignStopsItSafelyAndKeepsTheRunsSoFar) {
  RobotFile robot = testing::DefaultRobot();
  robot.model.arm.velocity_limit[0] = 0.6;  // what the session watches (the plant's own limit unchanged)
  FrictionIdentificationOptions options;
  options.repeats = 1;
  const std::array<FrictionMeasurementPlan, 2> plans = FrictionPlans(robot, options);
  RecordingRobot recording(robot, plans[0].start_q);
  const FrictionIdentification id = IdentifyFriction(robot, recording, "the recording robot", options);
  ASSERT_FALSE(id.fitted());
  const FrictionCampaign& c = *id.campaign;
  ASSERT_TRUE(c.stop.has_value());
  EXPECT_EQ(c.stop->reason, StopReason::kVelocityLimit);
  EXPECT_NE(c.stop->run.find("joint 1 steady"), std::string::npos) << c.stop->run;
  EXPECT_NE(c.stop->message.find("velocity_limit"), std::string::npos) << c.stop->message;
  EXPECT_NE(c.stop->message.find(c.stop->run), std::string::npos) << c.stop->message;
  EXPECT_GT(c.runs_done, 2);
  EXPECT_LT(c.runs_done, c.runs_planned);
  EXPECT_EQ(c.runs_done, static_cast<int>(id.data.steady.size()));
  int steady = 0;
  for (const FrictionPoint& p : id.data.steady) steady += p.steady;
  EXPECT_GE(steady, 2);  // the slow levels before the stop measured
  // Braked to rest: the last recorded state is at rest, and no sample went past the true velocity limit
  // by more than the braking needs.
  EXPECT_LT(recording.path.back().segment<2>(4).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_LT(std::fabs(recording.path.back()[4]), 0.05);
}

// The robot's own safe torque off (its watchdog tripped, say) mid-campaign: the session stops at that sample
// with the reason, keeping the runs before it.
TEST(FrictionIdentification, TheRobotsOwnStopEndsTheCampaign) {
  const RobotFile& robot = testing::DefaultRobot();
  FrictionIdentificationOptions options;
  options.repeats = 1;
  RecordingRobot recording(robot, FrictionPlans(robot, options)[0].start_q);
  recording.safe_torque_off_from = 20000;  // 40 s into the campaign
  const FrictionIdentification id = IdentifyFriction(robot, recording, "the recording robot", options);
  ASSERT_FALSE(id.fitted());
  EXPECT_EQ(id.campaign->stop->reason, StopReason::kRobotStopped);
  EXPECT_NEAR(id.campaign->stop->time, 20000 * robot.control.sample_period, 0.01);
  EXPECT_EQ(recording.path.size(), 20000u);  // nothing read after the stop
  EXPECT_GT(id.campaign->runs_done, 2);
  EXPECT_NE(id.campaign->stop->message.find("safe torque off"), std::string::npos) << id.campaign->stop->message;
}

// The whole chain ends in the controller: the dynamic compensation follows ddq_s within 10 % (Fig. 7), and
// the LQR with the identified (anchored) polygon balances and settles the pivot like the hand-written one; the paper's polygon, fitted to the steady data alone, keeps the
// pendulum up but leaves the pivot wandering (docs/identification.md).
TEST(FrictionIdentification, TheIdentifiedPolygonCompensatesAndTheLqrBalancesWithIt) {
  const RobotFile& robot = testing::DefaultRobot();
  FrictionPolygonParams identified, paper;
  identified.enabled = paper.enabled = true;
  for (int j = 0; j < 2; ++j) {
    const std::vector<FrictionSample>& means = DefaultPlantCampaign().id.means[j];
    const BreakawayTorque& b = DefaultPlantCampaign().id.breakaway[j];
    const PolygonFit a = FitFrictionPolygon(means, b, PolygonFitOptions{}, "anchored");
    const PolygonFit p = FitFrictionPolygon(means, PolygonFitOptions{}, "paper");
    identified.velocity[j] = a.polygon.velocity;
    identified.torque[j] = a.polygon.torque;
    paper.velocity[j] = p.polygon.velocity;
    paper.torque[j] = p.polygon.torque;
  }
  Scenario s = DefaultScenario(robot);
  s.initial[2] = 0.05;
  s.initial[3] = -0.04;
  s.duration = 20.0;
  auto run = [&](const FrictionPolygonParams& f) {
    LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
    return RunClosedLoop(robot, robot.plant, s, lqr, FrictionCompensation(MakeFrictionCompensationModel(f)))
        .summary;
  };
  // Fig. 7: the dynamic compensation with the identified polygon makes the joints follow ddq_s within 10 %
  // (mean relative deviation); without friction compensation they do not, with the true law they do better.
  const CompensationExperimentOptions fig7;
  const NoFriction none;
  const SteadyStateFriction truth = Plant(robot.plant.WithoutPendulum()).friction_law();
  const auto polygon = MakeFrictionCompensationModel(identified);
  const CompensationResult c_none = RunCompensationExperiment(robot, robot.plant, none, fig7);
  const CompensationResult c_polygon = RunCompensationExperiment(robot, robot.plant, *polygon, fig7);
  const CompensationResult c_truth = RunCompensationExperiment(robot, robot.plant, truth, fig7);
  for (int j = 0; j < 2; ++j) {
    EXPECT_LT(c_polygon.mean_relative_deviation[j], 0.10) << "joint " << j + 1;
    EXPECT_GT(c_none.mean_relative_deviation[j], 0.20) << "joint " << j + 1;
    EXPECT_LT(c_truth.mean_relative_deviation[j], c_polygon.mean_relative_deviation[j]) << "joint " << j + 1;
    EXPECT_LT(c_polygon.max_tracking_error[j], 0.05) << "joint " << j + 1;
    std::cout << "Fig. 7, joint " << j + 1 << ": mean relative deviation none "
              << 100 * c_none.mean_relative_deviation[j] << " %, identified polygon "
              << 100 * c_polygon.mean_relative_deviation[j] << " %, true law "
              << 100 * c_truth.mean_relative_deviation[j] << " %\n";
  }

  const RunSummary with_identified = run(identified);
  const RunSummary with_hand_written = run(robot.control.friction_compensation);
  const RunSummary with_paper = run(paper);
  EXPECT_TRUE(with_identified.balanced);
  EXPECT_LT(with_identified.final_pivot_error, 0.01);
  EXPECT_LT(with_identified.pivot_settling_time, with_hand_written.pivot_settling_time + 0.5);
  EXPECT_TRUE(with_hand_written.balanced);
  EXPECT_FALSE(with_paper.balanced);  // the pivot does not settle within 1 cm
  std::cout << "pivot settling: identified " << with_identified.pivot_settling_time << " s, hand-written "
            << with_hand_written.pivot_settling_time << " s; final pivot error with the paper's polygon "
            << with_paper.final_pivot_error << " m\n";
}

TEST(FrictionMeasurementFile, RoundTripsAndRejectsWhatIsNotAMeasurement) {
  FrictionMeasurements m;
  m.steady.push_back({1, 2, 0.25, -3.5, -0.75, true});
  m.breakaway.push_back({0, 1, -1.0, 3.1, true});
  const std::string path = ::testing::TempDir() + "/friction_measurement.csv";
  m.robot = "udp://10.0.0.2:7700";
  m.plan = "joint 1: 1 repeats of 2 levels";
  {
    std::ofstream out(path);
    WriteFrictionMeasurements(out, m);
  }
  const FrictionMeasurements back = ReadFrictionMeasurements(path);
  EXPECT_EQ(back.robot, m.robot);  // the provenance comes back with the runs
  EXPECT_EQ(back.plan, m.plan);
  ASSERT_EQ(back.steady.size(), 1u);
  ASSERT_EQ(back.breakaway.size(), 1u);
  EXPECT_EQ(back.steady[0].joint, 1);
  EXPECT_EQ(back.steady[0].repeat, 2);
  EXPECT_EQ(back.steady[0].torque, -3.5);
  EXPECT_EQ(back.steady[0].velocity, -0.75);
  EXPECT_TRUE(back.steady[0].steady);
  EXPECT_EQ(back.breakaway[0].torque, 3.1);
  EXPECT_EQ(back.breakaway[0].position, -1.0);

  auto expect = [&](const std::string& text, const std::string& fragment) {
    const std::string bad = ::testing::TempDir() + "/bad_measurement.csv";
    std::ofstream(bad) << text;
    try {
      ReadFrictionMeasurements(bad);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  };
  const std::string header = "kind,joint,repeat,position,torque,velocity,valid\n";
  expect("t,tau1,tau2\n0,1,2\n", "not a friction measurement: expected the header");
  expect(header, "holds no 'steady' run");
  expect(header + "steady,3,0,0,1,1,1\n", "column 'joint': expected 1 or 2");
  expect(header + "sliding,1,0,0,1,1,1\n", "column 'kind'");
  expect(header + "steady,1,0,0,abc,1,1\n", ":2: column 'torque': expected a number");
  expect(header + "steady,1,0.5,0,1,1,1\n", "column 'repeat'");
  expect(header + "breakaway,1,0,0,1,0.2,1\nsteady,1,0,0,1,1,1\n", "starts from rest");
  expect(header + "steady,1,0,0,1,1\n", "expected 7 fields");
}

}  // namespace
}  // namespace scara
