#include "scara/params/experiment_file.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <set>
#include <sstream>

#include "scara/common/error.h"
#include "scara/params/params.h"
#include "scara/params/scenario.h"
#include "yaml_reader.h"

namespace scara {
namespace {

using internal::YamlValue;

// Beyond this many cases a grid is a typo (a linspace count), not a campaign.
constexpr std::size_t kMaxCases = 1000000;

const std::vector<std::string> kFigureKinds = {"heatmap", "lines", "responses", "workspace", "phase_plane",
                                               "solve_times"};

// The YAML text of one value, as it will be written into the resolved file and shown in the results.
std::string ValueText(const YAML::Node& node) {
  YAML::Emitter out;
  if (node.IsScalar()) {
    if (node.Tag() != "!") return node.Scalar();  // a plain scalar: a number or a word
    out << YAML::DoubleQuoted << node.Scalar();  // a quoted one stays a string
    return out.c_str();
  }
  out << YAML::Flow << node;
  return out.c_str();
}

std::string NumberText(double v) {
  std::ostringstream out;
  out << std::setprecision(12) << v;
  return out.str();
}

std::string Where(const YamlValue& v) {
  const YAML::Mark mark = v.node().Mark();
  return v.file() + (mark.line >= 0 ? ":" + std::to_string(mark.line + 1) : std::string());
}

// One step of a dotted path: a key and the list indices after it (`tilt[0]`: key tilt, indices {0}).
struct PathStep {
  std::string key;
  std::vector<std::size_t> indices;
};

// "robot.control.mpc.horizon" -> document "robot", steps control, mpc, horizon. Throws naming `where`.
std::vector<PathStep> SplitPath(const std::string& path, std::string* document, const std::string& where) {
  const auto bad = [&](const std::string& why) {
    throw Error(where + ": the path '" + path + "' " + why +
                " (expected robot.<key>... or scenario.<key>..., list elements as key[i])");
  };
  std::vector<PathStep> steps;
  std::stringstream in(path);
  std::string part;
  bool first = true;
  while (std::getline(in, part, '.')) {
    if (first) {
      if (part != "robot" && part != "scenario") bad("starts with neither 'robot' nor 'scenario'");
      *document = part;
      first = false;
      continue;
    }
    PathStep step;
    const std::size_t bracket = part.find('[');
    step.key = part.substr(0, bracket);
    if (step.key.empty() ||
        !std::all_of(step.key.begin(), step.key.end(), [](char c) { return std::isalnum(c) || c == '_'; })) {
      bad("has an empty or malformed key '" + part + "'");
    }
    for (std::size_t at = bracket; at != std::string::npos; at = part.find('[', at)) {
      const std::size_t close = part.find(']', at);
      const std::string digits = close == std::string::npos ? "" : part.substr(at + 1, close - at - 1);
      if (digits.empty() || digits.size() > 6 || !std::all_of(digits.begin(), digits.end(), ::isdigit)) {
        bad("has a malformed index (a whole number of at most 6 digits)");
      }
      step.indices.push_back(std::stoul(digits));
      at = close + 1;
      if (at < part.size() && part[at] != '[') bad("has text after an index");
    }
    steps.push_back(step);
  }
  if (first || steps.empty()) bad("names no key");
  return steps;
}

// The path written back from its steps: "robot.a.b[0]" (so that tilt[00] and tilt[0] are one path).
std::string CanonicalPath(const std::string& document, const std::vector<PathStep>& steps) {
  std::string out = document;
  for (const PathStep& s : steps) {
    out += "." + s.key;
    for (std::size_t i : s.indices) out += "[" + std::to_string(i) + "]";
  }
  return out;
}

// True when `a` names `b` or a mapping or list that holds it (a value set at `a` would replace `b`'s).
bool Covers(const std::string& a, const std::string& b) {
  return b.compare(0, a.size(), a) == 0 && (b.size() == a.size() || b[a.size()] == '.' || b[a.size()] == '[');
}

// Sets `value` at `steps` inside `root`. A missing key is added (the file's own rules then decide whether it
// is allowed); a plain word on the way (`sensors: nominal`, `true_parameters: nominal`) becomes a mapping;
// an index must name an existing list element.
void SetAtPath(YAML::Node root, const std::vector<PathStep>& steps, const std::string& value,
               const std::string& path, const std::string& where) {
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw Error(where + ": '" + path + "': the value '" + value + "' is not valid YAML: " + e.msg);
  }
  YAML::Node current = root;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const PathStep& step = steps[i];
    if (current.IsSequence()) {
      throw Error(where + ": '" + path + "': '" + step.key + "' is looked up in a list, not a mapping");
    }
    if (!current.IsMap()) current = YAML::Node(YAML::NodeType::Map);  // a plain word: now a mapping
    const bool last_key = i + 1 == steps.size();
    if (!current[step.key].IsDefined() && !(last_key && step.indices.empty())) {
      if (!step.indices.empty()) {
        throw Error(where + ": '" + path + "': the key '" + step.key + "' does not exist, so it has no element " +
                    std::to_string(step.indices.front()));
      }
      current[step.key] = YAML::Node(YAML::NodeType::Map);
    }
    YAML::Node next = current[step.key];
    for (std::size_t index : step.indices) {
      if (!next.IsSequence() || index >= next.size()) {
        throw Error(where + ": '" + path + "': element " + std::to_string(index) + " of '" + step.key +
                    "' does not exist (" +
                    (next.IsSequence() ? "the list has " + std::to_string(next.size()) + " elements"
                                       : std::string("it is not a list")) +
                    ")");
      }
      YAML::Node element = next[index];
      next.reset(element);
    }
    if (last_key) {
      next = parsed;
      return;
    }
    current.reset(next);
  }
}

std::string Emit(const YAML::Node& node) {
  YAML::Emitter out;
  out << node;
  return std::string(out.c_str()) + "\n";
}

// The base file at `path`, named by its key at `where` when it cannot be read or parsed.
YAML::Node LoadBase(const std::string& path, const std::string& where, const char* key) {
  try {
    const std::string text = internal::ReadTextFile(path);
    internal::ParseYaml(text, path);  // a syntax error names the file and line
    return YAML::Load(text);
  } catch (const Error& e) {
    throw Error(where + ": key '" + key + "': " + e.what());
  }
}

std::vector<std::string> ReadValues(const YamlValue& entry) {
  const bool has_values = entry.Has("values"), has_linspace = entry.Has("linspace");
  if (has_values == has_linspace) {
    entry.Fail("expected exactly one of 'values' (a list) and 'linspace' ([start, stop, count])");
  }
  std::vector<std::string> out;
  if (has_values) {
    const YamlValue values = entry.At("values");
    if (!values.node().IsSequence() || values.node().size() == 0) {
      values.Fail("expected a non-empty list of values (an empty sweep runs nothing)");
    }
    for (std::size_t i = 0; i < values.node().size(); ++i) out.push_back(ValueText(values.node()[i]));
    return out;
  }
  const YamlValue lin = entry.At("linspace");
  const std::vector<double> v = lin.Numbers();
  if (v.size() != 3 || v[2] != std::floor(v[2]) || v[2] < 1 || v[2] > 10000) {
    lin.Fail("expected [start, stop, count] with a whole count in [1, 10000]");
  }
  const int n = static_cast<int>(v[2]);
  if (n == 1 && v[0] != v[1]) lin.Fail("a count of 1 needs start == stop");
  const double scale = std::max(std::fabs(v[0]), std::fabs(v[1]));
  for (int k = 0; k < n; ++k) {
    double x = n == 1 ? v[0] : v[0] + (v[1] - v[0]) * k / (n - 1);
    if (std::fabs(x) < 1e-12 * scale) x = 0;  // a rounding residue where the range crosses zero
    out.push_back(NumberText(x));
  }
  return out;
}

// A mapping of dotted paths to values (`set:`); `reserved` is the rule for the seed's and the duration's paths.
std::vector<ParameterValue> ReadSet(const YamlValue& set) {
  if (!set.IsMap()) set.Fail("expected a mapping of dotted paths to values ({} for none)");
  std::vector<ParameterValue> out;
  for (const auto& kv : set.node()) {
    if (!kv.first.IsScalar()) set.Fail("expected dotted paths as keys");
    const std::string given = kv.first.Scalar();
    const YamlValue v = set.At(given);
    std::string document;
    const std::vector<PathStep> steps = SplitPath(given, &document, Where(v));
    out.push_back({CanonicalPath(document, steps), ValueText(v.node()), Where(v)});
  }
  return out;
}

// Every path of `paths` once, none inside another (set last, it would silently replace the other's value),
// and none that another key of the file owns.
void CheckPaths(const std::vector<ParameterValue>& paths) {
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const ParameterValue& a = paths[i];
    if (Covers(a.path, "robot.plant.seed") || Covers("robot.plant.seed", a.path)) {
      throw Error(a.where + ": key '" + a.path + "': the seed is set by 'seeds', not by a path");
    }
    for (std::size_t j = 0; j < i; ++j) {
      const ParameterValue& b = paths[j];
      if (a.path == b.path) {
        throw Error(a.where + ": key '" + a.path + "': set twice (also at " + b.where + ")");
      }
      if (Covers(a.path, b.path) || Covers(b.path, a.path)) {
        throw Error(a.where + ": key '" + a.path + "' and '" + b.path + "' (" + b.where +
                    ") overlap: one would replace the other's value");
      }
    }
  }
}

std::string RequireSweepKey(const YamlValue& v, const std::set<std::string>& swept, const char* what) {
  const std::string key = v.String();
  if (!swept.count(key)) {
    std::string list;
    for (const std::string& k : swept) list += (list.empty() ? "" : ", ") + k;
    v.Fail(std::string(what) + " must be a swept key (" + (list.empty() ? "the sweep is empty" : list) + ")");
  }
  return key;
}

}  // namespace

const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> names = {
      "balanced",          "fell",              "fall_time",           "duration",
      "pivot_settling_time", "final_pivot_error", "rms_pivot_error",   "max_tilt",
      "rms_tilt",          "limit_cycle_alpha", "limit_cycle_beta",    "max_workspace_violation",
      "peak_torque_1",     "peak_torque_2",     "rms_torque_1",        "rms_torque_2",
      "saturated_samples", "fallback_samples",  "solves",              "solves_at_max_iterations",
      "iterations_median", "iterations_max",    "solve_time_median",   "solve_time_p99",
      "solve_time_max",    "compute_time_median", "compute_time_p99"};
  return names;
}

bool IsWallClockMetric(const std::string& metric) {
  return metric.rfind("solve_time_", 0) == 0 || metric.rfind("compute_time_", 0) == 0;
}

ExperimentFile ParseExperimentFile(const std::string& text, const std::string& path,
                                   const std::vector<std::string>& controllers) {
  const YamlValue root = internal::ParseYaml(text, path);
  root.AllowOnly({"question", "robot", "scenario", "duration", "set", "controllers", "sweep", "seeds",
                  "log_every", "case_timeout", "metrics", "report"});
  ExperimentFile e;
  e.path = path;
  e.text = text;
  e.name = std::filesystem::path(path).stem().string();
  e.question = root.At("question").String();
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  e.robot_path = (folder / root.At("robot").String()).lexically_normal().string();
  e.robot_where = Where(root.At("robot"));
  e.scenario_path = (folder / root.At("scenario").String()).lexically_normal().string();
  e.scenario_where = Where(root.At("scenario"));
  const YamlValue duration = root.At("duration");
  e.duration = duration.IsWord("scenario") ? 0.0 : duration.Positive();

  e.set = ReadSet(root.At("set"));
  const auto duration_rule = [&e](const ParameterValue& p, bool per_controller) {
    if (p.path != "scenario.duration") return;
    if (per_controller) throw Error(p.where + ": key 'scenario.duration': the run length is the same for every controller");
    if (e.duration > 0) throw Error(p.where + ": key 'scenario.duration': the run length is the file's 'duration' "
                                    "(set 'duration: scenario' to set or sweep it here)");
  };
  for (const ParameterValue& p : e.set) duration_rule(p, false);

  const YamlValue list = root.At("controllers");
  if (!list.node().IsSequence() || list.node().size() == 0) list.Fail("expected a non-empty list of controllers");
  std::set<std::string> labels;
  for (std::size_t i = 0; i < list.node().size(); ++i) {
    const YamlValue c = list.Index(i, list.node().size(), "a controller");
    c.AllowOnly({"label", "controller", "set"});
    ExperimentController ec;
    ec.label = c.At("label").String();
    if (ec.label.empty() || !labels.insert(ec.label).second) c.At("label").Fail("labels must be unique words");
    ec.controller = c.At("controller").String();
    if (std::find(controllers.begin(), controllers.end(), ec.controller) == controllers.end()) {
      std::string known;
      for (const std::string& k : controllers) known += (known.empty() ? "" : ", ") + k;
      c.At("controller").Fail("unknown controller (expected one of: " + known + ")");
    }
    if (c.Has("set")) ec.set = ReadSet(c.At("set"));
    for (const ParameterValue& p : ec.set) duration_rule(p, true);
    e.controllers.push_back(ec);
  }

  const YamlValue sweep = root.At("sweep");
  if (!sweep.node().IsSequence()) sweep.Fail("expected a list of axes ([] for a single point)");
  std::vector<ParameterValue> sweep_keys;  // the sweep's paths, for the checks below
  for (std::size_t i = 0; i < sweep.node().size(); ++i) {
    const YamlValue a = sweep.Index(i, sweep.node().size(), "an axis");
    SweepAxis axis;
    std::vector<YamlValue> entries;
    if (a.Has("zip")) {
      a.AllowOnly({"zip"});
      const YamlValue zip = a.At("zip");
      if (!zip.node().IsSequence() || zip.node().size() < 2) zip.Fail("expected a list of at least 2 keys");
      for (std::size_t k = 0; k < zip.node().size(); ++k) entries.push_back(zip.Index(k, zip.node().size(), "a key"));
    } else {
      entries.push_back(a);
    }
    for (const YamlValue& entry : entries) {
      entry.AllowOnly({"key", "values", "linspace"});
      const YamlValue key = entry.At("key");
      std::string document;
      const std::string p = CanonicalPath(document, SplitPath(key.String(), &document, Where(key)));
      sweep_keys.push_back({p, "", Where(key)});
      duration_rule(sweep_keys.back(), false);
      axis.paths.push_back(p);
      axis.where.push_back(Where(key));
      axis.values.push_back(ReadValues(entry));
      if (axis.values.back().size() != axis.values.front().size()) {
        entry.Fail("linked (zipped) keys need lists of the same length (" +
                   std::to_string(axis.values.front().size()) + ")");
      }
    }
    e.sweep.push_back(axis);
  }
  // The paths one case gets: the file's, its controller's and the sweep's, each once and none inside another.
  for (const ExperimentController& c : e.controllers) {
    std::vector<ParameterValue> all = e.set;
    all.insert(all.end(), c.set.begin(), c.set.end());
    all.insert(all.end(), sweep_keys.begin(), sweep_keys.end());
    CheckPaths(all);
  }
  const YamlValue seeds = root.At("seeds");
  if (!seeds.node().IsSequence() || seeds.node().size() == 0) seeds.Fail("expected a non-empty list of seeds");
  for (std::size_t i = 0; i < seeds.node().size(); ++i) {
    const YamlValue s = seeds.Index(i, seeds.node().size(), "a seed");
    const std::int64_t seed = s.Integer();
    if (seed < 0) s.Fail("a seed is a whole number >= 0");
    if (std::find(e.seeds.begin(), e.seeds.end(), static_cast<std::uint64_t>(seed)) != e.seeds.end()) {
      s.Fail("each seed once");
    }
    e.seeds.push_back(static_cast<std::uint64_t>(seed));
  }
  std::size_t cases = e.controllers.size() * e.seeds.size();
  for (const SweepAxis& axis : e.sweep) {
    cases *= axis.size();
    if (cases > kMaxCases) sweep.Fail("the grid has more than " + std::to_string(kMaxCases) + " cases");
  }
  const YamlValue log_every = root.At("log_every");
  const std::int64_t every = log_every.Integer();
  if (every < 0 || every > 100000) log_every.Fail("expected samples between kept log rows in [0, 100000] (0: no log)");
  e.log_every = static_cast<int>(every);
  const YamlValue timeout = root.At("case_timeout");
  e.case_timeout = timeout.Positive();
  if (e.case_timeout > 1e6) timeout.Fail("expected at most 1e6 s of wall clock per case");

  const YamlValue metrics = root.At("metrics");
  if (metrics.IsWord("all")) {
    e.metrics = MetricNames();
  } else {
    if (!metrics.node().IsSequence() || metrics.node().size() == 0) {
      metrics.Fail("expected 'all' or a non-empty list of metric names");
    }
    for (std::size_t i = 0; i < metrics.node().size(); ++i) {
      const YamlValue m = metrics.Index(i, metrics.node().size(), "a metric");
      const std::string name = m.String();
      if (std::find(MetricNames().begin(), MetricNames().end(), name) == MetricNames().end()) {
        std::string known;
        for (const std::string& k : MetricNames()) known += (known.empty() ? "" : ", ") + k;
        m.Fail("unknown metric (expected one of: " + known + ")");
      }
      if (std::find(e.metrics.begin(), e.metrics.end(), name) != e.metrics.end()) m.Fail("each metric once");
      e.metrics.push_back(name);
    }
  }

  std::set<std::string> swept;
  for (const SweepAxis& a : e.sweep) swept.insert(a.paths.begin(), a.paths.end());
  const YamlValue report = root.At("report");
  if (!report.node().IsSequence()) report.Fail("expected a list of figures ([] for the tables only)");
  for (std::size_t i = 0; i < report.node().size(); ++i) {
    const YamlValue f = report.Index(i, report.node().size(), "a figure");
    ReportFigure fig;
    fig.plot = f.At("plot").String();
    if (std::find(kFigureKinds.begin(), kFigureKinds.end(), fig.plot) == kFigureKinds.end()) {
      f.At("plot").Fail("unknown figure (expected heatmap, lines, responses, workspace, phase_plane or "
                        "solve_times)");
    }
    const bool heatmap = fig.plot == "heatmap", lines = fig.plot == "lines";
    if (heatmap) {
      f.AllowOnly({"plot", "x", "y", "metric", "title"});
    } else if (lines) {
      f.AllowOnly({"plot", "x", "metric", "title"});
    } else {
      f.AllowOnly({"plot", "title"});
    }
    fig.title = f.At("title").String();
    if (heatmap || lines) {
      fig.x = RequireSweepKey(f.At("x"), swept, "x");
      if (heatmap) fig.y = RequireSweepKey(f.At("y"), swept, "y");
      if (heatmap && fig.x == fig.y) f.At("y").Fail("x and y must be different keys");
      const YamlValue m = f.At("metric");
      fig.metric = m.String();
      if (std::find(e.metrics.begin(), e.metrics.end(), fig.metric) == e.metrics.end()) {
        m.Fail("the metric must be one of the file's metrics");
      }
    }
    if ((fig.plot == "responses" || fig.plot == "workspace" || fig.plot == "phase_plane") && e.log_every == 0) {
      f.At("plot").Fail("needs the cases' logs (log_every > 0)");
    }
    e.report.push_back(fig);
  }
  return e;
}

ExperimentFile LoadExperimentFile(const std::string& path, const std::vector<std::string>& controllers) {
  return ParseExperimentFile(internal::ReadTextFile(path), path, controllers);
}

std::string CaseId(int index) {
  std::ostringstream id;
  id << "c" << std::setw(4) << std::setfill('0') << index;
  return id.str();
}

std::string DescribeCase(const ExperimentCase& c) {
  std::ostringstream out;
  out << "controller " << c.label;
  for (const ParameterValue& p : c.parameters) out << ", " << p.path << "=" << p.value;
  out << ", seed " << c.seed;
  return out.str();
}

std::vector<ExperimentCase> ExpandCases(const ExperimentFile& e) {
  const YAML::Node robot_base = LoadBase(e.robot_path, e.robot_where, "robot");
  const YAML::Node scenario_base = LoadBase(e.scenario_path, e.scenario_where, "scenario");
  std::size_t points = 1;
  for (const SweepAxis& a : e.sweep) points *= a.size();
  std::vector<ExperimentCase> cases;
  cases.reserve(points * e.seeds.size() * e.controllers.size());
  std::vector<std::size_t> at(e.sweep.size(), 0);  // the grid point: one index per axis
  for (std::size_t point = 0; point < points; ++point) {
    std::size_t rest = point;
    for (std::size_t a = e.sweep.size(); a-- > 0;) {
      at[a] = rest % e.sweep[a].size();
      rest /= e.sweep[a].size();
    }
    std::vector<ParameterValue> parameters;
    for (std::size_t a = 0; a < e.sweep.size(); ++a) {
      for (std::size_t k = 0; k < e.sweep[a].paths.size(); ++k) {
        parameters.push_back({e.sweep[a].paths[k], e.sweep[a].values[k][at[a]], e.sweep[a].where[k]});
      }
    }
    for (std::uint64_t seed : e.seeds) {
      for (const ExperimentController& controller : e.controllers) {
        ExperimentCase c;
        c.index = static_cast<int>(cases.size());
        c.id = CaseId(c.index);
        c.label = controller.label;
        c.controller = controller.controller;
        c.parameters = parameters;
        c.seed = seed;
        YAML::Node robot = YAML::Clone(robot_base), scenario = YAML::Clone(scenario_base);
        std::vector<ParameterValue> all = e.set;
        all.insert(all.end(), controller.set.begin(), controller.set.end());
        all.insert(all.end(), parameters.begin(), parameters.end());
        all.push_back({"robot.plant.seed", std::to_string(seed), e.path + " (seeds)"});
        if (e.duration > 0) all.push_back({"scenario.duration", NumberText(e.duration), e.path + " (duration)"});
        for (const ParameterValue& p : all) {
          std::string document;
          const std::vector<PathStep> steps = SplitPath(p.path, &document, p.where);
          SetAtPath(document == "robot" ? robot : scenario, steps, p.value, p.path, p.where);
        }
        c.robot_yaml = Emit(robot);
        c.scenario_yaml = Emit(scenario);
        try {
          const RobotFile file = ParseRobotFile(c.robot_yaml, "its resolved robot.yaml");
          ParseScenario(c.scenario_yaml, "its resolved scenario.yaml", file);
          c.deterministic =
              !(c.controller == "mpc" && file.control.mpc.schedule.mode == MpcParams::Mode::kThreaded);
        } catch (const Error& err) {
          std::ostringstream values;
          for (const ParameterValue& p : all) values << "\n  " << p.path << " = " << p.value << "  (" << p.where << ")";
          throw Error(e.path + ": case " + c.id + " (" + DescribeCase(c) + ") is rejected: " + err.what() +
                      "\nits values:" + values.str());
        }
        cases.push_back(std::move(c));
      }
    }
  }
  return cases;
}

}  // namespace scara
