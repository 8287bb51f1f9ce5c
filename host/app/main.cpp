// `ahrs`: the host program. Subcommands are registered from cmd_*.cpp (see commands.hpp).
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "Strapdown AHRS host program: live attitude from the sensor board, recording, "
      "replay, estimation on files, evaluation.",
      "ahrs"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Show help for every subcommand");

  ahrs::app::add_version_command(app);
  ahrs::app::add_run_command(app);
  ahrs::app::add_record_command(app);
  ahrs::app::add_replay_command(app);
  ahrs::app::add_estimate_command(app);
  ahrs::app::add_eval_command(app);
  ahrs::app::add_plot_command(app);
  ahrs::app::add_calibrate_command(app);
  ahrs::app::add_board_command(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ahrs: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
