// Subcommands of `ahrs`. Each lives in cmd_<name>.cpp and registers itself on the app with
// add_<name>_command(); main.cpp calls them in the order they appear in `ahrs --help`.
// A subcommand's callback throws CLI::RuntimeError(message, exit_code) or returns normally;
// exceptions stop at main().
#pragma once

#include <CLI/CLI.hpp>

namespace ahrs::app {

void add_version_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_record_command(CLI::App& app);
void add_replay_command(CLI::App& app);
void add_estimate_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_calibrate_command(CLI::App&);

}  // namespace ahrs::app
