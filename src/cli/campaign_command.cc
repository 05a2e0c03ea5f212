// `experiment run`, `experiment merge`, `experiment report`: the experiment suite (docs/experiments.md).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/experiment/campaign.h"
#include "scara/params/experiment_file.h"

namespace scara::cli {
namespace {

std::string Clock(double seconds) {
  if (seconds < 0) return "?";
  const long s = std::lround(seconds);
  std::ostringstream out;
  if (s >= 3600) out << s / 3600 << "h";
  if (s >= 60) out << std::setw(s >= 3600 ? 2 : 1) << std::setfill('0') << (s / 60) % 60 << "m";
  out << std::setw(s >= 60 ? 2 : 1) << std::setfill('0') << s % 60 << "s";
  return out.str();
}

// "I/N" (1-based on the command line) -> 0-based index and count.
void ParseShard(const std::string& text, int* index, int* count) {
  int i = 0, n = 0;
  char slash = 0, extra = 0;
  SCARA_THROW_UNLESS(std::sscanf(text.c_str(), "%d%c%d%c", &i, &slash, &n, &extra) == 3 && slash == '/' &&
                         n >= 1 && i >= 1 && i <= n,
                     "--shard: expected I/N with 1 <= I <= N (e.g. 2/8), got '" << text << "'");
  *index = i - 1;
  *count = n;
}

std::string ThisProgram() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  SCARA_THROW_UNLESS(!ec, "experiment run: cannot find this program's path (/proc/self/exe): " << ec.message());
  return self.string();
}

void PrintOutcome(const CampaignResult& r, const std::string& dir) {
  int ok = 0;
  for (const CaseResult& c : r.rows) ok += c.status == CaseStatus::kOk;
  std::cout << r.identity.experiment << ": " << r.rows.size() << " of " << r.cases_in_folder << " cases finished ("
            << ok << " ok, " << r.rows.size() - ok << " failed, crashed or timed out)";
  if (r.shard_count > 1) std::cout << ", shard " << r.shard_index + 1 << "/" << r.shard_count;
  std::cout << " -> " << dir << "/results.csv\n";
  for (const CaseResult& c : r.rows) {
    if (c.status != CaseStatus::kOk) {
      std::cerr << "  " << c.id << " " << ToString(c.status) << ": " << c.detail << "\n";
    }
  }
}

}  // namespace

std::function<int()> AddCampaignCommands(CLI::App& experiment) {
  struct Options {
    std::string file, output_dir, shard;
    int jobs = 0;
    bool retry_failed = false;
    double case_timeout = -1;
    std::vector<std::string> inputs;
    bool allow_missing = false;
    std::string report_dir;
  };
  auto o = std::make_shared<Options>();
  CLI::App* run = experiment.add_subcommand(
      "run", "Run an experiment file's campaign: every case a `run` process, results.csv and results.json");
  run->add_option("FILE", o->file, "Experiment file (experiments/*.yaml)")->required();
  run->add_option("--output-dir", o->output_dir,
                  "Campaign folder (created; an interrupted campaign in it resumes)")
      ->required();
  run->add_option("--jobs", o->jobs, "Cases at once (processes); 0: the machine's cores")
      ->capture_default_str()
      ->check(CLI::Range(0, 256));
  run->add_option("--shard", o->shard, "Run shard I of N (1-based): the cases with index % N == I - 1");
  run->add_flag("--retry-failed", o->retry_failed, "Run the failed, crashed and timed-out cases again");
  run->add_option("--case-timeout", o->case_timeout, "Wall-clock limit per case, s (default: the file's)");
  CLI::App* merge = experiment.add_subcommand("merge", "Join the shard folders of one campaign into one");
  merge->add_option("DIRS", o->inputs, "Shard folders")->required();
  merge->add_option("--output-dir", o->output_dir, "The merged campaign folder (new)")->required();
  merge->add_flag("--allow-missing", o->allow_missing, "Merge even when cases are missing or unfinished");
  CLI::App* report = experiment.add_subcommand(
      "report", "Write DIR/report.md and its figures from a campaign folder (scripts/experiment_report.py)");
  report->add_option("DIR", o->report_dir, "Campaign folder")->required();

  return [o, run, merge, report]() {
    if (run->parsed()) {
      const ExperimentFile e = LoadExperimentFile(o->file, ControllerNames());
      const std::vector<ExperimentCase> cases = ExpandCases(e);  // every case checked before any runs
      CampaignOptions options;
      options.output_dir = o->output_dir;
      options.jobs = o->jobs;
      if (!o->shard.empty()) ParseShard(o->shard, &options.shard_index, &options.shard_count);
      options.retry_failed = o->retry_failed;
      if (o->case_timeout != -1) {
        SCARA_THROW_UNLESS(std::isfinite(o->case_timeout) && o->case_timeout > 0,
                           "--case-timeout: must be a time > 0 s, got " << o->case_timeout);
        options.case_timeout = o->case_timeout;
      }
      options.executable = ThisProgram();
      options.interrupt = &InstallStopSignals();
      if (isatty(STDERR_FILENO)) {
        options.progress = [](const CampaignProgress& p) {
          std::cerr << "\r" << p.done << "/" << p.total << " cases";
          if (p.failed > 0) std::cerr << " (" << p.failed << " failed)";
          std::cerr << ", elapsed " << Clock(p.elapsed) << ", left ~" << Clock(p.remaining) << "    "
                    << std::flush;
        };
      }
      const CampaignResult r = RunCampaign(e, cases, options);
      if (options.progress) std::cerr << "\n";
      PrintOutcome(r, o->output_dir);
      if (r.interrupted) {
        std::cerr << "experiment run: interrupted; the same command resumes with the " << r.missing
                  << " cases left\n";
        return 130;
      }
      return 0;
    }
    if (merge->parsed()) {
      const CampaignResult r = MergeCampaigns(o->inputs, o->output_dir, o->allow_missing);
      PrintOutcome(r, o->output_dir);
      if (r.missing > 0) std::cerr << "experiment merge: " << r.missing << " cases missing\n";
      return 0;
    }
    ReadCampaign(o->report_dir);  // a folder that is not a campaign is refused here, with the reason
    SCARA_THROW_UNLESS(DrawPlots("experiment_report.py", {o->report_dir}),
                       "experiment report: the report was not written (see the note above)");
    std::cout << "report -> " << o->report_dir << "/report.md\n";
    return 0;
  };
}

}  // namespace scara::cli
