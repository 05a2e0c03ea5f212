// The results' JSON (report/json.h), against reference files in tests/data/ (json_fixture.h) that fix the
// field names and values of these runs:
//   run --controller lqr --initial alpha=0.3 --duration 2             -> summary_lqr_fall.json (events)
//   run --controller lqr --scenario experiments/scenarios/push.yaml --duration 3    -> summary_lqr_push.json
//   run --controller mpc --mpc-mode asynchronous --scenario experiments/scenarios/tilt_recovery.yaml
//       --duration 1                                                   -> summary_mpc_asynchronous.json
//   lqr                                                                -> lqr_design.json
// (the asynchronous run in mpc_controller_test.cc).
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "scara/control/lqr_controller.h"
#include "scara/control/mpc_controller.h"
#include "scara/params/scenario.h"
#include "scara/report/json.h"
#include "scara/runtime/closed_loop.h"
#include "json_fixture.h"
#include "test_util.h"

namespace scara {
namespace {

// The summary as written, parsed back (so that what is compared is the file's text).
Json SummaryOf(const ClosedLoopResult& r) {
  std::ostringstream out;
  WriteJson(out, ToJson(r.summary));
  return Json::parse(out.str());
}

ClosedLoopResult RunLqr(const Scenario& s) {
  const RobotFile& robot = testing::DefaultRobot();
  LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  return RunClosedLoop(robot, robot.plant, s, lqr, fc);
}

TEST(Report, LqrSummaryWithEventsKeepsTheFieldsAndValuesOfTheFixture) {
  Scenario s = DefaultScenario(testing::DefaultRobot());
  s.initial[2] = 0.3;
  s.duration = 2;
  const Json summary = SummaryOf(RunLqr(s));
  testing::ExpectSameFields(testing::ReadFixture("summary_lqr_fall.json"), summary, "summary");
  ASSERT_EQ(summary["events"].size(), 2u);  // the fixture's events: workspace_limit, velocity_limit
  EXPECT_EQ(summary["events"][1]["type"], "velocity_limit");
}

TEST(Report, LqrSummaryOfAPushKeepsTheFieldsAndValuesOfTheFixture) {
  Scenario s = LoadScenario(SCARA_SOURCE_DIR "/experiments/scenarios/push.yaml", testing::DefaultRobot());
  s.name = "experiments/scenarios/push.yaml";
  s.duration = 3;
  testing::ExpectSameFields(testing::ReadFixture("summary_lqr_push.json"), SummaryOf(RunLqr(s)), "summary");
}

TEST(Report, LqrDesignKeepsTheFieldsAndValuesOfTheFixture) {
  const RobotFile& robot = testing::DefaultRobot();
  const LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  testing::ExpectSameFields(testing::ReadFixture("lqr_design.json"), ToJson(lqr.Design()), "lqr");
}

TEST(Report, TheComparisonCanFail) {
  // A changed value, a missing field and a renamed field are each found.
  const Json fixture = testing::ReadFixture("summary_lqr_push.json");
  Json changed = fixture;
  changed["max_tilt"] = fixture["max_tilt"].get<double>() * 1.001;
  Json missing = fixture;
  missing.erase("fell");
  Json renamed = fixture;
  renamed.erase("rms_tilt");
  renamed["rms_tilt_rad"] = fixture["rms_tilt"];
  for (const Json* j : {&changed, &missing, &renamed}) {
    ::testing::TestPartResultArray failures;
    {
      ::testing::ScopedFakeTestPartResultReporter reporter(
          ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &failures);
      testing::ExpectSameFields(fixture, *j, "summary");
    }
    EXPECT_GT(failures.size(), 0) << j->dump();
  }
}

TEST(Report, StringsAreEscaped) {
  RunSummary s;
  s.controller = "lqr";
  s.scenario = "C:\\runs\\\"quoted\"\nname.yaml";
  std::ostringstream out;
  WriteJson(out, ToJson(s));
  EXPECT_EQ(Json::parse(out.str())["scenario"], s.scenario);
  EXPECT_EQ(Json::parse(out.str())["pivot_settling_time"], nullptr);  // never settled
}

TEST(Report, MpcStatisticsNameTheModeAndPlanAgesOnlyWhereThereArePlans) {
  MpcRunStatistics s;
  s.sample_period = 0.002;
  s.solves.solves = 10;
  s.solves.time_p99 = 0.004;
  s.fallback_samples = 3;
  s.plan_age = {0.01, 0.02, 0.03};
  Json sync = ToJson(s);
  EXPECT_EQ(sync["mode"], "synchronous");
  EXPECT_FALSE(sync.contains("plan_age_s"));
  EXPECT_DOUBLE_EQ(sync["solve_time_over_sample_period"]["p99"].get<double>(), 2.0);
  s.mode = MpcParams::Mode::kThreaded;
  const Json threaded = ToJson(s);
  EXPECT_EQ(threaded["mode"], "threaded");
  EXPECT_EQ(threaded["fallback_samples"], 3);
  EXPECT_DOUBLE_EQ(threaded["plan_age_s"]["max"].get<double>(), 0.03);
}

TEST(Report, TheSummaryStatesItsBalanceCriterion) {
  Scenario s = DefaultScenario(testing::DefaultRobot());
  s.duration = 1.5;
  const RobotFile& robot = testing::DefaultRobot();
  LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const FrictionCompensation fc(MakeFrictionCompensationModel(robot.control.friction_compensation));
  BalanceCriterion strict;
  strict.max_pivot_error = 1e-9;  // no real pivot rests this exactly
  const RunSummary loose = RunClosedLoop(robot, robot.plant, s, lqr, fc).summary;
  const RunSummary tight = RunClosedLoop(robot, robot.plant, s, lqr, fc, strict).summary;
  EXPECT_TRUE(loose.balanced);
  EXPECT_FALSE(tight.balanced);
  EXPECT_LT(tight.pivot_settling_time, 0);
  EXPECT_DOUBLE_EQ(ToJson(tight)["balance_criterion"]["max_pivot_error"].get<double>(), 1e-9);
  EXPECT_EQ(strict.Describe(), "upright within 0.02 rad, pivot within 1e-09 m of x0 over the last 1 s");
}

}  // namespace
}  // namespace scara
