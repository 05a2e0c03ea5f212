// The campaign folder's own files (campaign.json, case.json, failure.json, results.json) are written and read
// here and nowhere else; the runs' summaries are report/json.h's.
#include "scara/experiment/campaign.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "child_process.h"
#include "scara/common/error.h"
#include "scara/common/revision.h"
#include "scara/io/csv.h"

namespace scara {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::string Hex64(std::uint64_t v) {
  std::ostringstream out;
  out << std::hex << std::setw(16) << std::setfill('0') << v;
  return out.str();
}

// FNV-1a, 64 bit.
void Mix(std::uint64_t* h, const std::string& text) {
  for (unsigned char c : text) {
    *h ^= c;
    *h *= 1099511628211ull;
  }
  *h ^= 0xff;  // separates consecutive fields
  *h *= 1099511628211ull;
}

Json ReadJsonFile(const fs::path& path) {
  std::ifstream in(path);
  SCARA_THROW_UNLESS(in.good(), path.string() << ": cannot read the file");
  try {
    return Json::parse(in);
  } catch (const Json::exception& e) {
    throw Error(path.string() + ": not valid JSON: " + e.what());
  }
}

void WriteJsonFile(const fs::path& path, const Json& j) {
  AtomicFileWriter out(path.string());
  out.stream() << j.dump(1) << "\n";
  out.Commit();
}

void WriteTextFile(const fs::path& path, const std::string& text) {
  AtomicFileWriter out(path.string());
  out.stream() << text;
  out.Commit();
}

Json ParametersJson(const std::vector<ParameterValue>& parameters) {
  Json j = Json::object();
  for (const ParameterValue& p : parameters) j[p.path] = p.value;
  return j;
}

Json IdentityJson(const CampaignIdentity& id) {
  return Json{{"experiment", id.experiment},
              {"fingerprint", id.fingerprint},
              {"revision", id.revision},
              {"cases_total", id.cases_total}};
}

CampaignIdentity IdentityOf(const Json& j, const fs::path& where) {
  try {
    CampaignIdentity id;
    id.experiment = j.at("experiment").get<std::string>();
    id.fingerprint = j.at("fingerprint").get<std::string>();
    id.revision = j.at("revision").get<std::string>();
    id.cases_total = j.at("cases_total").get<int>();
    return id;
  } catch (const Json::exception& e) {
    throw Error(where.string() + ": not a campaign file: " + e.what());
  }
}

// The folder's campaign.json: its identity, its shard, its columns and the cases it is meant to hold.
Json CampaignJson(const CampaignResult& r, const std::vector<std::string>& ids) {
  Json j = IdentityJson(r.identity);
  j["shard"] = {{"index", r.shard_index}, {"count", r.shard_count}};
  j["sweep_paths"] = r.sweep_paths;
  j["metrics"] = r.metrics;
  j["cases"] = ids;
  return j;
}

// The case's command, run in its folder: the files it names are the folder's, so that the same command typed
// there (`cd DIR/cases/<id>`, output to another folder) repeats the case exactly.
std::vector<std::string> Command(const std::string& executable, const ExperimentCase& c, int log_every,
                                 const std::string& output_dir) {
  return {executable, "run", "--controller", c.controller, "--params", "robot.yaml", "--scenario",
          "scenario.yaml", "--log-every", std::to_string(log_every), "--output-dir", output_dir};
}

Json CaseJson(const CampaignIdentity& id, const ExperimentFile& e, const ExperimentCase& c) {
  const std::vector<std::string> command = Command("scara-balance", c, e.log_every, "rerun");
  return Json{{"experiment", id.experiment},
              {"experiment_file", e.path},
              {"fingerprint", id.fingerprint},
              {"revision", id.revision},
              {"case", c.id},
              {"index", c.index},
              {"controller", c.label},
              {"run_controller", c.controller},
              {"parameters", ParametersJson(c.parameters)},
              {"seed", c.seed},
              {"deterministic", c.deterministic},
              {"command", command}};
}

// The last non-empty line of the case's output (the run's message on a failure).
std::string LastLine(const fs::path& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  if (last.size() > 300) last = last.substr(0, 297) + "...";
  return last;
}

const Json* Find(const Json& j, std::initializer_list<const char*> path) {
  const Json* at = &j;
  for (const char* key : path) {
    if (!at->is_object() || !at->contains(key)) return nullptr;
    at = &(*at)[key];
  }
  return at;
}

std::optional<double> Number(const Json* v) {
  if (v == nullptr || v->is_null()) return std::nullopt;
  if (v->is_boolean()) return v->get<bool>() ? 1.0 : 0.0;
  if (v->is_number()) return v->get<double>();
  return std::nullopt;
}

std::optional<double> Element(const Json* v, std::size_t i) {
  if (v == nullptr || !v->is_array() || v->size() <= i) return std::nullopt;
  return Number(&(*v)[i]);
}

// A metric from a run's summary.json (report/json.h's ToJson(RunSummary)); nullopt where it does not apply.
std::optional<double> SummaryMetric(const Json& s, const std::string& m) {
  const Json* stats = Find(s, {"controller_statistics"});
  if (m == "limit_cycle_alpha") return Element(Find(s, {"limit_cycle_amplitude"}), 0);
  if (m == "limit_cycle_beta") return Element(Find(s, {"limit_cycle_amplitude"}), 1);
  if (m == "peak_torque_1") return Element(Find(s, {"peak_torque"}), 0);
  if (m == "peak_torque_2") return Element(Find(s, {"peak_torque"}), 1);
  if (m == "rms_torque_1") return Element(Find(s, {"rms_torque"}), 0);
  if (m == "rms_torque_2") return Element(Find(s, {"rms_torque"}), 1);
  if (m == "compute_time_median") return Number(Find(s, {"compute_time_s", "median"}));
  if (m == "compute_time_p99") return Number(Find(s, {"compute_time_s", "p99"}));
  if (m == "fallback_samples") return stats ? Number(Find(*stats, {"fallback_samples"})) : std::nullopt;
  if (m == "solves") return stats ? Number(Find(*stats, {"solves"})) : std::nullopt;
  if (m == "solves_at_max_iterations") return stats ? Number(Find(*stats, {"max_iterations"})) : std::nullopt;
  if (m == "iterations_median") return stats ? Number(Find(*stats, {"iterations", "median"})) : std::nullopt;
  if (m == "iterations_max") return stats ? Number(Find(*stats, {"iterations", "max"})) : std::nullopt;
  if (m == "solve_time_median") return stats ? Number(Find(*stats, {"solve_time_s", "median"})) : std::nullopt;
  if (m == "solve_time_p99") return stats ? Number(Find(*stats, {"solve_time_s", "p99"})) : std::nullopt;
  if (m == "solve_time_max") return stats ? Number(Find(*stats, {"solve_time_s", "max"})) : std::nullopt;
  // The rest are the summary's fields of the same name.
  SCARA_THROW_UNLESS(std::find(MetricNames().begin(), MetricNames().end(), m) != MetricNames().end(),
                     "unknown metric '" << m << "'");
  return Number(Find(s, {m.c_str()}));
}

// Reads a finished case's row from its folder, or nullopt when it has not finished.
// A case has finished when its run ended well (run.json, written by the campaign after the process exited 0
// with its summary) or was recorded as failed (failure.json).
bool Finished(const fs::path& dir) {
  return (fs::exists(dir / "run.json") && fs::exists(dir / "summary.json")) || fs::exists(dir / "failure.json");
}

std::optional<CaseResult> ReadCaseResult(const fs::path& dir, const std::vector<std::string>& metrics,
                                         const std::vector<std::string>& sweep_paths) {
  const bool ok = fs::exists(dir / "run.json") && fs::exists(dir / "summary.json");
  const bool failed = !ok && fs::exists(dir / "failure.json");
  if (!ok && !failed) return std::nullopt;
  const Json c = ReadJsonFile(dir / "case.json");
  CaseResult r;
  try {
    r.index = c.at("index").get<int>();
    r.id = c.at("case").get<std::string>();
    r.label = c.at("controller").get<std::string>();
    r.seed = c.at("seed").get<std::uint64_t>();
    r.deterministic = c.at("deterministic").get<bool>();
    for (const std::string& p : sweep_paths) {
      r.parameters.push_back({p, c.at("parameters").at(p).get<std::string>(), ""});
    }
  } catch (const Json::exception& e) {
    throw Error((dir / "case.json").string() + ": not a case file: " + e.what());
  }
  if (ok) {
    const Json s = ReadJsonFile(dir / "summary.json");
    r.status = CaseStatus::kOk;
    for (const std::string& m : metrics) r.metrics.push_back(SummaryMetric(s, m));
    r.wall_time = Number(Find(ReadJsonFile(dir / "run.json"), {"wall_time_s"})).value_or(0);
  } else {
    const Json f = ReadJsonFile(dir / "failure.json");
    const std::optional<CaseStatus> status = ParseEnum<CaseStatus>(f.value("status", ""));
    SCARA_THROW_UNLESS(status && *status != CaseStatus::kOk,
                       (dir / "failure.json").string() << ": no failure status (failed, crashed or timeout)");
    r.status = *status;
    r.detail = f.value("detail", "");
    r.wall_time = f.value("wall_time_s", 0.0);
    r.metrics.assign(metrics.size(), std::nullopt);
  }
  return r;
}

Json ResultsJson(const CampaignResult& r) {
  Json rows = Json::array();
  for (const CaseResult& c : r.rows) {
    Json metrics = Json::object();
    for (std::size_t i = 0; i < r.metrics.size(); ++i) {
      metrics[r.metrics[i]] = c.metrics[i] ? Json(*c.metrics[i]) : Json(nullptr);
    }
    rows.push_back(Json{{"case", c.id},
                        {"index", c.index},
                        {"controller", c.label},
                        {"parameters", ParametersJson(c.parameters)},
                        {"seed", c.seed},
                        {"deterministic", c.deterministic},
                        {"status", ToString(c.status)},
                        {"detail", c.detail},
                        {"wall_time_s", c.wall_time},
                        {"metrics", std::move(metrics)}});
  }
  Json j = IdentityJson(r.identity);
  j["shard"] = {{"index", r.shard_index}, {"count", r.shard_count}};
  j["cases_in_folder"] = r.cases_in_folder;
  j["cases_finished"] = r.rows.size();
  j["cases_missing"] = r.missing;
  j["interrupted"] = r.interrupted;
  j["sweep_paths"] = r.sweep_paths;
  j["metrics"] = r.metrics;
  j["rows"] = std::move(rows);
  return j;
}

void WriteResults(const fs::path& dir, const CampaignResult& r) {
  OutputFiles files;
  WriteResultsCsv(files.Add((dir / "results.csv").string()), r);
  files.Add((dir / "results.json").string()) << ResultsJson(r).dump(1) << "\n";
  files.Commit();
}

struct Running {
  const ExperimentCase* c;
  fs::path dir;
  std::unique_ptr<internal::ChildProcess> process;
};

// Records how a case's process ended: run.json beside a summary, or failure.json. Returns false, recording
// nothing, when it was stopped by a request to stop (SIGTERM, SIGINT, SIGHUP: a cluster's time limit, a
// Ctrl-C, a closed terminal): such a case has not finished, and a resume runs it again.
bool RecordEnd(const Running& r) {
  const internal::ChildExit& e = r.process->exit();
  const double wall = r.process->wall_time();
  if (!e.timed_out && e.exited && e.code == 0 && fs::exists(r.dir / "summary.json")) {
    WriteJsonFile(r.dir / "run.json", Json{{"wall_time_s", wall}});
    return true;
  }
  if (!e.timed_out && !e.exited && (e.signal == SIGTERM || e.signal == SIGINT || e.signal == SIGHUP)) {
    fs::remove(r.dir / "summary.json");
    return false;
  }
  CaseStatus status = CaseStatus::kFailed;
  std::ostringstream detail;
  if (e.timed_out) {
    status = CaseStatus::kTimeout;
    detail << "stopped after " << std::setprecision(3) << wall << " s of wall clock";
  } else if (!e.exited) {
    status = CaseStatus::kCrashed;
    detail << "killed by signal " << e.signal << " (" << strsignal(e.signal) << ")";
  } else {
    detail << "exit code " << e.code;
  }
  const std::string last = LastLine(r.dir / "output.txt");
  if (!last.empty()) detail << ": " << last;
  fs::remove(r.dir / "summary.json");
  WriteJsonFile(r.dir / "failure.json",
                Json{{"status", ToString(status)}, {"detail", detail.str()}, {"wall_time_s", wall}});
  return true;
}

}  // namespace

std::vector<std::optional<double>> SummaryMetrics(const std::string& summary_json,
                                                  const std::vector<std::string>& metrics) {
  Json s;
  try {
    s = Json::parse(summary_json);
  } catch (const Json::exception& e) {
    throw Error(std::string("a run summary: not valid JSON: ") + e.what());
  }
  std::vector<std::optional<double>> out;
  for (const std::string& m : metrics) out.push_back(SummaryMetric(s, m));
  return out;
}

std::string CasesFingerprint(const std::vector<ExperimentCase>& cases) {
  std::uint64_t h = 14695981039346656037ull;
  for (const ExperimentCase& c : cases) {
    for (const std::string& field : {c.id, c.label, c.controller, std::to_string(c.seed), c.robot_yaml,
                                     c.scenario_yaml}) {
      Mix(&h, field);
    }
    for (const ParameterValue& p : c.parameters) {
      Mix(&h, p.path);
      Mix(&h, p.value);
    }
  }
  return Hex64(h);
}

std::vector<ExperimentCase> ShardCases(const std::vector<ExperimentCase>& cases, int index, int count) {
  SCARA_THROW_UNLESS(count >= 1 && index >= 0 && index < count,
                     "--shard: expected I/N with 1 <= I <= N, got " << index + 1 << "/" << count);
  // Dealt round-robin in a fixed shuffled order (by a hash of each case's id), not by index: neighbouring
  // cases differ in controller and seed, so dealing by index would give whole shards one controller.
  std::vector<std::pair<std::uint64_t, std::size_t>> order;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    std::uint64_t h = 14695981039346656037ull;
    Mix(&h, cases[i].id);
    order.emplace_back(h, i);
  }
  std::sort(order.begin(), order.end());
  std::vector<std::size_t> mine;
  for (std::size_t k = static_cast<std::size_t>(index); k < order.size(); k += static_cast<std::size_t>(count)) {
    mine.push_back(order[k].second);
  }
  std::sort(mine.begin(), mine.end());  // run in the cases' own order
  std::vector<ExperimentCase> out;
  for (std::size_t i : mine) out.push_back(cases[i]);
  return out;
}

void WriteResultsCsv(std::ostream& out, const CampaignResult& r) {
  // Values with commas or quotes (a flow list) are quoted.
  const auto field = [](const std::string& v) {
    if (v.find_first_of(",\"\n") == std::string::npos) return v;
    std::string q = "\"";
    for (char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  out << "case,controller";
  for (const std::string& p : r.sweep_paths) out << "," << field(p);
  out << ",seed,status,wall_time_s";
  for (const std::string& m : r.metrics) out << "," << m;
  out << "\n" << std::setprecision(10);
  for (const CaseResult& c : r.rows) {
    out << c.id << "," << field(c.label);
    for (const ParameterValue& p : c.parameters) out << "," << field(p.value);
    out << "," << c.seed << "," << ToString(c.status) << "," << c.wall_time;
    for (const std::optional<double>& m : c.metrics) {
      out << ",";
      if (m) out << *m;
    }
    out << "\n";
  }
}

CampaignResult RunCampaign(const ExperimentFile& experiment, const std::vector<ExperimentCase>& all_cases,
                           const CampaignOptions& options) {
  SCARA_THROW_UNLESS(!options.executable.empty(), "RunCampaign: no program to run the cases with");
  SCARA_THROW_UNLESS(options.jobs >= 0, "--jobs: expected a number of processes >= 1, got " << options.jobs);
  const std::vector<ExperimentCase> cases = ShardCases(all_cases, options.shard_index, options.shard_count);
  CampaignResult result;
  result.identity = {experiment.name, CasesFingerprint(all_cases), SourceRevision(),
                     static_cast<int>(all_cases.size())};
  result.shard_index = options.shard_index;
  result.shard_count = options.shard_count;
  result.metrics = experiment.metrics;
  for (const SweepAxis& a : experiment.sweep) result.sweep_paths.insert(result.sweep_paths.end(), a.paths.begin(), a.paths.end());
  result.cases_in_folder = static_cast<int>(cases.size());

  const fs::path dir = options.output_dir;
  const fs::path campaign_file = dir / "campaign.json";
  if (fs::exists(campaign_file)) {
    const Json old = ReadJsonFile(campaign_file);
    const CampaignIdentity id = IdentityOf(old, campaign_file);
    SCARA_THROW_UNLESS(id.experiment == result.identity.experiment && id.fingerprint == result.identity.fingerprint,
                       dir.string() << " holds another campaign (" << id.experiment << ", cases " << id.fingerprint
                                    << ") than " << experiment.path << " (" << result.identity.experiment
                                    << ", cases " << result.identity.fingerprint
                                    << "): use another --output-dir");
    SCARA_THROW_UNLESS(id.revision == result.identity.revision,
                       dir.string() << " was run by revision " << id.revision << ", this program is revision "
                                    << result.identity.revision
                                    << ": results of two revisions are not mixed; use another --output-dir");
    const int index = old.value("/shard/index"_json_pointer, -1), count = old.value("/shard/count"_json_pointer, -1);
    SCARA_THROW_UNLESS(index == options.shard_index && count == options.shard_count,
                       dir.string() << " holds shard " << index + 1 << "/" << count << ", not shard "
                                    << options.shard_index + 1 << "/" << options.shard_count);
  }
  fs::create_directories(dir / "cases");
  std::vector<std::string> ids;
  for (const ExperimentCase& c : cases) ids.push_back(c.id);
  WriteJsonFile(campaign_file, CampaignJson(result, ids));
  WriteTextFile(dir / "experiment.yaml", experiment.text);

  // The cases to run: not finished, or failed and retried. Their folders get the resolved files first.
  std::vector<const ExperimentCase*> pending;
  for (const ExperimentCase& c : cases) {
    const fs::path case_dir = dir / "cases" / c.id;
    const bool retry = options.retry_failed && fs::exists(case_dir / "failure.json");
    if (Finished(case_dir) && !retry) {
      ++result.resumed;
      continue;
    }
    fs::create_directories(case_dir);
    OutputFiles files;
    files.Add((case_dir / "robot.yaml").string()) << c.robot_yaml;
    files.Add((case_dir / "scenario.yaml").string()) << c.scenario_yaml;
    files.Add((case_dir / "case.json").string()) << CaseJson(result.identity, experiment, c).dump(1) << "\n";
    files.Commit();
    pending.push_back(&c);
  }

  const int jobs = options.jobs > 0 ? options.jobs : std::max(1u, std::thread::hardware_concurrency());
  const double timeout = options.case_timeout.value_or(experiment.case_timeout);
  const auto start = std::chrono::steady_clock::now();
  CampaignProgress progress;
  progress.total = static_cast<int>(cases.size());
  progress.done = result.resumed;
  std::vector<Running> running;
  std::size_t next = 0;
  const auto report = [&] {
    progress.elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int left = progress.total - progress.done;
    // From this call's throughput so far (which counts the parallelism and the cases run alone).
    progress.remaining = result.ran > 0 ? progress.elapsed / result.ran * left : -1;
    if (options.progress) options.progress(progress);
  };
  report();
  while (next < pending.size() || !running.empty()) {
    if (options.interrupt && options.interrupt->load()) {
      for (Running& r : running) r.process->Stop(std::chrono::seconds(2));  // unfinished: not recorded
      running.clear();
      result.interrupted = true;
      break;
    }
    // A wall-clock case runs alone: it starts when nothing else runs, and nothing starts beside it.
    const bool alone_running = std::any_of(running.begin(), running.end(),
                                           [](const Running& r) { return !r.c->deterministic; });
    while (next < pending.size() && static_cast<int>(running.size()) < jobs && !alone_running) {
      const ExperimentCase& c = *pending[next];
      if (!c.deterministic && !running.empty()) break;
      const fs::path case_dir = dir / "cases" / c.id;
      // What an earlier attempt left (a retried failure, an interrupted run) goes just before the new one.
      for (const char* old : {"failure.json", "run.json", "summary.json", "output.txt"}) fs::remove(case_dir / old);
      Running r{&c, case_dir, nullptr};
      r.process = std::make_unique<internal::ChildProcess>(
          Command(options.executable, c, experiment.log_every, "."), case_dir.string(), "output.txt",
          std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(timeout)));
      running.push_back(std::move(r));
      ++next;
      if (!c.deterministic) break;
    }
    bool any = false;
    for (auto it = running.begin(); it != running.end();) {
      if (!it->process->Poll()) {
        ++it;
        continue;
      }
      // A case that ended as the interrupt came was most likely stopped by the same signal: not recorded.
      if (!(options.interrupt && options.interrupt->load()) && RecordEnd(*it)) {
        any = true;
        ++result.ran;
        ++progress.done;
        progress.failed += fs::exists(it->dir / "failure.json");
      }
      it = running.erase(it);
    }
    if (any) {
      report();
    } else {
      // The next poll: in 20 ms, or at the nearest deadline, so that a case still running at its deadline is
      // stopped as timed out then, not let finish before the poll after it.
      auto wake = std::chrono::steady_clock::now() + std::chrono::milliseconds(20);
      for (const Running& r : running) wake = std::min(wake, r.process->deadline());
      std::this_thread::sleep_until(wake);
    }
  }

  for (const ExperimentCase& c : cases) {
    std::optional<CaseResult> row = ReadCaseResult(dir / "cases" / c.id, result.metrics, result.sweep_paths);
    if (row) result.rows.push_back(std::move(*row));
  }
  result.missing = result.cases_in_folder - static_cast<int>(result.rows.size());
  WriteResults(dir, result);
  return result;
}

CampaignResult ReadCampaign(const std::string& folder) {
  const fs::path dir = folder;
  const fs::path campaign_file = dir / "campaign.json";
  SCARA_THROW_UNLESS(fs::exists(campaign_file), folder << ": not a campaign folder (no campaign.json)");
  const Json j = ReadJsonFile(campaign_file);
  CampaignResult r;
  r.identity = IdentityOf(j, campaign_file);
  try {
    r.shard_index = j.at("shard").at("index").get<int>();
    r.shard_count = j.at("shard").at("count").get<int>();
    r.sweep_paths = j.at("sweep_paths").get<std::vector<std::string>>();
    r.metrics = j.at("metrics").get<std::vector<std::string>>();
    const std::vector<std::string> ids = j.at("cases").get<std::vector<std::string>>();
    r.cases_in_folder = static_cast<int>(ids.size());
    for (const std::string& id : ids) {
      std::optional<CaseResult> row = ReadCaseResult(dir / "cases" / id, r.metrics, r.sweep_paths);
      if (row) r.rows.push_back(std::move(*row));
    }
    r.missing = r.cases_in_folder - static_cast<int>(r.rows.size());
  } catch (const Json::exception& e) {
    throw Error(campaign_file.string() + ": not a campaign file: " + e.what());
  }
  return r;
}

CampaignResult MergeCampaigns(const std::vector<std::string>& dirs, const std::string& output_dir,
                              bool allow_missing) {
  SCARA_THROW_UNLESS(!dirs.empty(), "merge: expected at least one campaign folder");
  std::vector<CampaignResult> parts;
  std::vector<std::vector<std::string>> meant;
  for (const std::string& d : dirs) {
    parts.push_back(ReadCampaign(d));
    meant.push_back(ReadJsonFile(fs::path(d) / "campaign.json").at("cases").get<std::vector<std::string>>());
    const CampaignIdentity& a = parts.front().identity;
    const CampaignIdentity& b = parts.back().identity;
    SCARA_THROW_UNLESS(a.experiment == b.experiment && a.fingerprint == b.fingerprint,
                       "merge: " << d << " holds another experiment (" << b.experiment << ", cases " << b.fingerprint
                                 << ") than " << dirs.front() << " (" << a.experiment << ", cases " << a.fingerprint
                                 << ")");
    SCARA_THROW_UNLESS(a.revision == b.revision, "merge: " << d << " was run by revision " << b.revision << ", "
                                                           << dirs.front() << " by " << a.revision);
    SCARA_THROW_UNLESS(parts.back().metrics == parts.front().metrics && parts.back().sweep_paths == parts.front().sweep_paths,
                       "merge: " << d << " has other result columns than " << dirs.front());
  }
  std::map<std::string, std::size_t> owner;  // case id -> the folder meant to hold it
  for (std::size_t i = 0; i < parts.size(); ++i) {
    for (const std::string& id : meant[i]) {
      const auto [it, inserted] = owner.emplace(id, i);
      SCARA_THROW_UNLESS(inserted, "merge: case " << id << " is in both " << dirs[it->second] << " and " << dirs[i]
                                                  << " (the same shard twice?)");
    }
  }
  std::size_t finished = 0;
  for (const CampaignResult& p : parts) finished += p.rows.size();
  const int missing = parts.front().identity.cases_total - static_cast<int>(finished);
  SCARA_THROW_UNLESS(allow_missing || missing == 0,
                     "merge: " << missing << " of the " << parts.front().identity.cases_total
                               << " cases are in none of the folders or not finished (a shard missing or "
                                  "interrupted?); --allow-missing merges what there is");
  const fs::path out = output_dir;
  for (const std::string& d : dirs) {
    SCARA_THROW_UNLESS(!fs::exists(out) || !fs::equivalent(out, d), "merge: the output folder " << output_dir
                                                                       << " is one of the inputs");
  }
  SCARA_THROW_UNLESS(!fs::exists(out / "campaign.json"),
                     "merge: " << output_dir << " already holds a campaign; merge into a new folder");
  CampaignResult merged = parts.front();
  merged.shard_index = 0;
  merged.shard_count = 1;
  merged.rows.clear();
  merged.ran = merged.resumed = 0;
  merged.cases_in_folder = merged.identity.cases_total;
  fs::create_directories(out / "cases");
  for (std::size_t i = 0; i < parts.size(); ++i) {
    for (const std::string& id : meant[i]) {
      const fs::path from = fs::path(dirs[i]) / "cases" / id;
      if (fs::exists(from)) fs::copy(from, out / "cases" / id, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    }
    merged.rows.insert(merged.rows.end(), parts[i].rows.begin(), parts[i].rows.end());
  }
  std::sort(merged.rows.begin(), merged.rows.end(), [](const CaseResult& a, const CaseResult& b) { return a.index < b.index; });
  // The merged folder holds every case of the experiment: a later `experiment run` into it resumes the
  // missing ones.
  std::vector<std::string> ids;
  for (int i = 0; i < merged.identity.cases_total; ++i) ids.push_back(CaseId(i));
  Json campaign = CampaignJson(merged, ids);
  campaign["merged_from"] = dirs;
  WriteJsonFile(out / "campaign.json", campaign);
  fs::copy_file(fs::path(dirs.front()) / "experiment.yaml", out / "experiment.yaml",
                fs::copy_options::overwrite_existing);
  merged.missing = missing;
  WriteResults(out, merged);
  return merged;
}

}  // namespace scara
