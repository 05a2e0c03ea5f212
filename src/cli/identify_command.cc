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

std::function<int()> AddIdentifyCommand(CLI::App& app) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string output;
    std::string data_dir;
    int repeats = 3;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("identify", "Identification on the plant: friction");
  cmd->require_subcommand(1);
  CLI::App* fr = cmd->add_subcommand("friction",
                                     "Constant-torque friction runs on the plant (Fig. 4) and a Ceres fit of "
                                     "the 5-segment polygon (Fig. 5)");
  fr->add_option("--params", o->params, "Robot parameter file (YAML); its plant is measured")
      ->capture_default_str();
  fr->add_option(
        "--output", o->output,
        "Friction file to write (YAML with friction_compensation: joint1/joint2 polygons), usable as "
        "`scara-balance run --friction FILE`")
      ->required();
  fr->add_option(
      "--data-dir", o->data_dir,
      "Folder for the measurements (measurements.csv, means.csv), the fitted curves (polygon.csv) and "
      "summary.json; plot them with scripts/plot_friction.py");
  fr->add_option("--repeats", o->repeats,
                 "Runs of the plant per joint (each with its own friction variation)")
      ->capture_default_str();
  return [o]() {
    SCARA_THROW_UNLESS(o->repeats >= 1 && o->repeats <= 100,
                       "--repeats: must lie in [1, 100], got " << o->repeats);
    const RobotFile robot = LoadRobotFile(o->params);
    SCARA_THROW_UNLESS(robot.plant.friction.enabled,
                       o->params << ": key 'plant.friction' is 'none': there is no friction to identify");
    std::array<std::vector<FrictionPoint>, 2> points;
    std::array<std::vector<FrictionSample>, 2> means;
    std::array<PolygonFit, 2> fits;
    for (int j = 0; j < 2; ++j) {
      FrictionMeasurementPlan plan = DefaultFrictionMeasurementPlan(robot, j);
      plan.repeats = o->repeats;
      points[j] = MeasureFriction(robot.plant, j, plan);
      means[j] = MeanSamples(points[j], j);
      fits[j] = FitFrictionPolygon(means[j], PolygonFitOptions{},
                                   "joint " + std::to_string(j + 1) + " measurements");
    }
    std::ostringstream yaml;
    yaml << std::setprecision(8)
         << "# Friction polygons (5 segments per joint, joint side) identified by `scara-balance identify "
            "friction`\n"
         << "# on the plant of " << o->params << ", " << o->repeats << " repeats per torque level.\n"
         << "friction_compensation:\n";
    for (int j = 0; j < 2; ++j) {
      yaml << "  joint" << j + 1 << ": {velocity: [";
      for (int k = 0; k < 6; ++k) yaml << (k ? ", " : "") << fits[j].polygon.velocity[k];
      yaml << "], torque: [";
      for (int k = 0; k < 6; ++k) yaml << (k ? ", " : "") << fits[j].polygon.torque[k];
      yaml << "]}   # rad/s, N m\n";
    }
    std::vector<std::unique_ptr<AtomicFileWriter>> files;
    files.push_back(std::make_unique<AtomicFileWriter>(o->output));
    files.back()->stream() << yaml.str();
    if (!o->data_dir.empty()) {
      std::filesystem::create_directories(o->data_dir);
      files.push_back(std::make_unique<AtomicFileWriter>(o->data_dir + "/measurements.csv"));
      std::ostream& m = files.back()->stream();
      m << "joint,repeat,torque,velocity,steady\n";
      for (int j = 0; j < 2; ++j) {
        for (const FrictionPoint& p : points[j]) {
          m << j + 1 << "," << p.repeat << "," << p.torque << "," << p.velocity << "," << (p.steady ? 1 : 0)
            << "\n";
        }
      }
      files.push_back(std::make_unique<AtomicFileWriter>(o->data_dir + "/means.csv"));
      std::ostream& mm = files.back()->stream();
      mm << "joint,torque,velocity\n";
      for (int j = 0; j < 2; ++j) {
        for (const FrictionSample& s : means[j]) mm << j + 1 << "," << s.torque << "," << s.velocity << "\n";
      }
      files.push_back(std::make_unique<AtomicFileWriter>(o->data_dir + "/polygon.csv"));
      std::ostream& pc = files.back()->stream();
      pc << "joint,velocity,torque,velocity_std,torque_std\n";
      for (int j = 0; j < 2; ++j) {
        for (int k = 0; k < 6; ++k) {
          pc << j + 1 << "," << fits[j].polygon.velocity[k] << "," << fits[j].polygon.torque[k] << ","
             << fits[j].velocity_std[k] << "," << fits[j].torque_std[k] << "\n";
        }
      }
      files.push_back(std::make_unique<AtomicFileWriter>(o->data_dir + "/summary.json"));
      std::ostream& js = files.back()->stream();
      js << std::setprecision(8) << "{\n  \"params\": \"" << o->params << "\",\n  \"repeats\": " << o->repeats
         << ",\n  \"joints\": [\n";
      for (int j = 0; j < 2; ++j) {
        int steady = 0;
        for (const FrictionPoint& p : points[j]) steady += p.steady;
        js << "    {\"joint\": " << j + 1 << ", \"runs\": " << points[j].size()
           << ", \"steady_runs\": " << steady << ", \"levels_fitted\": " << means[j].size()
           << ", \"rms_residual\": " << fits[j].rms_residual
           << ", \"max_abs_residual\": " << fits[j].max_abs_residual
           << ", \"iterations\": " << fits[j].iterations << "}" << (j == 0 ? "," : "") << "\n";
      }
      js << "  ]\n}\n";
    }
    for (auto& f : files) f->Commit();
    for (int j = 0; j < 2; ++j) {
      std::cout << std::setprecision(4) << "joint " << j + 1 << ": " << means[j].size()
                << " torque levels fitted, rms residual " << fits[j].rms_residual << " N m\n";
    }
    std::cout << "wrote " << o->output << (o->data_dir.empty() ? "" : " and " + o->data_dir + "/") << "\n";
    return 0;
  };
}

}  // namespace scara::cli
