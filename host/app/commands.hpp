// Subcommands of `ahrs`. Each lives in cmd_<name>.cpp and registers itself on the app with
// add_<name>_command(); main.cpp calls them in the order they appear in `ahrs --help`.
// A subcommand's callback fails through its Failure (below) or returns normally; exceptions
// stop at main().
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/est/any_filter.hpp"
#include "ahrs/eval/runner.hpp"
#include "ahrs/host/expected.hpp"

namespace ahrs::app {

/// How a subcommand fails: "ahrs NAME: error: MESSAGE" on stderr, then CLI::RuntimeError(code)
/// ends the program with that exit code.
///   constexpr Failure fail{"calibrate"};
///   if (!f) fail(1, f.error());
class Failure {
 public:
  constexpr explicit Failure(const char* command) : command_(command) {}
  [[noreturn]] void operator()(int code, std::string_view message) const {
    std::fprintf(stderr, "ahrs %s: error: %.*s\n", command_, static_cast<int>(message.size()),
                 message.data());
    throw CLI::RuntimeError(code);
  }
  [[noreturn]] void operator()(int code, const host::Error& e) const { (*this)(code, e.message); }
  [[nodiscard]] const char* command() const { return command_; }

 private:
  const char* command_;
};

/// The one range check of a numeric flag: a finite number in [lo, hi] (CLI::Range alone lets
/// "nan" through). The option table gives lo and hi (the config key's range); exit code 105.
inline CLI::Validator finite_range(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
        if (!std::isfinite(v) || v < lo || v > hi) {
          return "'" + text + "' is not in [" + CLI::detail::to_string(lo) + ", " +
                 CLI::detail::to_string(hi) + "]";
        }
        return {};
      },
      "FINITE in [" + CLI::detail::to_string(lo) + " - " + CLI::detail::to_string(hi) + "]");
}

/// Which filters a command can run: the streaming ones (est::AnyFilter), or those and the
/// offline smoother (eval::filter_names(): + mekf-smooth), for commands that read a whole file.
enum class FilterSet { kStreaming, kWithOffline };

/// The one check of a filter name given on the command line: unless `name` is a filter of `set`
/// (or one of `extra`, e.g. "all"), fails with exit code 2 and
/// "FLAG: unknown filter 'NAME' (valid: [extra, ]mekf, paper, gyro[, mekf-smooth])".
inline void require_filter_name(const Failure& fail, std::string_view flag, std::string_view name,
                                FilterSet set, std::span<const std::string_view> extra = {}) {
  std::vector<std::string_view> valid(extra.begin(), extra.end());
  const auto names =
      set == FilterSet::kWithOffline ? eval::filter_names() : est::AnyFilter::names();
  valid.insert(valid.end(), names.begin(), names.end());
  if (std::find(valid.begin(), valid.end(), name) != valid.end()) return;
  fail(2, std::string(flag) + ": " + host::unknown_name_message("filter", name, valid));
}

void add_version_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_record_command(CLI::App& app);
void add_replay_command(CLI::App& app);
void add_estimate_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_calibrate_command(CLI::App&);
void add_board_command(CLI::App& app);

}  // namespace ahrs::app
