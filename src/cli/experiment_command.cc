#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <tuple>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/common/parse.h"
#include "scara/io/csv.h"
#include "scara/params/params.h"
#include "scara/model/friction_model.h"
#include "scara/plant/plant.h"
#include "scara/runtime/compensation_experiment.h"
#include "scara/runtime/experiments.h"

namespace scara::cli {

namespace {
std::vector<double> ParseList(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::optional<double> v = ParseFiniteNumber(item);
    SCARA_THROW_UNLESS(v && *v >= 0,
                       option << ": expected comma-separated numbers >= 0, got '" << item << "'");
    out.push_back(*v);
  }
  SCARA_THROW_UNLESS(!out.empty(), option << ": expected at least one value");
  return out;
}
// `experiment compensation`: Fig. 7 with three friction compensations side by side.
std::function<int()> AddCompensationExperiment(CLI::App& cmd) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string friction;
    std::string plots;
    double duration = CompensationExperimentOptions{}.duration;
    std::string amplitude, frequency;
  };
  auto o = std::make_shared<Options>();
  CLI::App* c = cmd.add_subcommand(
      "compensation",
      "Accuracy of the dynamic compensation (Fig. 7): the arm alone follows a demanded acceleration through "
      "eq. 13 without friction compensation, with the polygon, and with the plant's true friction law");
  c->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
  c->add_option("--friction", o->friction,
                "Friction file (from `identify friction`) for the polygon case instead of "
                "control.friction_compensation");
  c->add_option("--plots", o->plots,
                "Folder for compensation.csv, summary.json and the figure compensation.png (Fig. 7)")
      ->required();
  c->add_option("--duration", o->duration, "Run length, s (the first second is left out)")->capture_default_str();
  c->add_option("--amplitude", o->amplitude, "Reference amplitudes a1,a2, rad (default 0.3,0.4)");
  c->add_option("--frequency", o->frequency, "Reference frequencies f1,f2, Hz (default 1.0,1.3)");
  return [o]() {
    RobotFile robot = LoadRobotFile(o->params);
    if (!o->friction.empty()) robot.control.friction_compensation = LoadFrictionPolygonFile(o->friction);
    SCARA_THROW_UNLESS(robot.control.friction_compensation.enabled,
                       (o->friction.empty() ? o->params + ": key 'control.friction_compensation'" : o->friction)
                           << " is 'none': the polygon case needs a polygon");
    SCARA_THROW_UNLESS(std::isfinite(o->duration) && o->duration > 2 && o->duration <= 600,
                       "--duration: must lie in (2, 600] s, got " << o->duration);
    CompensationExperimentOptions options;
    options.duration = o->duration;
    for (const auto& [text, name, target] :
         {std::tuple{&o->amplitude, "--amplitude", &options.amplitude},
          std::tuple{&o->frequency, "--frequency", &options.frequency}}) {
      if (text->empty()) continue;
      const std::vector<double> v = ParseList(*text, name);
      SCARA_THROW_UNLESS(v.size() == 2 && v[0] > 0 && v[1] > 0,
                         name << ": expected two positive values (joint 1, joint 2), got '" << *text << "'");
      *target = Eigen::Vector2d(v[0], v[1]);
    }
    const PlantParams& plant = robot.plant;
    const NoFriction none;
    const std::shared_ptr<const FrictionModel> polygon =
        MakeFrictionCompensationModel(robot.control.friction_compensation);
    // The law this run of the plant drew (same seed as the experiment's plant).
    const SteadyStateFriction truth = Plant(plant.WithoutPendulum()).friction_law();
    const std::vector<std::pair<std::string, const FrictionModel*>> cases = {
        {"none", &none}, {"polygon", polygon.get()}, {"true_law", &truth}};
    std::vector<CompensationResult> results;
    for (const auto& [name, model] : cases) results.push_back(RunCompensationExperiment(robot, plant, *model, options));

    std::filesystem::create_directories(o->plots);
    AtomicFileWriter csv(o->plots + "/compensation.csv");
    csv.stream() << "t,ddq_s1_none,ddq_s2_none,ddq1_none,ddq2_none,ddq_s1_polygon,ddq_s2_polygon,ddq1_polygon,"
                    "ddq2_polygon,ddq_s1_true_law,ddq_s2_true_law,ddq1_true_law,ddq2_true_law\n";
    for (std::size_t i = 0; i < results[0].t.size(); ++i) {
      csv.stream() << results[0].t[i];
      for (const CompensationResult& r : results) {
        csv.stream() << "," << r.ddq_desired[i][0] << "," << r.ddq_desired[i][1] << "," << r.ddq[i][0] << ","
                     << r.ddq[i][1];
      }
      csv.stream() << "\n";
    }
    AtomicFileWriter json(o->plots + "/summary.json");
    json.stream() << std::setprecision(6) << "{\n  \"params\": \"" << o->params << "\",\n  \"friction_file\": \""
                  << o->friction << "\",\n  \"duration\": " << options.duration
                  << ",\n  \"metric\": \"mean |ddq - ddq_s| / mean |ddq_s| per joint, after "
                  << options.settle_time << " s\",\n  \"cases\": [\n";
    for (std::size_t i = 0; i < results.size(); ++i) {
      const CompensationResult& r = results[i];
      json.stream() << "    {\"friction\": \"" << cases[i].first << "\", \"mean_relative_deviation\": ["
                    << r.mean_relative_deviation[0] << ", " << r.mean_relative_deviation[1]
                    << "], \"rms_deviation\": [" << r.rms_deviation[0] << ", " << r.rms_deviation[1]
                    << "], \"max_tracking_error\": [" << r.max_tracking_error[0] << ", "
                    << r.max_tracking_error[1] << "]}" << (i + 1 < results.size() ? "," : "") << "\n";
      std::cout << std::setprecision(3) << std::left << std::setw(9) << cases[i].first
                << " friction compensation: mean relative deviation " << 100 * r.mean_relative_deviation[0]
                << " % (joint 1), " << 100 * r.mean_relative_deviation[1] << " % (joint 2)\n";
    }
    json.stream() << "  ]\n}\n";
    csv.Commit();
    json.Commit();
    DrawPlots("plot_compensation.py", {o->plots, o->plots + "/compensation.png"});
    return 0;
  };
}

}  // namespace

std::function<int()> AddExperimentCommand(CLI::App& app) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string controller = "lqr";
    std::string output_dir;
    std::string quantizations = "0.0005,0.001,0.002,0.003,0.004,0.005,0.006";
    double duration = 30;
    std::string directions = "0,0.7853981634,1.5707963268,2.3561944902";
    double resolution = 0.005;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd =
      app.add_subcommand("experiment", "Experiments: limit-cycle, max-tilt (closed loop), compensation (Fig. 7)");
  cmd->require_subcommand(1);
  auto compensation = AddCompensationExperiment(*cmd);
  CLI::App* lc = cmd->add_subcommand(
      "limit-cycle", "The quantisation limit cycle (Fig. 10): balance from rest with each Hall step");
  CLI::App* mt =
      cmd->add_subcommand("max-tilt", "The largest initial tilt the controller recovers (bisection)");
  for (CLI::App* c : {lc, mt}) {
    c->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
    c->add_option("--controller", o->controller, "Controller: lqr")->capture_default_str();
    c->add_option("--output-dir", o->output_dir, "Folder for the results (created if missing)")->required();
  }
  lc->add_option("--quantization", o->quantizations, "Hall quantisation steps, rad, comma-separated")
      ->capture_default_str();
  lc->add_option("--duration", o->duration, "Run length per step, s (the first 10 s are the transient)")
      ->capture_default_str();
  mt->add_option("--directions", o->directions,
                 "Tilt directions, rad: (alpha, beta) = tilt (cos, sin)(direction), comma-separated")
      ->capture_default_str();
  mt->add_option("--resolution", o->resolution, "Bisection resolution, rad")->capture_default_str();
  return [o, lc, mt, cmd, compensation]() {
    if (cmd->got_subcommand("compensation")) return compensation();
    const RobotFile robot = LoadRobotFile(o->params);
    const std::string name = o->controller;
    MakeController(name, robot);  // checks the name before the long runs
    const ControllerFactory make = [name](const RobotFile& r) { return MakeController(name, r); };
    std::filesystem::create_directories(o->output_dir);
    if (lc->parsed()) {
      SCARA_THROW_UNLESS(std::isfinite(o->duration) && o->duration > 10,
                         "--duration: must be > 10 s (10 s of transient are skipped), got " << o->duration);
      const std::vector<LimitCycle> cycles =
          MeasureLimitCycles(robot, make, ParseList(o->quantizations, "--quantization"), o->duration, 10.0);
      AtomicFileWriter table(o->output_dir + "/limit_cycles.csv");
      table.stream()
          << "quantization,alpha_amplitude,dalpha_amplitude,beta_amplitude,pivot_rms_error,balanced\n";
      AtomicFileWriter phase(o->output_dir + "/phase_plane.csv");
      phase.stream() << "quantization,t,alpha,dalpha\n";
      for (const LimitCycle& c : cycles) {
        table.stream() << c.quantization << "," << c.alpha_amplitude << "," << c.dalpha_amplitude << ","
                       << c.beta_amplitude << "," << c.pivot_rms_error << "," << (c.balanced ? 1 : 0) << "\n";
        for (std::size_t i = 0; i < c.t.size(); ++i) {
          phase.stream() << c.quantization << "," << c.t[i] << "," << c.alpha[i] << "," << c.dalpha[i]
                         << "\n";
        }
        std::cout << std::setprecision(4) << "quantisation " << c.quantization << " rad: alpha amplitude "
                  << c.alpha_amplitude << " rad, dalpha amplitude " << c.dalpha_amplitude
                  << " rad/s, pivot rms " << c.pivot_rms_error << " m" << (c.balanced ? "" : " (FELL)")
                  << "\n";
      }
      table.Commit();
      phase.Commit();
    }
    if (mt->parsed()) {
      SCARA_THROW_UNLESS(std::isfinite(o->resolution) && o->resolution > 0,
                         "--resolution: must be > 0 rad, got " << o->resolution);
      const std::vector<TiltRecovery> rec =
          MeasureLargestTilt(robot, make, ParseList(o->directions, "--directions"), 10.0, o->resolution);
      AtomicFileWriter json(o->output_dir + "/max_tilt.json");
      json.stream()
          << std::setprecision(6) << "{\n  \"controller\": \"" << name
          << "\",\n  \"criterion\": \"balanced after 10 s (upright within 0.02 rad, pivot within 0.01 m "
             "of x0 over the last second)\",\n  \"directions\": [\n";
      for (std::size_t i = 0; i < rec.size(); ++i) {
        json.stream() << "    {\"direction\": " << rec[i].direction
                      << ", \"largest_recovered_tilt\": " << rec[i].largest_tilt
                      << ", \"smallest_failed_tilt\": " << rec[i].first_failure << "}"
                      << (i + 1 < rec.size() ? "," : "") << "\n";
        std::cout << std::setprecision(4) << "direction " << rec[i].direction << " rad: recovers "
                  << rec[i].largest_tilt << " rad, fails at " << rec[i].first_failure << " rad\n";
      }
      json.stream() << "  ]\n}\n";
      json.Commit();
    }
    return 0;
  };
}

}  // namespace scara::cli
