// `ahrs`: the host program. Subcommands are registered from cmd_*.cpp (see commands.hpp).
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "commands.hpp"

namespace {
struct ArgumentsChecked {};  // thrown in AHRS_CHECK_ARGS mode once the arguments passed
}  // namespace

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

  // AHRS_CHECK_ARGS set: the command line is parsed and checked (flags, types, ranges, choices,
  // required options, input files that must exist), then the program stops before any
  // subcommand runs. The test of every command example in the docs uses it
  // (tests/lint/check_doc_commands.py). The top-level parse-complete callback runs after every
  // check and before the subcommands' callbacks.
  if (std::getenv("AHRS_CHECK_ARGS") != nullptr) {
    app.parse_complete_callback([] { throw ArgumentsChecked{}; });
  }
  try {
    app.parse(argc, argv);
  } catch (const ArgumentsChecked&) {
    std::fprintf(stderr, "ahrs: arguments checked (AHRS_CHECK_ARGS), nothing run\n");
    return 0;
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ahrs: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
