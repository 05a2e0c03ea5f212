// Experiment files: the grid's expansion (products, linked lists, linspace, seeds, controllers), the values
// landing in the resolved files, sharding, and every rejection naming the key and the line.
#include "scara/params/experiment_file.h"

#include <algorithm>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "scara/common/error.h"
#include "scara/experiment/campaign.h"
#include "scara/params/params.h"
#include "scara/params/scenario.h"

namespace scara {
namespace {

const std::vector<std::string> kControllers = {"lqr", "mpc"};

// An experiment file in the source tree's experiments/ folder (the base files are found relative to it).
std::string Path() { return std::string(SCARA_SOURCE_DIR) + "/experiments/test_experiment.yaml"; }

const std::string kGood =
    "question: how far?\n"
    "robot: ../config/scara.yaml\n"
    "scenario: scenarios/tilt_recovery.yaml\n"
    "duration: 3.0\n"
    "set: {robot.control.lqr.R: 2.0}\n"
    "controllers:\n"
    "  - {label: lqr, controller: lqr}\n"
    "  - {label: mpc_async, controller: mpc, set: {robot.control.mpc.mode: asynchronous}}\n"
    "sweep:\n"
    "  - {key: \"scenario.initial.tilt[0]\", values: [0.0, 0.1]}\n"
    "  - zip:\n"
    "      - {key: robot.control.sample_period, values: [0.002, 0.004, 0.005]}\n"
    "      - {key: robot.control.estimation.tilt_rate.cutoff, linspace: [10, 6, 3]}\n"
    "seeds: [1, 7]\n"
    "log_every: 5\n"
    "case_timeout: 100\n"
    "metrics: [balanced, max_tilt]\n"
    "report:\n"
    "  - {plot: heatmap, x: \"scenario.initial.tilt[0]\", y: robot.control.sample_period, metric: balanced, "
    "title: t}\n";

ExperimentFile Parse(const std::string& text) { return ParseExperimentFile(text, Path(), kControllers); }

// `text` with `from` replaced by `to` must be rejected with a message holding every fragment.
void ExpectRejected(const std::string& from, const std::string& to, const std::vector<std::string>& fragments,
                    bool at_expansion = false) {
  // The expansion's checks on the file without its figure (which names the swept paths that change).
  std::string text = at_expansion ? kGood.substr(0, kGood.find("report:\n")) + "report: []\n" : kGood;
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  try {
    const ExperimentFile e = Parse(text);
    ASSERT_TRUE(at_expansion) << "accepted at parsing: " << to;
    ExpandCases(e);
    ADD_FAILURE() << "accepted: " << to;
  } catch (const Error& e) {
    for (const std::string& f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
  }
}

TEST(ExperimentFile, TheGridIsTheProductOfItsAxesTimesSeedsTimesControllers) {
  const ExperimentFile e = Parse(kGood);
  EXPECT_EQ(e.name, "test_experiment");
  ASSERT_EQ(e.sweep.size(), 2u);
  EXPECT_EQ(e.sweep[1].values[1], (std::vector<std::string>{"10", "8", "6"}));  // linspace
  std::string crossing = kGood;  // a range across zero: 0, not a rounding residue of 1e-17
  crossing.replace(crossing.find("values: [0.0, 0.1]"), 18, "linspace: [-0.1, 0.2, 4]");
  EXPECT_EQ(Parse(crossing).sweep[0].values[0], (std::vector<std::string>{"-0.1", "0", "0.1", "0.2"}));
  const std::vector<ExperimentCase> cases = ExpandCases(e);
  ASSERT_EQ(cases.size(), 2u * 3u * 2u * 2u);
  // The order: grid points (last axis fastest), then seeds, then controllers.
  EXPECT_EQ(cases[0].label, "lqr");
  EXPECT_EQ(cases[1].label, "mpc_async");
  EXPECT_EQ(cases[1].seed, 1u);
  EXPECT_EQ(cases[2].seed, 7u);
  EXPECT_EQ(cases[4].parameters[1].value, "0.004");  // the next point: the zipped axis moved
  EXPECT_EQ(cases[4].parameters[2].value, "8");      // ... both of its keys together
  EXPECT_EQ(cases[4].parameters[0].value, "0.0");
  EXPECT_EQ(cases[12].parameters[0].value, "0.1");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(cases[i].index, static_cast<int>(i));
    ids.insert(cases[i].id);
  }
  EXPECT_EQ(ids.size(), cases.size());
  EXPECT_EQ(cases[7].id, "c0007");
}

TEST(ExperimentFile, TheValuesLandInTheResolvedFiles) {
  const std::vector<ExperimentCase> cases = ExpandCases(Parse(kGood));
  const ExperimentCase& c = cases[17];  // tilt 0.1, period 0.004, cutoff 8, seed 1, mpc_async
  ASSERT_EQ(c.label, "mpc_async");
  ASSERT_EQ(c.parameters[0].value, "0.1");
  ASSERT_EQ(c.parameters[1].value, "0.004");
  const RobotFile robot = ParseRobotFile(c.robot_yaml, "resolved");
  EXPECT_DOUBLE_EQ(robot.control.sample_period, 0.004);
  EXPECT_DOUBLE_EQ(robot.control.estimation.tilt_rate_cutoff, 8.0);
  EXPECT_EQ(robot.control.mpc.schedule.mode, MpcParams::Mode::kAsynchronous);
  EXPECT_EQ(robot.plant.seed, c.seed);
  const Scenario s = ParseScenario(c.scenario_yaml, "resolved", robot);
  EXPECT_DOUBLE_EQ(s.initial[2], 0.1);
  EXPECT_DOUBLE_EQ(s.initial[3], -0.04);  // the other element stays
  EXPECT_DOUBLE_EQ(s.duration, 3.0);
  // Everything not set is the base file's.
  const RobotFile base = LoadRobotFile(std::string(SCARA_SOURCE_DIR) + "/config/scara.yaml");
  EXPECT_EQ(robot.control.lqr.q, base.control.lqr.q);
  EXPECT_DOUBLE_EQ(robot.control.lqr.r, 2.0);  // the file's `set`, for every case
  EXPECT_EQ(robot.plant.friction.coulomb, base.plant.friction.coulomb);
  EXPECT_TRUE(c.deterministic);
}

TEST(ExperimentFile, KeysThatDoNotExistYetAreAddedAndPlainWordsBecomeMappings) {
  std::string text = kGood;
  text.replace(text.find("sweep:\n"), 7,
               "sweep:\n  - {key: scenario.mismatch.pendulum_mass, values: [0.7, 1.3]}\n"
               "  - {key: scenario.sensors.tilt.quantization, values: [0.001]}\n");
  const std::vector<ExperimentCase> cases = ExpandCases(Parse(text));
  const RobotFile robot = ParseRobotFile(cases.back().robot_yaml, "resolved");
  const Scenario s = ParseScenario(cases.back().scenario_yaml, "resolved", robot);
  EXPECT_DOUBLE_EQ(s.pendulum_mass_scale, 1.3);  // mismatch: absent in the base scenario
  ASSERT_TRUE(s.tilt_sensor.has_value());        // sensors: nominal in the base scenario
  EXPECT_DOUBLE_EQ(s.tilt_sensor->quantization, 0.001);
}

TEST(ExperimentFile, TheThreadedNmpcIsMarkedAsRunningOnTheWallClock) {
  std::string text = kGood;
  text.replace(text.find("asynchronous}"), 13, "threaded}");
  const std::vector<ExperimentCase> cases = ExpandCases(Parse(text));
  EXPECT_TRUE(cases[0].deterministic);
  EXPECT_FALSE(cases[1].deterministic);
}

TEST(ExperimentFile, BadFilesAreRejectedNamingKeyAndLine) {
  ExpectRejected("case_timeout: 100\n", "case_timeout: 100\nretries: 3\n",
                 {"test_experiment.yaml:17", "unknown key 'retries'"});
  ExpectRejected("values: [0.0, 0.1]", "values: []", {":10", "non-empty list", "empty sweep"});
  ExpectRejected("controller: lqr}", "controller: pid}", {":7", "unknown controller", "lqr, mpc"});
  ExpectRejected("seeds: [1, 7]", "seeds: [1, 1.5]", {":14", "seeds[1]", "whole number"});
  ExpectRejected("linspace: [10, 6, 3]", "linspace: [10, 6]", {":13", "[start, stop, count]"});
  ExpectRejected("values: [0.002, 0.004, 0.005]", "values: [0.002, 0.004]", {"same length"});
  ExpectRejected("log_every: 5\n", "", {"missing key 'log_every'"});
  ExpectRejected("metrics: [balanced, max_tilt]", "metrics: [balanced, max_tilts]", {":17", "unknown metric"});
  ExpectRejected("metric: balanced,", "metric: rms_tilt,", {"one of the file's metrics"});
  ExpectRejected("y: robot.control.sample_period, metric", "y: robot.plant.seed, metric", {"must be a swept key"});
  ExpectRejected("plot: heatmap", "plot: pie", {"unknown figure"});
  ExpectRejected("set: {robot.control.lqr.R: 2.0}", "set: {\"scenario.initial.tilt[00]\": 0.1}",
                 {":10", "key 'scenario.initial.tilt[0]': set twice (also at", ":5)"});
  // A path inside another would be replaced by it: a sweep of the whole mpc block against a controller's mode.
  ExpectRejected("robot.control.sample_period, values", "robot.control.mpc, values",
                 {":12", "'robot.control.mpc' and 'robot.control.mpc.mode'", "overlap"});
  ExpectRejected("set: {robot.control.lqr.R: 2.0}", "set: {scenario.initial: {tilt: [0, 0]}}", {"overlap"});
  ExpectRejected("values: [0.0, 0.1]}", "linspace: [0, 0.1, 10000]}\n  - {key: \"robot.control.lqr.Q[0]\", "
                 "linspace: [1, 2, 1000]}", {":10: key 'sweep'", "more than 1000000 cases"});
  ExpectRejected("case_timeout: 100", "case_timeout: 1e12", {":16", "at most 1e6 s"});
  ExpectRejected("\"scenario.initial.tilt[0]\", values", "\"scenario.initial.tilt[1234567]\", values",
                 {":10", "at most 6 digits"});
  ExpectRejected("robot: ../config/scara.yaml", "robot: ../config/none.yaml",
                 {":2: key 'robot'", "none.yaml: cannot read the file"}, true);
  ExpectRejected("set: {robot.control.lqr.R: 2.0}", "set: {robot.plant.seed: 3}", {":5", "set by 'seeds'"});
  ExpectRejected("scenario.initial.tilt[0]\", values", "initial.tilt[0]\", values",
                 {":10", "neither 'robot' nor 'scenario'"});
}

TEST(ExperimentFile, ValuesTheRobotFileOrScenarioRejectAreReportedBeforeAnythingRuns) {
  // A dotted path that names no key: the robot file's own rule (unknown key) with the sweep's line.
  ExpectRejected("robot.control.sample_period", "robot.control.sample_periode",
                 {"case c0000", "unknown key 'control.sample_periode'", "test_experiment.yaml:12"}, true);
  // A value of the wrong type and one out of range.
  ExpectRejected("values: [0.002, 0.004, 0.005]", "values: [0.002, fast, 0.005]",
                 {"case c0004", "control.sample_period", "expected a number"}, true);
  ExpectRejected("values: [0.0, 0.1]", "values: [0.0, 0.7]", {"initial.tilt", "fall_tilt"}, true);
  // A list element that does not exist.
  ExpectRejected("scenario.initial.tilt[0]", "scenario.initial.tilt[2]", {"element 2", "2 elements"}, true);
  // The controllers' options go through the same checks.
  ExpectRejected("mode: asynchronous", "mode: sometimes", {"control.mpc.mode"}, true);

}

TEST(ExperimentFile, EveryCaseIsInExactlyOneShard) {
  const std::vector<ExperimentCase> cases = ExpandCases(Parse(kGood));
  for (int count : {1, 2, 5, 24, 30}) {
    std::vector<int> seen(cases.size(), 0);
    std::size_t smallest = cases.size(), largest = 0;
    for (int i = 0; i < count; ++i) {
      const std::vector<ExperimentCase> shard = ShardCases(cases, i, count);
      smallest = std::min(smallest, shard.size());
      largest = std::max(largest, shard.size());
      for (const ExperimentCase& c : shard) ++seen[c.index];
    }
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; })) << count;
    EXPECT_LE(largest - smallest, 1u) << count;
  }
  // Neighbouring cases (the two controllers of one point and seed) are spread: with 2 shards each holds both.
  for (int i = 0; i < 2; ++i) {
    std::set<std::string> labels;
    for (const ExperimentCase& c : ShardCases(cases, i, 2)) labels.insert(c.label);
    EXPECT_EQ(labels.size(), 2u) << i;
  }
  EXPECT_THROW(ShardCases(cases, 2, 2), Error);
  EXPECT_THROW(ShardCases(cases, 0, 0), Error);
}

TEST(ExperimentFile, TheFingerprintChangesWithAnyResolvedValue) {
  const std::vector<ExperimentCase> cases = ExpandCases(Parse(kGood));
  const std::string base = CasesFingerprint(cases);
  EXPECT_EQ(base.size(), 16u);
  EXPECT_EQ(CasesFingerprint(ExpandCases(Parse(kGood))), base);
  std::string text = kGood;
  text.replace(text.find("seeds: [1, 7]"), 13, "seeds: [1, 8]");
  EXPECT_NE(CasesFingerprint(ExpandCases(Parse(text))), base);
  std::vector<ExperimentCase> changed = cases;
  changed[3].robot_yaml += "# a comment\n";
  EXPECT_NE(CasesFingerprint(changed), base);
}

}  // namespace
}  // namespace scara
