// The options of `ahrs run|record|replay`: one table from which the configuration file's keys,
// the command-line flags, the ranges, the defaults, the help and the reference in docs/host.md
// all come.
//
// Where a value lives: RunOptions below (the defaults are those of SessionConfig, PipelineConfig
// and est::FilterConfig, written once, in those structs). What a value is called, where it may
// be given and what it may be: its RunOption in run_option_table() (options.cpp). The filter's
// parameters come from the estimator's own descriptors (ahrs/est/filter_params.hpp), so every
// FilterConfig field is an option without an entry here.
//
// Adding an option: a member (with its default) in the config struct it belongs to, and one
// RunOption in options.cpp. The file reader (config.hpp), the command line (host/app) and the
// reference text (config_reference(), checked against docs/host.md by a test) follow.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "ahrs/host/expected.hpp"
#include "ahrs/host/toml_reader.hpp"
#include "ahrs/io/session.hpp"

namespace ahrs::io {

/// Everything `ahrs run|record|replay` can be told.
struct RunOptions {
  RunOptions() { session.out_path = "-"; }  // the commands write to stdout unless told otherwise

  std::string serial;            ///< serial device (exclusive with can)
  std::string can;               ///< SocketCAN interface (exclusive with serial)
  std::string calibration_file;  ///< calibration TOML ("" = none given)
  std::string http;              ///< the live page's "[ADDR:]PORT" ("" = none; host/web)
  /// The rest: input options, pipeline (rate, start-up null, filter), outputs, recording. The
  /// input kind and device come from serial / can (or the replayed file).
  SessionConfig session;
};

/// Which subcommands have an option's flag.
enum RunCommand : std::uint8_t {
  kRunCommand = 1u << 0,
  kRecordCommand = 1u << 1,
  kReplayCommand = 1u << 2,
};

/// How an option's value is read and written: a reference into RunOptions of its type, or a
/// choice among names (stored as whatever the member is: an enum, a variant, a string).
template <typename T>
using OptionRef = std::function<T&(RunOptions&)>;
struct ChoiceRef {
  std::vector<std::string_view> names;                     ///< the valid names, in order
  std::function<std::string_view(const RunOptions&)> get;  ///< the current name
  std::function<void(RunOptions&, std::string_view)> set;  ///< a name of `names`
};
using OptionBinding = std::variant<OptionRef<std::string>, OptionRef<bool>, OptionRef<double>,
                                   OptionRef<std::uint16_t>, OptionRef<std::uint32_t>, ChoiceRef>;

/// What a text option holds.
enum class TextKind : std::uint8_t {
  kText,       ///< any text
  kInputFile,  ///< an existing file; in the configuration file relative to its folder
};

/// One option.
struct RunOption {
  std::string_view section;   ///< TOML table: "input", "filter.params", ...
  std::string_view name;      ///< TOML key within it
  std::string_view flag;      ///< command-line flag ("--baud"), "" for the file only
  std::uint8_t commands = 0;  ///< RunCommand bits: the subcommands with the flag
  std::string_view help;      ///< one line, lower case, no unit
  std::string_view unit;      ///< "Hz", "s", ... ("" for none)
  host::Range range;          ///< numbers: the valid values (in the file's unit)
  double scale = 1.0;         ///< member = value * scale
  OptionBinding binding;
  TextKind text = TextKind::kText;
  std::string_view excludes;  ///< name of an option of the same section it excludes
  /// Extra check of a text value (e.g. the UDP target); null: none.
  std::function<host::Expected<void>(std::string_view)> check;
  bool hex = false;  ///< integers shown in hexadecimal (CAN IDs)

  /// "input.baud".
  [[nodiscard]] std::string key() const;
  /// The value in `o` as the file writes it ("115200", "\"mekf\"", "true", "0x100").
  [[nodiscard]] std::string value_text(RunOptions& o) const;
  /// Copies this option's value from `from` to `to`.
  void copy(RunOptions& to, RunOptions& from) const;
};

/// The table, in the order of the reference (sections input, calibration, filter,
/// filter.params, output, record).
const std::vector<RunOption>& run_option_table();

/// The sections of the table, in order.
std::vector<std::string_view> run_option_sections();

/// The configuration file's reference: every section and key with its default, range, unit and
/// help, as TOML with comments (docs/host.md holds this text; a test compares them).
std::string config_reference();

}  // namespace ahrs::io
