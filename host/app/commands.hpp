// Subcommands of `ahrs`. Each lives in cmd_<name>.cpp and registers itself on the app with
// add_<name>_command(); main.cpp calls them in the order they appear in `ahrs --help`.
// A subcommand's callback throws CLI::RuntimeError(message, exit_code) or returns normally;
// exceptions stop at main().
#pragma once

#include <CLI/CLI.hpp>

namespace ahrs::app {

void add_version_command(CLI::App& app);

}  // namespace ahrs::app
