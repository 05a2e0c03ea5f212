// scara-balance: the command-line front end of the library. Every subcommand is a thin layer: it parses its
// options, calls the library, writes its outputs whole, and turns a scara::Error into a message on stderr and
// exit code 1 (CLI11 usage errors exit with its own codes).
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "scara/common/error.h"

int main(int argc, char** argv) {
  CLI::App app{
      "scara-balance: a SCARA robot balancing an inverted pendulum (simulation, control, identification)"};
  app.require_subcommand(1);
  std::function<int()> simulate = scara::cli::AddSimulateCommand(app);
  std::function<int()> run = scara::cli::AddRunCommand(app);
  std::function<int()> lqr = scara::cli::AddLqrCommand(app);
  std::function<int()> experiment = scara::cli::AddExperimentCommand(app);
  std::function<int()> identify = scara::cli::AddIdentifyCommand(app);
  std::function<int()> robot_server = scara::cli::AddRobotServerCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (app.got_subcommand("simulate")) return simulate();
    if (app.got_subcommand("run")) return run();
    if (app.got_subcommand("lqr")) return lqr();
    if (app.got_subcommand("experiment")) return experiment();
    if (app.got_subcommand("identify")) return identify();
    if (app.got_subcommand("robot-server")) return robot_server();
  } catch (const scara::Error& e) {
    std::cerr << "scara-balance: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "scara-balance: internal error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
