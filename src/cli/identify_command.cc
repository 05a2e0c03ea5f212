// `scara-balance identify friction` and `identify inertia`: the identification experiments on the plant (or,
// for friction, a recorded measurement file), their fits, a parameter file the controllers read, and with
// --plots the data, a JSON summary and the figures (docs/identification.md).
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/ident/friction_measurement.h"
#include "scara/ident/polygon_fit.h"
#include "scara/io/csv.h"
#include "scara/params/params.h"

namespace scara::cli {
namespace {

void WritePolygonYaml(std::ostream& yaml, const std::array<PolygonFit, 2>& fits, const std::string& origin) {
  yaml << std::setprecision(8)
       << "# Friction polygons (5 segments per joint, joint side) identified by `scara-balance identify "
          "friction`\n"
       << "# from " << origin << ".\n"
       << "friction_compensation:\n";
  for (int j = 0; j < 2; ++j) {
    yaml << "  joint" << j + 1 << ": {velocity: [";
    for (int k = 0; k < 6; ++k) yaml << (k ? ", " : "") << fits[j].polygon.velocity[k];
    yaml << "], torque: [";
    for (int k = 0; k < 6; ++k) yaml << (k ? ", " : "") << fits[j].polygon.torque[k];
    yaml << "]}   # rad/s, N m\n";
  }
}

std::function<int()> AddIdentifyFriction(CLI::App& cmd) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string measurements;
    std::string output;
    std::string plots;
    std::string polygon = "anchored";
    double sticking_velocity = PolygonFitOptions{}.sticking_velocity;
    int repeats = 3;
  };
  auto o = std::make_shared<Options>();
  CLI::App* fr = cmd.add_subcommand(
      "friction",
      "Constant-torque friction runs and breakaway ramps on the plant (Fig. 4), or a recorded measurement "
      "file, and a Ceres fit of the 5-segment polygon (Fig. 5)");
  CLI::Option* params = fr->add_option("--params", o->params, "Robot parameter file (YAML); its plant is measured")
                            ->capture_default_str();
  fr->add_option("--measurements", o->measurements,
                 "Fit this friction measurement file (CSV, as written to --plots DIR/measurements.csv) instead "
                 "of measuring the plant")
      ->excludes(params);
  fr->add_option(
        "--output", o->output,
        "Friction file to write (YAML with friction_compensation: joint1/joint2 polygons), usable as "
        "`scara-balance run --friction FILE`")
      ->required();
  fr->add_option("--plots", o->plots,
                 "Folder for measurements.csv, means.csv, breakaway.csv, polygon.csv, summary.json and the "
                 "figure friction_identification.png (Figs. 4 and 5)");
  fr->add_option("--polygon", o->polygon,
                 "anchored: the middle segment rises to the measured breakaway torque at +-sticking velocity "
                 "(for control); paper: fitted to the steady data alone, free inner breakpoints (Fig. 5)")
      ->check(CLI::IsMember({"anchored", "paper"}))
      ->capture_default_str();
  fr->add_option("--sticking-velocity", o->sticking_velocity,
                 "rad/s, anchored polygon: where the middle segment reaches the breakaway torque")
      ->capture_default_str();
  fr->add_option("--repeats", o->repeats, "Runs of the plant per joint (each with its own friction variation)")
      ->capture_default_str();
  return [o]() {
    SCARA_THROW_UNLESS(o->repeats >= 1 && o->repeats <= 100,
                       "--repeats: must lie in [1, 100], got " << o->repeats);
    SCARA_THROW_UNLESS(o->sticking_velocity > 0, "--sticking-velocity: must be > 0 rad/s, got "
                                                     << o->sticking_velocity);
    FrictionMeasurements data;
    std::string origin;
    if (!o->measurements.empty()) {
      data = ReadFrictionMeasurements(o->measurements);
      origin = "the measurement file " + o->measurements;
    } else {
      const RobotFile robot = LoadRobotFile(o->params);
      SCARA_THROW_UNLESS(robot.plant.friction.enabled,
                         o->params << ": key 'plant.friction' is 'none': there is no friction to identify");
      for (int j = 0; j < 2; ++j) {
        FrictionMeasurementPlan plan = DefaultFrictionMeasurementPlan(robot, j);
        plan.repeats = o->repeats;
        for (const FrictionPoint& p : MeasureFriction(robot.plant, j, plan)) data.steady.push_back(p);
        if (o->polygon == "anchored") {
          for (const BreakawayPoint& p : MeasureBreakaway(robot.plant, j, plan)) data.breakaway.push_back(p);
        }
      }
      origin = "the plant of " + o->params + ", " + std::to_string(o->repeats) + " repeats";
    }
    const std::string source = o->measurements.empty() ? o->params : o->measurements;
    std::array<std::vector<FrictionSample>, 2> means;
    std::array<BreakawayTorque, 2> breakaway;
    std::array<PolygonFit, 2> fits;
    PolygonFitOptions fit_options;
    fit_options.sticking_velocity = o->sticking_velocity;
    for (int j = 0; j < 2; ++j) {
      const std::string what = source + ", joint " + std::to_string(j + 1);
      means[j] = MeanSamples(data.steady, j);
      if (o->polygon == "anchored") {
        breakaway[j] = MeanBreakaway(data.breakaway, j);
        fits[j] = FitFrictionPolygon(means[j], breakaway[j], fit_options, what);
      } else {
        fits[j] = FitFrictionPolygon(means[j], fit_options, what);
      }
    }
    std::vector<std::unique_ptr<AtomicFileWriter>> files;
    files.push_back(std::make_unique<AtomicFileWriter>(o->output));
    WritePolygonYaml(files.back()->stream(), fits, origin + ", " + o->polygon + " polygon");
    if (!o->plots.empty()) {
      std::filesystem::create_directories(o->plots);
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/measurements.csv"));
      WriteFrictionMeasurements(files.back()->stream(), data);
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/means.csv"));
      std::ostream& mm = files.back()->stream();
      mm << "joint,torque,velocity\n";
      for (int j = 0; j < 2; ++j) {
        for (const FrictionSample& s : means[j]) mm << j + 1 << "," << s.torque << "," << s.velocity << "\n";
      }
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/polygon.csv"));
      std::ostream& pc = files.back()->stream();
      pc << "joint,velocity,torque,velocity_std,torque_std\n";
      for (int j = 0; j < 2; ++j) {
        for (int k = 0; k < 6; ++k) {
          pc << j + 1 << "," << fits[j].polygon.velocity[k] << "," << fits[j].polygon.torque[k] << ","
             << fits[j].velocity_std[k] << "," << fits[j].torque_std[k] << "\n";
        }
      }
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/summary.json"));
      std::ostream& js = files.back()->stream();
      js << std::setprecision(8) << "{\n  \"source\": \"" << source << "\",\n  \"polygon\": \"" << o->polygon
         << "\",\n  \"joints\": [\n";
      for (int j = 0; j < 2; ++j) {
        int runs = 0, steady = 0;
        for (const FrictionPoint& p : data.steady) {
          runs += p.joint == j;
          steady += p.joint == j && p.steady;
        }
        js << "    {\"joint\": " << j + 1 << ", \"runs\": " << runs << ", \"steady_runs\": " << steady
           << ", \"levels_fitted\": " << means[j].size() << ", \"rms_residual\": " << fits[j].rms_residual
           << ", \"max_abs_residual\": " << fits[j].max_abs_residual << ", \"iterations\": " << fits[j].iterations
           << ",\n     \"breakaway\": {\"negative\": " << breakaway[j].negative
           << ", \"positive\": " << breakaway[j].positive << ", \"negative_std\": " << breakaway[j].negative_std
           << ", \"positive_std\": " << breakaway[j].positive_std << ", \"runs_moved\": "
           << breakaway[j].negative_count + breakaway[j].positive_count << "},\n     \"velocity\": [";
        for (int k = 0; k < 6; ++k) js << (k ? ", " : "") << fits[j].polygon.velocity[k];
        js << "], \"torque\": [";
        for (int k = 0; k < 6; ++k) js << (k ? ", " : "") << fits[j].polygon.torque[k];
        js << "], \"torque_std\": [";
        for (int k = 0; k < 6; ++k) js << (k ? ", " : "") << fits[j].torque_std[k];
        js << "]}" << (j == 0 ? "," : "") << "\n";
      }
      js << "  ]\n}\n";
    }
    for (auto& f : files) f->Commit();
    for (int j = 0; j < 2; ++j) {
      std::cout << std::setprecision(4) << "joint " << j + 1 << ": " << means[j].size()
                << " torque levels fitted, rms residual " << fits[j].rms_residual << " N m";
      if (o->polygon == "anchored") {
        std::cout << ", breakaway " << -breakaway[j].negative << " / +" << breakaway[j].positive << " N m";
      }
      std::cout << "\n";
    }
    std::cout << "wrote " << o->output << (o->plots.empty() ? "" : " and " + o->plots + "/") << "\n";
    if (!o->plots.empty()) {
      DrawPlots("plot_friction.py", {o->plots, o->plots + "/friction_identification.png"});
    }
    return 0;
  };
}

}  // namespace

std::function<int()> AddIdentifyCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("identify", "Identification on the plant: friction, inertial parameters");
  cmd->require_subcommand(1);
  auto friction = AddIdentifyFriction(*cmd);
  return [cmd, friction]() {
    if (cmd->got_subcommand("friction")) return friction();
    return 1;
  };
}

}  // namespace scara::cli
