// Campaigns end to end: the cases run as `scara-balance run` processes, results, determinism against the
// case run alone, resume after an interrupt, shards merged back into the whole, merge refusing mixed
// folders, and the cases that fail, crash or time out recorded while the campaign goes on.
#include "scara/experiment/campaign.h"

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scara/common/error.h"
#include "scara/params/experiment_file.h"

namespace scara {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// A fresh folder per test under the build tree.
fs::path Folder(const std::string& name) {
  const fs::path dir = fs::path(SCARA_BINARY_DIR) / "campaign_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Six short LQR cases: three initial tilts, two seeds.
std::string ExperimentText(const std::string& tilts = "[0.0, 0.05, 0.45]") {
  return "question: which tilts come back?\n"
         "robot: " + std::string(SCARA_SOURCE_DIR) + "/config/scara.yaml\n"
         "scenario: " + std::string(SCARA_SOURCE_DIR) + "/experiments/scenarios/tilt_recovery.yaml\n"
         "duration: 0.6\n"
         "set: {}\n"
         "controllers: [{label: lqr, controller: lqr}]\n"
         "sweep: [{key: \"scenario.initial.tilt[0]\", values: " + tilts + "}]\n"
         "seeds: [1, 2]\n"
         "log_every: 50\n"
         "case_timeout: 60\n"
         "metrics: [balanced, fell, max_tilt, final_pivot_error, compute_time_median]\n"
         "report: []\n";
}

ExperimentFile Experiment(const fs::path& dir, const std::string& text = ExperimentText()) {
  std::ofstream(dir / "small.yaml") << text;
  return LoadExperimentFile((dir / "small.yaml").string(), {"lqr", "mpc"});
}

CampaignOptions Options(const fs::path& dir, int jobs = 2) {
  CampaignOptions o;
  o.output_dir = dir.string();
  o.jobs = jobs;
  o.executable = SCARA_CLI;
  return o;
}

Json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return Json::parse(in);
}

// The summary without its wall-clock fields.
Json Deterministic(Json j) {
  for (const char* k : {"compute_time_s", "real_time"}) j.erase(k);
  return j;
}

TEST(Campaign, RunsEveryCaseAndRecordsWhatReRunsIt) {
  const fs::path dir = Folder("all");
  const ExperimentFile e = Experiment(dir);
  const std::vector<ExperimentCase> cases = ExpandCases(e);
  const CampaignResult r = RunCampaign(e, cases, Options(dir / "out"));
  ASSERT_EQ(r.rows.size(), 6u);
  EXPECT_EQ(r.ran, 6);
  EXPECT_EQ(r.missing, 0);
  for (const CaseResult& c : r.rows) {
    EXPECT_EQ(c.status, CaseStatus::kOk) << c.id << ": " << c.detail;
    ASSERT_EQ(c.metrics.size(), 5u);
    EXPECT_GT(c.wall_time, 0);
  }
  // 0.45 rad falls, 0 does not (metrics in the file's order: balanced, fell, max_tilt, ...).
  EXPECT_EQ(r.rows[0].metrics[1], 0.0);
  EXPECT_EQ(r.rows[4].metrics[1], 1.0);
  EXPECT_EQ(r.rows[4].parameters[0].value, "0.45");
  // results.csv: a header and one row per case; results.json the same rows.
  std::ifstream csv(dir / "out" / "results.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header, "case,controller,scenario.initial.tilt[0],seed,status,wall_time_s,balanced,fell,max_tilt,"
                    "final_pivot_error,compute_time_median");
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 6);
  EXPECT_EQ(ReadJson(dir / "out" / "results.json")["rows"].size(), 6u);
  EXPECT_EQ(ReadCampaign((dir / "out").string()).rows.size(), 6u);
  // The case's folder: its resolved files, the revision, and the command that repeats it, which gives the
  // same summary apart from wall-clock timings (alone versus inside a parallel campaign).
  const fs::path case_dir = dir / "out" / "cases" / "c0003";
  const Json c = ReadJson(case_dir / "case.json");
  EXPECT_EQ(c["revision"], r.identity.revision);
  EXPECT_EQ(c["seed"], 2);
  std::ostringstream command;
  command << "cd " << case_dir << " && " << SCARA_CLI;
  for (std::size_t i = 1; i < c["command"].size(); ++i) command << " '" << c["command"][i].get<std::string>() << "'";
  ASSERT_EQ(std::system((command.str() + " > /dev/null").c_str()), 0) << command.str();
  EXPECT_EQ(Deterministic(ReadJson(case_dir / "rerun" / "summary.json")),
            Deterministic(ReadJson(case_dir / "summary.json")));
}

TEST(Campaign, AnInterruptedCampaignResumesWhereItStopped) {
  const fs::path dir = Folder("resume");
  const ExperimentFile e = Experiment(dir);
  const std::vector<ExperimentCase> cases = ExpandCases(e);
  std::atomic<bool> stop{false};
  CampaignOptions o = Options(dir / "out", 1);
  o.interrupt = &stop;
  o.progress = [&stop](const CampaignProgress& p) {
    if (p.done >= 2) stop = true;
  };
  const CampaignResult first = RunCampaign(e, cases, o);
  EXPECT_TRUE(first.interrupted);
  ASSERT_GE(first.rows.size(), 2u);
  ASSERT_LT(first.rows.size(), 6u);
  EXPECT_EQ(ReadJson(dir / "out" / "results.json")["rows"].size(), first.rows.size());
  const CampaignResult second = RunCampaign(e, cases, Options(dir / "out"));
  EXPECT_FALSE(second.interrupted);
  EXPECT_EQ(second.resumed, static_cast<int>(first.rows.size()));  // not run again
  EXPECT_EQ(second.ran, 6 - static_cast<int>(first.rows.size()));
  EXPECT_EQ(second.rows.size(), 6u);
  // A folder of another experiment is refused before anything runs.
  const ExperimentFile other = Experiment(dir, ExperimentText("[0.0, 0.06, 0.45]"));
  try {
    RunCampaign(other, ExpandCases(other), Options(dir / "out"));
    ADD_FAILURE() << "ran into a folder of another campaign";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("holds another campaign"), std::string::npos) << err.what();
  }
  // ... and so is another shard in it.
  CampaignOptions shard = Options(dir / "out");
  shard.shard_count = 2;
  EXPECT_THROW(RunCampaign(e, cases, shard), Error);
}

TEST(Campaign, ShardsMergeIntoTheWholeAndMergeRefusesMixedFolders) {
  const fs::path dir = Folder("shards");
  const ExperimentFile e = Experiment(dir);
  const std::vector<ExperimentCase> cases = ExpandCases(e);
  std::vector<std::string> parts;
  for (int i = 0; i < 4; ++i) {  // 6 cases over 4 shards: 2, 2, 1, 1
    CampaignOptions o = Options(dir / ("shard" + std::to_string(i)));
    o.shard_index = i;
    o.shard_count = 4;
    const CampaignResult r = RunCampaign(e, cases, o);
    EXPECT_EQ(r.rows.size(), i < 2 ? 2u : 1u);
    parts.push_back(o.output_dir);
  }
  try {
    MergeCampaigns({parts[0], parts[1], parts[2]}, (dir / "partial").string(), false);
    ADD_FAILURE() << "merged with a shard missing";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("1 of the 6 cases"), std::string::npos) << err.what();
  }
  EXPECT_FALSE(fs::exists(dir / "partial" / "results.csv"));
  try {
    MergeCampaigns({parts[0], parts[1], parts[2], parts[3], parts[1]}, (dir / "twice").string(), false);
    ADD_FAILURE() << "merged a shard twice";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("is in both"), std::string::npos) << err.what();
  }
  const CampaignResult merged = MergeCampaigns(parts, (dir / "merged").string(), false);
  ASSERT_EQ(merged.rows.size(), 6u);
  const CampaignResult whole = RunCampaign(e, cases, Options(dir / "whole"));
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(merged.rows[i].id, whole.rows[i].id);
    for (std::size_t m = 0; m < 4; ++m) EXPECT_EQ(merged.rows[i].metrics[m], whole.rows[i].metrics[m]) << i;
  }
  EXPECT_TRUE(fs::exists(dir / "merged" / "cases" / "c0005" / "summary.json"));
  // The merged folder is one campaign: running the experiment into it finds everything finished.
  EXPECT_EQ(RunCampaign(e, cases, Options(dir / "merged")).ran, 0);
  // Another experiment's shard is refused.
  const ExperimentFile other = Experiment(dir, ExperimentText("[0.0, 0.06, 0.45]"));
  CampaignOptions o = Options(dir / "other");
  o.shard_index = 3;
  o.shard_count = 4;
  RunCampaign(other, ExpandCases(other), o);
  try {
    MergeCampaigns({parts[0], parts[1], parts[2], (dir / "other").string()}, (dir / "mixed").string(), false);
    ADD_FAILURE() << "merged two experiments";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("another experiment"), std::string::npos) << err.what();
  }
}

TEST(Campaign, FailuresCrashesAndTimeoutsAreRecordedAndTheCampaignGoesOn) {
  const fs::path dir = Folder("failures");
  const ExperimentFile e = Experiment(dir);
  const std::vector<ExperimentCase> cases = ExpandCases(e);
  // A stand-in for scara-balance: by the case's seed and tilt it crashes, hangs, fails, is stopped from
  // outside (SIGTERM, as a cluster's time limit does) or runs the real one.
  const fs::path script = dir / "flaky";
  std::ofstream(script) << "#!/bin/bash\n"
                           "tilt() { grep -q \"tilt: \\[$1\" scenario.yaml; }\n"
                           "seed() { grep -q \"seed: $1\" robot.yaml; }\n"
                           "if seed 2 && tilt 0.45; then kill -SEGV $$; fi\n"
                           "if seed 1 && tilt 0.45; then sleep 30; fi\n"
                           "if seed 2 && tilt 0.05; then echo 'scara-balance: error: something broke' >&2; exit 1; fi\n"
                           "if seed 1 && tilt 0.05; then kill -TERM $$; fi\n"
                           "exec " SCARA_CLI " \"$@\"\n";
  fs::permissions(script, fs::perms::owner_all);
  CampaignOptions o = Options(dir / "out");
  o.executable = script.string();
  o.case_timeout = 3.0;
  const CampaignResult r = RunCampaign(e, cases, o);
  std::map<std::string, CaseResult> by_id;
  for (const CaseResult& c : r.rows) by_id[c.id] = c;
  ASSERT_EQ(r.rows.size(), 5u);  // the case stopped from outside has not finished
  EXPECT_EQ(r.missing, 1);
  EXPECT_EQ(by_id.count("c0002"), 0u);
  EXPECT_EQ(by_id["c0000"].status, CaseStatus::kOk);
  EXPECT_EQ(by_id["c0003"].status, CaseStatus::kFailed);
  EXPECT_NE(by_id["c0003"].detail.find("exit code 1: scara-balance: error: something broke"), std::string::npos)
      << by_id["c0003"].detail;
  EXPECT_EQ(by_id["c0004"].status, CaseStatus::kTimeout);
  EXPECT_EQ(by_id["c0005"].status, CaseStatus::kCrashed);
  EXPECT_NE(by_id["c0005"].detail.find("signal 11"), std::string::npos) << by_id["c0005"].detail;
  EXPECT_FALSE(by_id["c0005"].metrics[0].has_value());
  // A resume runs only the unfinished case; recorded outcomes are final. --retry-failed runs them again.
  const CampaignResult resumed = RunCampaign(e, cases, Options(dir / "out"));
  EXPECT_EQ(resumed.ran, 1);
  EXPECT_EQ(resumed.rows.size(), 6u);
  CampaignOptions retry = Options(dir / "out");
  retry.retry_failed = true;
  const CampaignResult again = RunCampaign(e, cases, retry);
  EXPECT_EQ(again.ran, 3);
  for (const CaseResult& c : again.rows) EXPECT_EQ(c.status, CaseStatus::kOk) << c.id;
}

TEST(Campaign, MetricsAreReadFromTheSummaryFields) {
  const Json summary = {{"balanced", true},
                        {"fell", false},
                        {"fall_time", nullptr},
                        {"limit_cycle_amplitude", {0.001, 0.002}},
                        {"peak_torque", {30.0, 10.0}},
                        {"controller_statistics", {{"fallback_samples", 4}, {"solve_time_s", {{"p99", 0.0015}}}}}};
  const std::vector<std::optional<double>> m = SummaryMetrics(
      summary.dump(), {"balanced", "fell", "fall_time", "limit_cycle_beta", "peak_torque_1", "fallback_samples",
                       "solve_time_p99", "solve_time_max"});
  EXPECT_EQ(m[0], 1.0);
  EXPECT_EQ(m[1], 0.0);
  EXPECT_FALSE(m[2].has_value());
  EXPECT_EQ(m[3], 0.002);
  EXPECT_EQ(m[4], 30.0);
  EXPECT_EQ(m[5], 4.0);
  EXPECT_EQ(m[6], 0.0015);
  EXPECT_FALSE(m[7].has_value());
  EXPECT_THROW(SummaryMetrics("{not json", {"balanced"}), Error);
  EXPECT_THROW(SummaryMetrics(summary.dump(), {"happiness"}), Error);
}

}  // namespace
}  // namespace scara
