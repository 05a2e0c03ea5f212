// The scara-balance subcommands: each registers its options on the CLI11 app and runs on the library.
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "scara/model/scalar.h"

namespace scara::cli {

// Registers `simulate` (open-loop plant run) and returns the function that runs it.
std::function<int()> AddSimulateCommand(CLI::App& app);

// Registers `run` (closed loop) and `lqr` (the LQR design as JSON).
std::function<int()> AddRunCommand(CLI::App& app);
std::function<int()> AddLqrCommand(CLI::App& app);

// Parses "q1=..,q2=..,dq1=..,dq2=..,alpha=..,beta=..,dalpha=..,dbeta=.." (rad, rad/s; omitted values 0).
// Throws scara::Error naming the option and the bad entry.
// Entries not named keep their value in `defaults`.
State<double> ParseInitialState(const std::string& spec, const std::string& option = "--initial",
                                const State<double>& defaults = State<double>::Zero());

}  // namespace scara::cli
