// Options shared by `ahrs run`, `ahrs record` and `ahrs replay`: the flags of the option table
// (ahrs/io/options.hpp) registered on a CLI11 subcommand, the config file, and the merge
// "defaults < config file < command-line flags".
#pragma once

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "ahrs/io/config.hpp"
#include "ahrs/io/options.hpp"
#include "commands.hpp"

namespace ahrs::app {

/// Flag values as parsed, and the CLI11 options (to ask whether a flag was given).
struct RunFlags {
  io::RunOptions v;  ///< values of the flags (defaults where not given)
  std::string config;
  double duration_s = 0.0;
  std::map<std::string, std::string, std::less<>> choice;  ///< choice flags' text, by flag
  std::map<std::string, CLI::Option*, std::less<>> opt;    ///< by flag ("--baud")

  bool given(std::string_view flag) const {
    auto it = opt.find(flag);
    return it != opt.end() && it->second->count() > 0;
  }
};

/// The help of a table option on the command line: its help, its choices or range and unit,
/// and its default.
inline std::string flag_help(const io::RunOption& o) {
  io::RunOptions defaults;
  std::string h(o.help);
  h[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(h[0])));
  if (const auto* choice = std::get_if<io::ChoiceRef>(&o.binding)) {
    h += ": ";
    for (std::size_t i = 0; i < choice->names.size(); ++i) {
      h += (i > 0 ? ", " : "") + std::string(choice->names[i]);
    }
  } else if (!o.unit.empty()) {
    h += ", " + std::string(o.unit);
  }
  const std::string d = o.value_text(defaults);
  if (!std::holds_alternative<io::OptionRef<bool>>(o.binding) && d != "\"\"") {
    h += " (default " + d + ")";
  }
  return h;
}

/// Adds the flags of the table options that `command` (an io::RunCommand bit) has.
inline void add_table_flags(CLI::App* cmd, RunFlags& f, std::uint8_t command) {
  for (const io::RunOption& o : io::run_option_table()) {
    if (o.flag.empty() || (o.commands & command) == 0) continue;
    const std::string flag(o.flag);
    const std::string help = flag_help(o);
    CLI::Option* added = std::visit(
        [&](const auto& b) -> CLI::Option* {
          using B = std::decay_t<decltype(b)>;
          if constexpr (std::is_same_v<B, io::ChoiceRef>) {
            std::vector<std::string> names(b.names.begin(), b.names.end());
            return cmd->add_option(flag, f.choice[flag], help)->check(CLI::IsMember(names));
          } else if constexpr (std::is_same_v<B, io::OptionRef<bool>>) {
            return cmd->add_flag(flag, b(f.v), help);
          } else if constexpr (std::is_same_v<B, io::OptionRef<std::string>>) {
            CLI::Option* x = cmd->add_option(flag, b(f.v), help);
            if (o.text == io::TextKind::kInputFile) x->check(CLI::ExistingFile);
            return x;
          } else if constexpr (std::is_same_v<B, io::OptionRef<double>>) {
            return cmd->add_option(flag, b(f.v), help)->check(finite_range(o.range.lo, o.range.hi));
          } else {
            return cmd->add_option(flag, b(f.v), help)
                ->check(CLI::Range(static_cast<std::int64_t>(o.range.lo),
                                   static_cast<std::int64_t>(o.range.hi)));
          }
        },
        o.binding);
    f.opt[flag] = added;
  }
  // Options that exclude each other on the command line too (registered once per pair).
  const auto& table = io::run_option_table();
  for (std::size_t i = 0; i < table.size(); ++i) {
    for (std::size_t j = i + 1; j < table.size(); ++j) {
      const bool pair = table[i].section == table[j].section && table[i].excludes == table[j].name;
      const auto a = f.opt.find(table[i].flag), b = f.opt.find(table[j].flag);
      if (pair && a != f.opt.end() && b != f.opt.end()) a->second->excludes(b->second);
    }
  }
}

/// The longest --duration (about 31 years): a bound a user can read in the error message.
inline constexpr double kMaxDuration_s = 1e9;

/// The flags of a command that are not configuration (--config, --duration for live input).
inline void add_command_flags(CLI::App* cmd, RunFlags& f, bool live) {
  f.opt["--config"] =
      cmd->add_option("--config", f.config, "Configuration file (TOML, see docs/host.md)")
          ->check(CLI::ExistingFile);
  if (!live) return;
  f.opt["--duration"] = cmd->add_option("--duration", f.duration_s,
                                        "Stop after this many seconds (default: run until stopped)")
                            ->check(finite_range(0.0, kMaxDuration_s));
}

/// Merges defaults < --config file < flags into the final options.
inline io::RunOptions merge_options(const Failure& fail, RunFlags& f) {
  io::RunOptions o;
  if (!f.config.empty()) {
    if (auto s = io::load_config_file(f.config, o); !s) fail(2, s.error());
  }
  for (const io::RunOption& opt : io::run_option_table()) {
    if (opt.flag.empty() || !f.given(opt.flag)) continue;
    if (const auto* choice = std::get_if<io::ChoiceRef>(&opt.binding)) {
      choice->set(o, f.choice[std::string(opt.flag)]);
    } else {
      opt.copy(o, f.v);
    }
    // A flag replaces what the file gave for the option it excludes (--serial over input.can).
    for (const io::RunOption& other : io::run_option_table()) {
      if (other.section == opt.section && other.name == opt.excludes) {
        io::RunOptions defaults;
        other.copy(o, defaults);
      }
    }
  }
  for (const io::RunOption& opt : io::run_option_table()) {
    if (!opt.check) continue;
    const auto* text = std::get_if<io::OptionRef<std::string>>(&opt.binding);
    if (text == nullptr) continue;
    if (auto s = opt.check((*text)(o)); !s) fail(2, s.error());
  }
  return o;
}

/// SIGINT/SIGTERM set this; the session loop then ends cleanly (outputs flushed).
inline volatile std::sig_atomic_t g_stop = 0;
inline void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = [](int) { g_stop = 1; };
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// Opens the session or fails: exit code 2 for a bad configuration (an output that is the same
/// file as an input or another output, a bad filter or UDP target), 1 for the input (no such
/// device, an unreadable log), 3 for an output or the recording that cannot be created. The files
/// the session does not open itself (--config,
/// --calibration) are checked against its outputs.
inline std::unique_ptr<io::Session> open_session(const Failure& fail, io::SessionConfig cfg,
                                                 const RunFlags& f, const io::RunOptions& o) {
  cfg.files.push_back({"--config", f.config});
  cfg.files.push_back({"--calibration", o.calibration_file});
  // No --rate: the rate is the board's, from its status messages, and the start-up null waits
  // for it (a 1 kHz board judged at the 100 Hz default is never still). Live and replayed alike,
  // so that a run's record replays to the same rows.
  cfg.pipeline.wait_for_board_rate = !f.given("--rate");
  io::Session::OpenFailure what{};
  auto session = io::Session::open(cfg, &what);
  if (!session) {
    using F = io::Session::OpenFailure;
    fail(what == F::kConfig ? 2 : what == F::kOutput ? 3 : 1, session.error());
  }
  return std::move(*session);
}

/// Runs a session to its end; prints the summary; exit code: 0 ok, 1 input failure (a read
/// error, a truncated log, no frames), 3 an output or the recording could not be written.
inline void run_session(const Failure& fail, io::Session& s, bool progress) {
  install_stop_handlers();
  const auto st = s.run(&g_stop, progress);
  std::fprintf(stderr, "%s\n", s.summary().c_str());
  if (!st) fail(s.output_failed() ? 3 : 1, st.error());
}

}  // namespace ahrs::app
