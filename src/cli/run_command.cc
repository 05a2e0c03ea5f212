#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/control/lqr_controller.h"
#include "scara/control/mpc_controller.h"
#include "scara/ident/arm_session.h"
#include "scara/io/csv.h"
#include "scara/ocp/nmpc_solver.h"
#include "scara/params/params.h"
#include "scara/params/scenario.h"
#include "scara/report/json.h"
#include "scara/runtime/closed_loop.h"
#include "scara/runtime/realtime.h"
#include "scara/runtime/robot_run.h"

namespace scara::cli {

const std::vector<std::string>& ControllerNames() {
  static const std::vector<std::string> names = {"lqr", "mpc"};
  return names;
}

std::unique_ptr<Controller> MakeController(const std::string& name, const RobotFile& robot) {
  if (name == "lqr") {
    return std::make_unique<LqrController>(robot.model, robot.control.lqr, robot.control.sample_period);
  }
  if (name == "mpc") return std::make_unique<MpcController>(robot);
  throw Error("--controller: unknown controller '" + name + "' (expected: lqr or mpc)");
}

namespace {

// --solver-fault KIND:COUNT[:STALL_S] on the NMPC's solver, or scara::Error naming the option and the rule.
void InjectSolverFault(const std::string& spec, Controller& controller) {
  if (spec.empty()) return;
  auto* mpc = dynamic_cast<MpcController*>(&controller);
  SCARA_THROW_UNLESS(mpc != nullptr, "--solver-fault: only with --controller mpc");
  std::vector<std::string> parts;
  std::stringstream in(spec);
  for (std::string part; std::getline(in, part, ':');) parts.push_back(part);
  const std::optional<InjectedFault> kind = parts.empty() ? std::nullopt : ParseEnum<InjectedFault>(parts[0]);
  SCARA_THROW_UNLESS(
      kind && *kind != InjectedFault::kNone && (parts.size() == 2 || parts.size() == 3),
      "--solver-fault: expected KIND:COUNT[:STALL_S] with KIND fail, late or stall, got '" << spec << "'");
  const std::vector<double> count = ParseNumberList(parts[1], "--solver-fault COUNT", 1, 1e7, "solves");
  SCARA_THROW_UNLESS(count.size() == 1 && count[0] == std::floor(count[0]),
                     "--solver-fault: COUNT must be a whole number >= 1, got '" << parts[1] << "'");
  double stall = 0.1;
  if (parts.size() == 3) stall = ParseNumberList(parts[2], "--solver-fault STALL_S", 0, 10, "s")[0];
  mpc->solver().InjectFault(*kind, static_cast<int>(count[0]), stall);
}

// The NMPC's solves.csv in `dir` among the run's outputs (other controllers make no solves).
void AddSolvesCsv(const Controller& controller, const std::string& dir, OutputFiles& out) {
  if (const auto* mpc = dynamic_cast<const MpcController*>(&controller))
    WriteSolvesCsv(mpc->records(), out.Add(dir + "/solves.csv"));
}

}  // namespace

UdpRobotOptions RobotLinkOptions(const RobotFile& robot, const std::string& url) {
  const RealTimeParams& rt = robot.control.realtime;
  UdpRobotOptions link;
  link.robot = ParseUdpAddress(url, "--robot");
  link.sample_period = robot.control.sample_period;
  link.watchdog_samples = rt.watchdog_samples;
  link.timeout_us = static_cast<std::uint32_t>(std::llround(rt.command_timeout * 1e6));
  return link;
}

CLI::Option* AddArmRobotOptions(CLI::App& cmd, std::string* robot, bool* rearm, const std::string& what) {
  CLI::Option* option = cmd.add_option("--robot", *robot,
                                       what + " the robot over the robot link, udp://HOST:PORT (the pendulum taken "
                                              "off: robot-server --no-pendulum); it runs on the wall clock");
  cmd.add_flag("--rearm", *rearm, "With --robot: ask the robot to clear a latched safe torque off first")
      ->needs(option);
  return option;
}

int OnArmRobot(const RobotFile& robot, const std::string& url, bool rearm, const std::string& command,
               const std::function<void(RobotInterface&)>& procedure) {
  UdpRobot link(RobotLinkOptions(robot, url));
  const RealTimeSetup setup = SetUpRealTime(robot.control.realtime.priority, robot.control.realtime.loop_cpu);
  for (const std::string& w : setup.warnings) std::cerr << command << ": warning: " << w << "\n";
  try {
    link.Connect(rearm);
    procedure(link);
  } catch (const RobotLinkLost& e) {
    std::cerr << "scara-balance: error: " << e.what() << "\n";
    return ExitCode(StopReason::kLinkLost);
  } catch (const IdentificationStopped& e) {
    std::cerr << command << ": " << e.what() << "; nothing written\n";
    return ExitCode(e.reason());
  }
  return 0;
}

namespace {

// `run --robot`: the real-time runner on the robot at `url`.
int RunOnRobotCommand(RobotFile robot, const Scenario& scenario, bool has_scenario,
                      const std::string& controller_name, const std::string& solver_fault,
                      const std::string& url, bool rearm, bool options_valid, const std::string& output_dir) {
  SCARA_THROW_UNLESS(options_valid, "--initial and --ideal: not with --robot (the robot is what it is)");
  const RealTimeParams& rt = robot.control.realtime;
  // On a robot a solve takes wall-clock time inside the sample: the synchronous and asynchronous NMPC get the
  // real-time deadline (the pipelined one solves after the answer, until the next state is due: RunOnRobot).
  if (robot.control.mpc.schedule.mode == MpcParams::Mode::kSynchronous ||
      robot.control.mpc.schedule.mode == MpcParams::Mode::kAsynchronous) {
    robot.control.mpc.solver.max_solve_time = std::min(robot.control.mpc.solver.max_solve_time, rt.mpc_max_solve_time);
  }
  const UdpRobotOptions link = RobotLinkOptions(robot, url);
  std::unique_ptr<Controller> controller = MakeController(controller_name, robot);
  if (auto* mpc = dynamic_cast<MpcController*>(controller.get())) mpc->SetSolverThreadCpu(rt.solver_cpu);
  InjectSolverFault(solver_fault, *controller);
  const FrictionCompensation friction(MakeFrictionCompensationModel(robot.control.friction_compensation));
  std::filesystem::create_directories(output_dir);
  UdpRobot robot_link(link);
  const RealTimeSetup setup = SetUpRealTime(rt.priority, rt.loop_cpu);
  for (const std::string& w : setup.warnings) std::cerr << "run: warning: " << w << "\n";
  const std::atomic<bool>& interrupt = InstallStopSignals();
  RobotRunOptions options;
  options.duration = scenario.duration;
  if (has_scenario) options.setpoint_W = scenario.setpoint_W;
  options.interrupt = &interrupt;
  options.rearm = rearm;
  RobotRunResult result;
  try {
    result = RunOnRobot(robot, robot_link, *controller, friction, options, setup);
  } catch (const RobotLinkLost& e) {  // no answer to start-up: nothing ran, nothing is written
    std::cerr << "scara-balance: error: " << e.what() << "\n";
    return ExitCode(StopReason::kLinkLost);
  }
  OutputFiles out;
  WriteRobotLogCsv(result.log, out.Add(output_dir + "/log.csv"));
  AddSolvesCsv(*controller, output_dir, out);
  WriteJson(out.Add(output_dir + "/summary.json"), ToJson(result.summary));
  out.Commit();
  const RobotRunSummary& s = result.summary;
  const CycleStatistics& c = s.cycle;
  std::cout << std::setprecision(4) << s.controller << " on " << s.robot << ": " << s.message << "; "
            << (s.balanced ? "balanced" : "not balanced") << " until " << s.stop_time << " s, max tilt "
            << s.max_tilt << " rad (estimate); latency median " << c.latency_median * 1e3 << " ms, p99 "
            << c.latency_p99 * 1e3 << " ms, max " << c.latency_max * 1e3 << " ms; " << c.answered_late
            << " answered late (" << c.answered_over_period << " over a sample period), " << c.states_missed
            << " states missed -> " << output_dir << "\n";
  if (ExitCode(s.stop_reason) != 0) std::cerr << "run: " << s.message << "\n";
  return ExitCode(s.stop_reason);
}

}  // namespace

std::function<int()> AddRunCommand(CLI::App& app) {
  struct Options {
    std::string controller = "lqr";
    std::string params = "config/scara.yaml";
    std::string scenario;
    std::string initial;
    double duration = -1;
    std::string output_dir;
    bool ideal = false;
    std::string friction;
    std::string mpc_mode;
    std::string robot;
    bool rearm = false;
    bool safe_stop = false;
    std::string solver_fault;
    int log_every = 1;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("run", "Run the closed loop (controller on the plant) and log it");
  cmd->add_option("--controller", o->controller, "Controller: lqr or mpc")->capture_default_str();
  cmd->add_option(
         "--mpc-mode", o->mpc_mode,
         "Override control.mpc.mode: synchronous (a solve every sample), pipelined (each sample answered "
         "with the command solved during the previous period for it, then the solve for the next), asynchronous (a solve every "
         "control.mpc.solver_period in simulated time, the newest plan applied with local feedback) or "
         "threaded (the solver in its own thread, the loop paced to the wall clock)")
      ->check(CLI::IsMember(EnumNameList<MpcParams::Mode>()));
  cmd->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
  cmd->add_option("--scenario", o->scenario,
                  "Scenario file (YAML: initial state, set point, disturbances, sensors, duration); default: "
                  "at rest upright at the pivot (0.45, 0.30) m for 10 s");
  cmd->add_option(
      "--initial", o->initial,
      "Override entries of the scenario's initial state: q1=..,q2=..,dq1=..,dq2=..,alpha=..,beta=..,"
      "dalpha=..,dbeta=.. (rad, rad/s)");
  cmd->add_option("--duration", o->duration, "Override the scenario's duration, s");
  cmd->add_option("--output-dir", o->output_dir,
                  "Folder for log.csv, summary.json and, with --controller mpc, solves.csv (one row per "
                  "solve: its sample, status, iterations, wall-clock time and deadline; created if missing)")
      ->required();
  cmd->add_flag("--ideal", o->ideal, "Run on the ideal plant (no friction, elasticity or sensor effects)");
  cmd->add_option("--friction", o->friction,
                  "Friction file (from `identify friction`) to use for the friction compensation instead of "
                  "control.friction_compensation");
  cmd->add_option(
      "--robot", o->robot,
      "Run on a robot over the robot link, udp://HOST:PORT (docs/realtime.md): the robot's states "
      "pace the loop, the safe stop is armed; the scenario gives the set point and the duration");
  cmd->add_flag(
      "--safe-stop", o->safe_stop,
      "Simulated runs: arm the supervisor's safe stop (control.safe_stop) as on a robot; a trigger brakes "
      "the arm to rest and ends the run (always armed with --robot)");
  cmd->add_option("--solver-fault", o->solver_fault,
                  "With --controller mpc: inject solver faults from the first solve on, KIND:COUNT[:STALL_S] "
                  "(KIND fail, late or stall; e.g. stall:20:0.05, 20 solves held up 50 ms each)");
  cmd->add_option("--log-every", o->log_every,
                  "Simulated runs: keep every N-th sample in log.csv (0: no log.csv and no solves.csv, the "
                  "summary only)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  cmd->add_flag("--rearm", o->rearm,
                "With --robot: ask the robot to clear a latched safe torque off before starting");
  return [o]() {
    RobotFile robot = LoadRobotFile(o->params);
    if (!o->friction.empty()) robot.control.friction_compensation = LoadFrictionPolygonFile(o->friction);
    if (!o->mpc_mode.empty()) robot.control.mpc.schedule.mode = *ParseEnum<MpcParams::Mode>(o->mpc_mode);
    Scenario scenario = o->scenario.empty() ? DefaultScenario(robot) : LoadScenario(o->scenario, robot);
    if (!o->initial.empty()) {
      const State<double> given = ParseInitialState(o->initial, "--initial", /*defaults=*/scenario.initial);
      scenario.initial = given;
    }
    if (o->duration != -1) {
      SCARA_THROW_UNLESS(std::isfinite(o->duration) && o->duration > 0,
                         "--duration: must be a time > 0 s, got " << o->duration);
      scenario.duration = o->duration;
    }
    SCARA_THROW_UNLESS(o->robot.empty() || o->log_every == 1, "--log-every: only for simulated runs");
    if (!o->robot.empty())
      return RunOnRobotCommand(robot, scenario, !o->scenario.empty(), o->controller, o->solver_fault,
                               o->robot, o->rearm, o->initial.empty() && !o->ideal, o->output_dir);
    SCARA_THROW_UNLESS(!o->rearm, "--rearm: only with --robot");
    std::unique_ptr<Controller> controller = MakeController(o->controller, robot);
    InjectSolverFault(o->solver_fault, *controller);
    const FrictionCompensation friction(MakeFrictionCompensationModel(robot.control.friction_compensation));
    const ClosedLoopResult result = RunClosedLoop(robot, o->ideal ? robot.plant.Ideal() : robot.plant,
                                                  scenario, *controller, friction, {}, o->safe_stop);
    std::filesystem::create_directories(o->output_dir);
    OutputFiles out;
    if (o->log_every > 0) {
      WriteLogCsv(result.log, out.Add(o->output_dir + "/log.csv"), o->log_every);
      AddSolvesCsv(*controller, o->output_dir, out);
    }
    WriteJson(out.Add(o->output_dir + "/summary.json"), ToJson(result.summary));
    out.Commit();
    const RunSummary& s = result.summary;
    std::cout << std::setprecision(4) << s.controller << " on " << s.scenario << ": "
              << (s.balanced ? "balanced" : (s.fell ? "FELL" : "not settled"))
              << (s.stop_reason != StopReason::kNone
                      ? std::string(", safe stop (") + ToString(s.stop_reason) + ") at " +
                            std::to_string(s.stop_time) + " s"
                      : std::string())
              << ", max tilt " << s.max_tilt << " rad, final pivot error " << s.final_pivot_error
              << " m, settled at " << s.pivot_settling_time << " s, max torque " << s.max_torque << " N m -> "
              << o->output_dir << "\n";
    return 0;
  };
}

std::function<int()> AddLqrCommand(CLI::App& app) {
  auto params = std::make_shared<std::string>("config/scara.yaml");
  CLI::App* cmd = app.add_subcommand(
      "lqr", "Print the per-plane LQR design as JSON: A, B, Q, R, sample period, gain K, closed-loop poles");
  cmd->add_option("--params", *params, "Robot parameter file (YAML)")->capture_default_str();
  return [params]() {
    const RobotFile robot = LoadRobotFile(*params);
    const LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
    WriteJson(std::cout, ToJson(lqr.Design()));
    return 0;
  };
}

}  // namespace scara::cli
