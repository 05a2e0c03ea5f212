#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/common/parse.h"
#include "scara/io/csv.h"
#include "scara/params/params.h"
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
  CLI::App* cmd = app.add_subcommand("experiment", "Closed-loop experiments: limit-cycle, max-tilt");
  cmd->require_subcommand(1);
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
  return [o, lc, mt]() {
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
