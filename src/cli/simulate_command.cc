#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/common/parse.h"
#include "scara/io/csv.h"
#include "scara/params/params.h"
#include "scara/plant/open_loop.h"
#include "scara/plant/plant.h"

namespace scara::cli {

State<double> ParseInitialState(const std::string& spec, const std::string& option,
                                const State<double>& defaults) {
  static const std::map<std::string, int> kIndex = {{"q1", 0},  {"q2", 1},  {"alpha", 2},  {"beta", 3},
                                                    {"dq1", 4}, {"dq2", 5}, {"dalpha", 6}, {"dbeta", 7}};
  State<double> x = defaults;
  std::map<std::string, bool> seen;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    SCARA_THROW_UNLESS(eq != std::string::npos,
                       option << ": expected NAME=VALUE entries separated by commas, got '" << item << "'");
    const std::string name = item.substr(0, eq), value = item.substr(eq + 1);
    const auto it = kIndex.find(name);
    SCARA_THROW_UNLESS(
        it != kIndex.end(),
        option << ": unknown state '" << name << "' (expected q1, q2, dq1, dq2, alpha, beta, dalpha, dbeta)");
    SCARA_THROW_UNLESS(!seen[name], option << ": '" << name << "' is given twice");
    seen[name] = true;
    const std::optional<double> v = ParseFiniteNumber(value);
    SCARA_THROW_UNLESS(v, option << ": '" << name << "' needs a finite number, got '" << value << "'");
    x[it->second] = *v;
  }
  return x;
}

std::function<int()> AddSimulateCommand(CLI::App& app) {
  struct Options {
    std::string params = "config/scara.yaml";
    bool ideal = false;
    std::string initial;
    std::string torque_csv;
    double duration = 0;
    std::string output;
    double dt_out = 0.002;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("simulate", "Run the plant open loop under a torque schedule");
  cmd->add_option("--params", o->params, "Robot parameter file (YAML, SI units)")->capture_default_str();
  cmd->add_flag(
      "--ideal", o->ideal,
      "Exact rigid-body plant: no friction, no elasticity, no sensor noise, offset or quantisation");
  cmd->add_option("--initial", o->initial,
                  "Initial state q1=..,q2=..,dq1=..,dq2=..,alpha=..,beta=..,dalpha=..,dbeta=.. "
                  "(rad, rad/s; omitted values are 0)");
  cmd->add_option("--torque-csv", o->torque_csv,
                  "Joint torques: CSV with header t,tau1,tau2 (s, N m joint side); each row holds until the "
                  "next, zero before the first")
      ->required();
  cmd->add_option("--duration", o->duration, "Simulated time, s")->required();
  cmd->add_option(
         "--output", o->output,
         "Output CSV: t,q1,q2,dq1,dq2,alpha,beta,dalpha,dbeta,tau1,tau2,ee_x,ee_y,tip_x,tip_y,tip_z,"
         "qm1,qm2,friction1,friction2,normal_force,energy, and the sensors enc_q1,enc_q2 (encoder angles, "
         "rad) "
         "and tilt_alpha_E,tilt_beta_E (tilt sensor reading in the end-effector frame, rad); written whole "
         "or not at all")
      ->required();
  cmd->add_option("--dt-out", o->dt_out, "Output period, s")->capture_default_str();
  cmd->footer(
      "The run ends early when the pendulum falls (tilt beyond plant.fall_tilt) or jumps out of its notch; "
      "events are printed on stdout.");
  return [o]() {
    SCARA_THROW_UNLESS(std::isfinite(o->duration) && o->duration > 0,
                       "--duration: must be a time > 0 s, got " << o->duration);
    SCARA_THROW_UNLESS(std::isfinite(o->dt_out) && o->dt_out > 0,
                       "--dt-out: must be > 0 s, got " << o->dt_out);
    const RobotFile file = LoadRobotFile(o->params);
    const State<double> x0 = ParseInitialState(o->initial);
    const TorqueSchedule schedule = ReadTorqueCsv(o->torque_csv);
    Plant plant(o->ideal ? file.plant.Ideal() : file.plant);
    const OpenLoopResult result = SimulateOpenLoop(plant, x0, schedule, o->duration, o->dt_out);
    AtomicFileWriter writer(o->output);
    WriteSamplesCsv(result.samples, writer.stream());
    writer.Commit();
    std::cout << "simulated " << result.samples.back().t << " s of " << o->duration << " s ("
              << result.samples.size() << " rows) -> " << o->output << "\n";
    for (const Event& e : result.events) std::cout << "event: " << e.Describe() << "\n";
    if (result.halted) std::cout << "the run ended early: " << ToString(result.events.back().type) << "\n";
    return 0;
  };
}

}  // namespace scara::cli
