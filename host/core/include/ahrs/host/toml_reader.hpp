// Reading TOML files with one set of getters and one error format, for every TOML file of the
// project: the host configuration (ahrs/io/config.hpp), the calibration file
// (ahrs/cal/calibration_file.hpp) and the simulated board's scenario file.
//
//   auto doc = ahrs::host::TomlDocument::load("ahrs.toml");   // syntax errors name the line
//   if (!doc) return doc.error();
//   const ahrs::host::TomlTable root = doc->root();
//   if (auto s = root.only({"input", "output"}); !s) return s.error();   // unknown keys
//   auto input = root.table("input");                          // absent: std::nullopt
//   if (!input) return input.error();
//   if (*input) {
//     if (auto s = (*input)->get("baud", baud, {9600, 4000000}); !s) return s.error();
//   }
//
// Every error is "FILE:LINE: KEY: WHAT" (ahrs/host/expected.hpp), KEY the dotted path of the
// value ("output.format", "accel.max[2]", "mounting.matrix[1][0]") and LINE where it stands. The
// WHAT texts are the same for every file:
//   unknown key (known here: a, b, c)        a key the schema does not have
//   missing (required)                       a required key that is absent (line of its table)
//   expected a number, got a string          a wrong type (a number accepts integers too)
//   expected a finite number, got nan        nan or inf where a number is expected
//   value 12 out of range: expected 9600 <= value <= 4000000 [UNIT]
//   expected an array of 3 numbers, got an array of 2
//   expected "ned" or "enu", got "xyz"       a name that is not one of the choices
//   TOML syntax error: ...                   from the parser
// A getter leaves its output untouched when the key is absent, so that defaults stay.
#pragma once

#include <toml++/toml.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>

#include "ahrs/host/expected.hpp"

namespace ahrs::host {

/// Bounds of a number; `lo_open`/`hi_open` exclude the bound itself (0 < g: {0, hi, true}).
struct Range {
  double lo = -1e308;
  double hi = 1e308;
  bool lo_open = false;
  bool hi_open = false;
  std::string_view unit = {};  ///< appended to the range in messages ("mV/(deg/s)")

  [[nodiscard]] bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  /// "9600 <= value <= 4000000", with the unit when there is one.
  [[nodiscard]] std::string text() const;
};

/// "value V out of range: expected " + range.text().
std::string out_of_range_message(double v, const Range& range);
/// `expected "a", "b" or "c", got "x"`.
std::string choice_message(std::string_view got, std::span<const std::string_view> choices);

class TomlTable;

/// One parsed file; its tables are read through root().
class TomlDocument {
 public:
  /// Parses `text`; `source_name` starts every message. Syntax errors: kInvalidArgument.
  static Expected<TomlDocument> parse(std::string_view text, std::string_view source_name);
  /// Reads and parses a file (source name: the path). A file that cannot be read: kNotFound,
  /// "PATH: cannot open: REASON".
  static Expected<TomlDocument> load(const std::filesystem::path& path);

  [[nodiscard]] TomlTable root() const;
  [[nodiscard]] const std::string& source() const { return source_; }

 private:
  std::string source_;
  toml::table table_;
};

/// A table of a document, with the dotted key it stands at. Valid while its document lives.
class TomlTable {
 public:
  TomlTable(const std::string& source, const toml::table& table, std::string key);

  /// The dotted key of this table ("" for the root).
  [[nodiscard]] const std::string& key() const { return key_; }
  /// The dotted key of `name` in this table.
  [[nodiscard]] std::string key_of(std::string_view name) const;
  [[nodiscard]] bool has(std::string_view name) const { return table_->get(name) != nullptr; }
  [[nodiscard]] const toml::node* node(std::string_view name) const { return table_->get(name); }
  /// The line of `name`'s value (0 when absent or unknown).
  [[nodiscard]] std::size_t line_of(std::string_view name) const;

  /// An error at `name` of this table: "FILE:LINE: KEY.NAME: WHAT".
  [[nodiscard]] Error error(std::string_view name, std::string_view what) const;
  /// An error at any dotted `key` standing at `at` (its line), e.g. an array element.
  [[nodiscard]] Error error_at(std::string_view key, const toml::node* at,
                               std::string_view what) const;

  /// The first key not in `known` is an error ("unknown key (known here: ...)").
  [[nodiscard]] Expected<void> only(std::span<const std::string_view> known) const;
  [[nodiscard]] Expected<void> only(std::initializer_list<std::string_view> known) const {
    return only(std::span<const std::string_view>(known.begin(), known.size()));
  }

  /// The sub-table `name`: std::nullopt when absent; an error when it is not a table.
  [[nodiscard]] Expected<std::optional<TomlTable>> table(std::string_view name) const;
  /// The sub-table `name`, which must be there.
  [[nodiscard]] Expected<TomlTable> required_table(std::string_view name) const;

  /// Getters: an absent key leaves `out` as it is. `required` getters also fail on absence.
  [[nodiscard]] Expected<void> get(std::string_view name, std::string& out) const;
  [[nodiscard]] Expected<void> get(std::string_view name, bool& out) const;
  [[nodiscard]] Expected<void> get(std::string_view name, double& out,
                                   const Range& range = {}) const;
  [[nodiscard]] Expected<void> get(std::string_view name, std::int64_t& out,
                                   const Range& range = {}) const;
  template <typename Int>
  requires(std::is_integral_v<Int> && !std::is_same_v<Int, bool> &&
           !std::is_same_v<Int, std::int64_t>)
      [[nodiscard]] Expected<void> get(std::string_view name, Int& out, const Range& range) const {
    std::int64_t v = static_cast<std::int64_t>(out);
    if (auto s = get(name, v, range); !s) return s;
    out = static_cast<Int>(v);
    return {};
  }
  /// One of `choices` by name; `index` receives its position.
  [[nodiscard]] Expected<void> get_choice(std::string_view name,
                                          std::span<const std::string_view> choices,
                                          std::size_t& index) const;

  /// Arrays of exactly three numbers / integers, each in `range`.
  [[nodiscard]] Expected<void> get(std::string_view name, std::array<double, 3>& out,
                                   const Range& range = {}) const;
  [[nodiscard]] Expected<void> get(std::string_view name, std::array<std::uint16_t, 3>& out,
                                   const Range& range) const;
  /// Three rows of three numbers / integers, each in `range`.
  [[nodiscard]] Expected<void> get(std::string_view name, std::array<std::array<double, 3>, 3>& out,
                                   const Range& range = {}) const;
  [[nodiscard]] Expected<void> get(std::string_view name, std::array<std::array<int, 3>, 3>& out,
                                   const Range& range) const;

  /// As get(), but a missing key is an error ("missing (required)").
  template <typename T, typename... R>
  [[nodiscard]] Expected<void> get_required(std::string_view name, T& out, R&&... range) const {
    if (!has(name)) return missing(name);
    return get(name, out, std::forward<R>(range)...);
  }
  /// "missing (required)" at `name`, on the line of this table.
  [[nodiscard]] Error missing(std::string_view name) const;

 private:
  const std::string* source_;
  const toml::table* table_;
  std::string key_;
};

}  // namespace ahrs::host
