// Experiment files (experiments/*.yaml): a base robot file and scenario, the controllers to compare, the
// swept parameters, the plant seeds, the run length, the metrics and the report's figures — read as strictly
// as the robot file, and expanded into cases whose robot file and scenario are resolved and validated before
// anything runs. docs/experiments.md describes the format.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace scara {

// One value set at a dotted path: `robot.<key of the robot file>` or `scenario.<key of the scenario>`, list
// elements by index (`scenario.initial.tilt[0]`). The value is YAML text (a number, a word, a flow list).
struct ParameterValue {
  std::string path;
  std::string value;
  std::string where;  // "<experiment file>:<line>" of the value, for errors
};

struct ExperimentController {
  std::string label;       // names the controller in the results (unique within the file)
  std::string controller;  // what `run --controller` takes: lqr or mpc
  std::vector<ParameterValue> set;  // its options: overrides of the robot file (e.g. robot.control.mpc.mode)
};

// One axis of the grid: one key, or several keys whose values are linked (zipped: the k-th value of each
// goes together). The grid is the product of the axes.
struct SweepAxis {
  std::vector<std::string> paths;
  std::vector<std::vector<std::string>> values;  // values[key][point], YAML text
  std::vector<std::string> where;                // the line of each key
  std::size_t size() const { return values.empty() ? 0 : values.front().size(); }
};

// A figure of the report (scripts/experiment_report.py draws it).
struct ReportFigure {
  std::string plot;    // heatmap, lines, responses, workspace, phase_plane, solve_times
  std::string x, y;    // sweep paths (heatmap: both; lines: x)
  std::string metric;  // a metric name (heatmap, lines)
  std::string title;
};

struct ExperimentFile {
  std::string path;      // as given
  std::string text;      // the whole file
  std::string name;      // the file's stem: the campaign's name
  std::string question;  // what the experiment asks, for the report
  std::string robot_path, scenario_path;  // the base files, resolved against the experiment file's folder
  std::string robot_where, scenario_where;  // "<file>:<line>" of their keys, for errors
  double duration = 0;   // s, every case's run length (0: the scenario's)
  std::vector<ParameterValue> set;  // values every case gets (before its controller's and the sweep's)
  std::vector<ExperimentController> controllers;
  std::vector<SweepAxis> sweep;
  std::vector<std::uint64_t> seeds;  // plant.seed of each case
  int log_every = 10;                // samples between the log rows a case keeps (0: no log)
  double case_timeout = 600;         // s of wall clock a case may take before it is stopped and recorded so
  std::vector<std::string> metrics;  // the results' metric columns (MetricNames() by default)
  std::vector<ReportFigure> report;
};

// One run of the campaign: its controller, its point of the grid and its seed, with the resolved files.
struct ExperimentCase {
  int index = 0;
  std::string id;                          // "c0007": the case's folder
  std::string label, controller;           // ExperimentController::label, ::controller
  std::vector<ParameterValue> parameters;  // the sweep's values for this case, in the axes' order
  std::uint64_t seed = 0;
  std::string robot_yaml, scenario_yaml;   // the resolved robot file and scenario, validated
  // False when the case runs on the wall clock (the threaded NMPC): its results vary from run to run, and
  // the campaign runs it with nothing beside it.
  bool deterministic = true;
};

// The id of the case with this index: "c0007" (at least four digits).
std::string CaseId(int index);

// The metrics a case reports (docs/experiments.md "Metrics"), in the results' column order.
const std::vector<std::string>& MetricNames();
// The metrics that measure the computer rather than the control (solve and compute times): they differ
// between two runs of the same case.
bool IsWallClockMetric(const std::string& metric);

// Loads and validates an experiment file; `controllers` lists the names `run --controller` accepts. Throws
// scara::Error naming file, line, key and rule: unknown keys, an empty sweep, a value of the wrong type, a
// controller that does not exist, a figure naming a key that is not swept.
ExperimentFile LoadExperimentFile(const std::string& path, const std::vector<std::string>& controllers);
ExperimentFile ParseExperimentFile(const std::string& text, const std::string& path,
                                   const std::vector<std::string>& controllers);

// The grid's cases in a fixed order (points of the grid in the axes' order, the last axis fastest; then
// seeds; then controllers), each with its robot file and scenario resolved and checked by the robot file's
// and the scenario's own rules. Throws scara::Error naming the case's values and their lines when one is
// rejected (a dotted path that does not exist, a value out of range).
std::vector<ExperimentCase> ExpandCases(const ExperimentFile& experiment);

// The case's plain-text description: "controller lqr, scenario.initial.tilt[0]=0.1, seed 3".
std::string DescribeCase(const ExperimentCase& c);

}  // namespace scara
