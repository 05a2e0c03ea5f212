#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <limits>
#include <tuple>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/io/csv.h"
#include "scara/params/params.h"
#include "scara/report/json.h"
#include "scara/ident/compensation_experiment.h"
#include "scara/runtime/realtime.h"
#include "scara/runtime/robot_run.h"
#include "scara/runtime/experiments.h"

namespace scara::cli {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// `experiment compensation`: Fig. 7 with three friction compensations side by side.
std::function<int()> AddCompensationExperiment(CLI::App& cmd) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string friction;
    std::string plots;
    double duration = CompensationExperimentOptions{}.duration;
    std::string amplitude, frequency;
    std::string robot;
    bool rearm = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* c = cmd.add_subcommand(
      "compensation",
      "Accuracy of the dynamic compensation (Fig. 7): the arm alone follows a demanded acceleration through "
      "eq. 13 without friction compensation, with the polygon, and (simulated robot) with the plant's true "
      "friction law");
  c->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
  AddArmRobotOptions(*c, &o->robot, &o->rearm, "Drive (the cases none and polygon)");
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
    CompensationExperimentOptions options;
    options.duration = o->duration;
    for (const auto& [text, name, target] :
         {std::tuple{&o->amplitude, "--amplitude", &options.amplitude},
          std::tuple{&o->frequency, "--frequency", &options.frequency}}) {
      if (text->empty()) continue;
      const std::vector<double> v = ParseNumberList(*text, name, 0, kInf, "");
      SCARA_THROW_UNLESS(v.size() == 2 && v[0] > 0 && v[1] > 0,
                         name << ": expected two positive values (joint 1, joint 2), got '" << *text << "'");
      *target = Eigen::Vector2d(v[0], v[1]);
    }
    CompensationComparison c;
    if (o->robot.empty()) {
      c = CompareFrictionCompensations(robot, o->friction, options);
    } else {
      const int code = OnArmRobot(robot, o->robot, o->rearm, "experiment compensation", [&](RobotInterface& arm) {
        c = CompareFrictionCompensations(robot, arm, o->robot, o->friction, options, nullptr);
      });
      if (code != 0) return code;
    }
    std::filesystem::create_directories(o->plots);
    OutputFiles files;
    WriteCompensationCsv(files.Add(o->plots + "/compensation.csv"), c);
    WriteJson(files.Add(o->plots + "/summary.json"), ToJson(c));
    files.Commit();
    for (std::size_t i = 0; i < c.cases.size(); ++i) {
      const CompensationResult& r = c.cases[i];
      std::cout << std::setprecision(3) << std::left << std::setw(9) << c.names[i]
                << " friction compensation: mean relative deviation " << 100 * r.mean_relative_deviation[0]
                << " % (joint 1), " << 100 * r.mean_relative_deviation[1] << " % (joint 2)\n";
    }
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
      app.add_subcommand("experiment", "Experiments: the suite (run, merge, report), limit-cycle, max-tilt "
                                       "(closed loop), compensation (Fig. 7)");
  cmd->require_subcommand(1);
  auto compensation = AddCompensationExperiment(*cmd);
  auto campaign = AddCampaignCommands(*cmd);
  CLI::App* lc = cmd->add_subcommand(
      "limit-cycle", "The quantisation limit cycle (Fig. 10): balance from rest with each Hall step");
  CLI::App* mt =
      cmd->add_subcommand("max-tilt", "The largest initial tilt the controller recovers (bisection)");
  for (CLI::App* c : {lc, mt}) {
    c->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
    c->add_option("--controller", o->controller, "Controller: lqr or mpc")->capture_default_str();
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
  return [o, lc, mt, cmd, compensation, campaign]() {
    if (cmd->got_subcommand("compensation")) return compensation();
    if (cmd->got_subcommand("run") || cmd->got_subcommand("merge") || cmd->got_subcommand("report")) {
      return campaign();
    }
    const RobotFile robot = LoadRobotFile(o->params);
    const std::string name = o->controller;
    MakeController(name, robot);  // checks the name before the long runs
    const ControllerFactory make = [name](const RobotFile& r) { return MakeController(name, r); };
    std::filesystem::create_directories(o->output_dir);
    if (lc->parsed()) {
      SCARA_THROW_UNLESS(std::isfinite(o->duration) && o->duration > 10,
                         "--duration: must be > 10 s (10 s of transient are skipped), got " << o->duration);
      const std::vector<LimitCycle> cycles = MeasureLimitCycles(
          robot, make, ParseNumberList(o->quantizations, "--quantization", 0, kInf, "rad"), o->duration, 10.0);
      OutputFiles files;
      WriteLimitCycleCsv(files.Add(o->output_dir + "/limit_cycles.csv"), cycles);
      WritePhasePlaneCsv(files.Add(o->output_dir + "/phase_plane.csv"), cycles);
      files.Commit();
      for (const LimitCycle& c : cycles) {
        std::cout << std::setprecision(4) << "quantisation " << c.quantization << " rad: alpha amplitude "
                  << c.alpha_amplitude << " rad, dalpha amplitude " << c.dalpha_amplitude
                  << " rad/s, pivot rms " << c.pivot_rms_error << " m" << (c.balanced ? "" : " (FELL)")
                  << "\n";
      }
    }
    if (mt->parsed()) {
      const LargestTilt result = MeasureLargestTilt(
          robot, make, ParseNumberList(o->directions, "--directions", 0, kInf, "rad"), 10.0, o->resolution);
      AtomicFileWriter json(o->output_dir + "/max_tilt.json");
      WriteJson(json.stream(), ToJson(result));
      json.Commit();
      for (const TiltRecovery& r : result.directions) {
        std::cout << std::setprecision(4) << "direction " << r.direction << " rad: recovers " << r.largest_tilt
                  << " rad, fails at " << r.first_failure << " rad\n";
      }
    }
    return 0;
  };
}

}  // namespace scara::cli
