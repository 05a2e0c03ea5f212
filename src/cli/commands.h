// The scara-balance subcommands: each registers its options on the CLI11 app and runs on the library.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "scara/control/controller.h"
#include "scara/hw/udp_robot.h"
#include "scara/model/scalar.h"
#include "scara/params/params.h"

namespace scara::cli {

// Registers `simulate` (open-loop plant run) and returns the function that runs it.
std::function<int()> AddSimulateCommand(CLI::App& app);

// Registers `run` (closed loop) and `lqr` (the LQR design as JSON).
std::function<int()> AddRunCommand(CLI::App& app);
std::function<int()> AddLqrCommand(CLI::App& app);

// Registers `robot-server` (the simulated robot behind the robot link).
std::function<int()> AddRobotServerCommand(CLI::App& app);
// SIGINT, SIGTERM and SIGHUP set the returned flag instead of ending the process (the loops stop, outputs are
// written).
const std::atomic<bool>& InstallStopSignals();

// Registers `experiment limit-cycle` and `experiment max-tilt`.
std::function<int()> AddExperimentCommand(CLI::App& app);

// Registers `experiment run`, `experiment merge` and `experiment report` on `experiment` (the suite).
std::function<int()> AddCampaignCommands(CLI::App& experiment);

// Registers `identify friction` and `identify inertia`.
std::function<int()> AddIdentifyCommand(CLI::App& app);

// Draws the figures of a --plots folder: `scripts/<script> args...` run by Debian's /usr/bin/python3
// (matplotlib); SCARA_SCRIPTS_DIR and SCARA_PYTHON override the places. Call it after the data are written:
// when it cannot draw it says so on stderr and returns false, and the data stay.
bool DrawPlots(const std::string& script, const std::vector<std::string>& args);

// A comma-separated list of finite numbers, each in [min, max_exclusive) `unit`; scara::Error naming
// `option` and the bad entry otherwise, or when the list is empty.
std::vector<double> ParseNumberList(const std::string& text, const std::string& option, double min,
                                    double max_exclusive, const std::string& unit);

// The link to the robot at `url` (udp://HOST:PORT, named --robot in errors) with the robot file's sample
// period, watchdog and command timeout (control.realtime).
UdpRobotOptions RobotLinkOptions(const RobotFile& robot, const std::string& url);

// `--robot udp://HOST:PORT` and `--rearm` for a command that drives the arm alone (`what`, e.g. "Measure");
// returns the --robot option.
CLI::Option* AddArmRobotOptions(CLI::App& cmd, std::string* robot, bool* rearm, const std::string& what);
// Connects to the arm robot at `url` with the real-time setup of `run --robot` (control.realtime) and runs
// `procedure` on it. Returns 0, or the exit code of a lost link or of a stop (IdentificationStopped), with
// the message on stderr prefixed by `command`.
int OnArmRobot(const RobotFile& robot, const std::string& url, bool rearm, const std::string& command,
               const std::function<void(RobotInterface&)>& procedure);

// The names `--controller` takes: lqr, mpc.
const std::vector<std::string>& ControllerNames();
// The controller called `name` (lqr or mpc), or scara::Error naming --controller.
std::unique_ptr<Controller> MakeController(const std::string& name, const RobotFile& robot);

// Parses "q1=..,q2=..,dq1=..,dq2=..,alpha=..,beta=..,dalpha=..,dbeta=.." (rad, rad/s; omitted values 0).
// Throws scara::Error naming the option and the bad entry.
// Entries not named keep their value in `defaults`.
State<double> ParseInitialState(const std::string& spec, const std::string& option = "--initial",
                                const State<double>& defaults = State<double>::Zero());

}  // namespace scara::cli
