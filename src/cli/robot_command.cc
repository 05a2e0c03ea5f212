#include <csignal>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/io/csv.h"
#include "scara/params/params.h"
#include "scara/params/scenario.h"
#include "scara/report/json.h"
#include "scara/runtime/realtime.h"
#include "scara/runtime/robot_server.h"

namespace scara::cli {

namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void OnSignal(int) { g_interrupted.store(true); }
}  // namespace

const std::atomic<bool>& InstallStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
  return g_interrupted;
}

std::function<int()> AddRobotServerCommand(CLI::App& app) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string scenario;
    std::string bind = "127.0.0.1:7700";
    int port = -1;
    double duration = 60;
    double wait = 60;
    std::string log;
    std::string summary;
    std::string faults;
    long long fault_seed = -1;
    bool ideal = false;
    bool no_pendulum = false;
    int priority = 0;
    int cpu = -1;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "robot-server",
      "Run the simulated robot on the wall clock behind the robot link (docs/robot-protocol.md): the robot "
      "stand-in for `run --robot`");
  cmd->add_option("--params", o->params, "Robot parameter file (YAML): the plant section is the robot")
      ->capture_default_str();
  cmd->add_option(
      "--scenario", o->scenario,
      "Scenario file: the initial state (the pendulum held there until the first enable), pushes, "
      "sensors; default: at rest upright at the pivot (0.45, 0.30) m");
  cmd->add_option("--bind", o->bind,
                  "Address to listen on, HOST:PORT (loopback unless given; port 0: any free one, printed)")
      ->capture_default_str();
  cmd->add_option("--port", o->port, "Port on 127.0.0.1 (shorthand for --bind 127.0.0.1:PORT)")
      ->check(CLI::Range(1, 65535));
  cmd->add_option("--duration", o->duration, "Seconds to run after the first command")->capture_default_str();
  cmd->add_option("--wait", o->wait, "Seconds to wait for the first command before giving up")
      ->capture_default_str();
  cmd->add_option("--faults", o->faults,
                  "Fault file (YAML): link faults in both directions and sensor faults to inject "
                  "(docs/realtime.md \"Fault injection\")");
  cmd->add_option("--fault-seed", o->fault_seed, "Replace the fault file's seed (repeated trials)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--log", o->log, "Write one CSV row per sample here");
  cmd->add_option("--summary", o->summary, "Write the summary JSON here (default: standard output)");
  cmd->add_flag("--ideal", o->ideal, "The ideal plant (no friction, elasticity or sensor effects)");
  cmd->add_flag("--no-pendulum", o->no_pendulum,
                "The arm alone, the pendulum taken off (identification: `identify friction --robot`); the "
                "scenario's joint angles are the start pose, its tilt is ignored");
  cmd->add_option("--priority", o->priority,
                  "SCHED_FIFO priority of the robot's loop (0: ordinary scheduler)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  cmd->add_option("--cpu", o->cpu, "CPU to pin the robot's loop to (-1: any)")->capture_default_str();
  return [o]() {
    const RobotFile robot = LoadRobotFile(o->params);
    Scenario scenario = o->scenario.empty() ? DefaultScenario(robot) : LoadScenario(o->scenario, robot);
    if (o->no_pendulum) {
      scenario.initial.segment<2>(2).setZero();
      scenario.initial.segment<2>(6).setZero();
      scenario.initial.segment<2>(4).setZero();
      SCARA_THROW_UNLESS(scenario.pushes.empty(), "--no-pendulum: the scenario's pushes act on the pendulum's tip");
    }
    SCARA_THROW_UNLESS(std::isfinite(o->duration) && o->duration > 0 && o->duration <= 3600,
                       "--duration: must lie in (0, 3600] s, got " << o->duration);
    SCARA_THROW_UNLESS(std::isfinite(o->wait) && o->wait > 0, "--wait: must be > 0 s, got " << o->wait);
    RobotServerOptions options;
    options.bind = ParseUdpAddress(o->port > 0 ? "127.0.0.1:" + std::to_string(o->port) : o->bind, "--bind",
                                   /*port_zero_allowed=*/true);
    options.duration = o->duration;
    options.wait_for_controller = o->wait;
    if (!o->faults.empty()) options.faults = LoadFaultFile(o->faults);
    SCARA_THROW_UNLESS(o->fault_seed < 0 || options.faults, "--fault-seed: only with --faults");
    if (o->fault_seed >= 0) options.faults->seed = static_cast<std::uint64_t>(o->fault_seed);
    options.link.sample_period = robot.control.sample_period;
    options.workspace = robot.workspace;
    PlantParams plant = ScenarioPlant(scenario, o->ideal ? robot.plant.Ideal() : robot.plant);
    if (o->no_pendulum) plant = plant.WithoutPendulum();
    options.link.torque_limit = plant.model.arm.torque_limit;
    const RealTimeSetup rt = SetUpRealTime(o->priority, o->cpu);
    for (const std::string& w : rt.warnings) std::cerr << "robot-server: warning: " << w << "\n";
    const std::atomic<bool>& stop = InstallStopSignals();
    options.on_listening = [](const UdpAddress& a) {
      std::cerr << "robot-server: listening on udp://" << a.ToString() << std::endl;
    };
    const RobotServerResult result = RunRobotServer(plant, scenario, options, stop);
    OutputFiles out;
    if (!o->log.empty()) WriteRobotServerLogCsv(result.log, out.Add(o->log));
    if (!o->summary.empty()) WriteJson(out.Add(o->summary), ToJson(result.summary));
    out.Commit();
    if (o->summary.empty()) WriteJson(std::cout, ToJson(result.summary));
    const RobotServerSummary& s = result.summary;
    std::cerr << "robot-server: " << s.samples << " samples, " << s.commands_accepted << " commands, "
              << s.rejects.total()
              << " rejected, safe torque off: " << (s.first_stop_cause.empty() ? "never" : s.first_stop_cause)
              << (s.fell ? ", pendulum fell" : "") << "\n";
    return 0;
  };
}

}  // namespace scara::cli
