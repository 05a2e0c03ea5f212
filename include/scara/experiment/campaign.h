// A campaign: the cases of an experiment file run as separate `scara-balance run` processes (in parallel,
// each with a wall-clock timeout, a crash or timeout recorded and the campaign going on), one folder per case,
// resumable, shardable over machines, and merged back into one result. docs/experiments.md.
//
//   DIR/campaign.json    the experiment's name, fingerprint of its resolved cases, revision, shard, case count
//   DIR/experiment.yaml  the experiment file as it was run
//   DIR/cases/<id>/      robot.yaml, scenario.yaml (resolved), case.json (values, seed, revision, the command
//                        that re-runs it), output.txt (the run's stdout and stderr), then summary.json and
//                        log.csv — or failure.json when the run crashed, timed out or failed
//   DIR/results.csv, DIR/results.json   one row per case
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "scara/common/enum_names.h"
#include "scara/params/experiment_file.h"

namespace scara {

enum class CaseStatus { kOk, kFailed, kCrashed, kTimeout };

template <>
struct EnumNames<CaseStatus> {
  static constexpr std::array<std::pair<CaseStatus, const char*>, 4> kNames{
      {{CaseStatus::kOk, "ok"},
       {CaseStatus::kFailed, "failed"},
       {CaseStatus::kCrashed, "crashed"},
       {CaseStatus::kTimeout, "timeout"}}};
};

// One case's row of the results.
struct CaseResult {
  int index = 0;
  std::string id, label;
  std::vector<ParameterValue> parameters;
  std::uint64_t seed = 0;
  bool deterministic = true;
  CaseStatus status = CaseStatus::kOk;
  std::string detail;      // failed, crashed, timeout: the exit code or signal and the run's last message
  double wall_time = 0;    // s the case's process ran
  // The metrics in ExperimentFile::metrics order; empty where a metric does not apply (no fall, no NMPC)
  // or the case did not finish.
  std::vector<std::optional<double>> metrics;
};

struct CampaignIdentity {
  std::string experiment;   // the experiment's name
  std::string fingerprint;  // 16 hex digits over every case's controller, resolved files and values
  std::string revision;     // SourceRevision() of the program that ran it
  int cases_total = 0;      // in the whole experiment (all shards)
};

struct CampaignResult {
  CampaignIdentity identity;
  int shard_index = 0, shard_count = 1;  // this folder's share: the cases with index % count == index
  std::vector<std::string> metrics;      // the columns of `rows`' metrics
  std::vector<std::string> sweep_paths;  // the columns of `rows`' parameters
  std::vector<CaseResult> rows;          // the finished cases of this folder, by index
  int cases_in_folder = 0;               // the cases this folder is meant to hold
  int ran = 0, resumed = 0;              // run by this call, and found finished from an earlier one
  int missing = 0;                       // cases of the folder not finished
  bool interrupted = false;              // stopped by the interrupt flag: the unfinished cases are not recorded
};

struct CampaignProgress {
  int done = 0, total = 0;  // cases of this folder finished (including resumed ones) and in all
  int failed = 0;           // of them failed, crashed or timed out
  double elapsed = 0;       // s since this call started
  double remaining = -1;    // s, estimated from the cases run so far (-1: not yet known)
};

struct CampaignOptions {
  std::string output_dir;
  int jobs = 0;                          // processes at once; 0: the machine's cores
  int shard_index = 0, shard_count = 1;  // run only the cases with index % shard_count == shard_index
  bool retry_failed = false;             // run failed, crashed and timed-out cases again
  std::optional<double> case_timeout;    // s, instead of the experiment file's
  std::string executable;                // the scara-balance program that runs each case
  const std::atomic<bool>* interrupt = nullptr;  // set: start no more cases, stop the running ones, return
  std::function<void(const CampaignProgress&)> progress;  // after each case
};

// The metrics of a run's summary.json (`run`'s, report/json.h), in the order of `metrics` (MetricNames());
// nullopt where a metric does not apply (no fall, no NMPC). Throws scara::Error for text that is not JSON.
std::vector<std::optional<double>> SummaryMetrics(const std::string& summary_json,
                                                  const std::vector<std::string>& metrics);

// The fingerprint of a list of cases: equal when every case's controller, values and resolved files are.
std::string CasesFingerprint(const std::vector<ExperimentCase>& cases);

// The cases of shard `index` of `count` (0-based): every case is in exactly one shard, and the shards' sizes
// differ by at most one.
std::vector<ExperimentCase> ShardCases(const std::vector<ExperimentCase>& cases, int index, int count);

// Runs (or resumes) the campaign of `experiment` in options.output_dir. A folder that holds another
// experiment, another revision's results or another shard is refused (scara::Error naming both) before
// anything runs. Finished cases are not run again (failed ones only with retry_failed). Writes
// results.csv and results.json at the end, also when interrupted.
CampaignResult RunCampaign(const ExperimentFile& experiment, const std::vector<ExperimentCase>& cases,
                           const CampaignOptions& options);

// Reads a campaign folder's identity and finished cases (the results as RunCampaign wrote them).
CampaignResult ReadCampaign(const std::string& dir);

// Joins shard folders of one campaign into `output_dir` (new, or without a campaign): every folder must come
// from the same experiment fingerprint and revision, no case may be in two of them, and — unless
// `allow_missing` — together they must hold every case finished (scara::Error naming the folders otherwise,
// before anything is written). The case folders are copied; results.csv and results.json are written for the
// union; `experiment run` into the merged folder finishes missing cases.
CampaignResult MergeCampaigns(const std::vector<std::string>& dirs, const std::string& output_dir,
                              bool allow_missing);

// results.csv: case, controller, one column per swept path, seed, status, wall_time_s, one column per metric
// (empty where none).
void WriteResultsCsv(std::ostream& out, const CampaignResult& result);

}  // namespace scara
