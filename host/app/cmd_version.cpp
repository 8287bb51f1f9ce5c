#include <cstdio>

#include "commands.hpp"

#ifndef AHRS_VERSION
#define AHRS_VERSION "0.1.0"
#endif

namespace ahrs::app {

void add_version_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("version", "Print the program's version");
  cmd->callback([] { std::printf("ahrs %s\n", AHRS_VERSION); });
}

}  // namespace ahrs::app
