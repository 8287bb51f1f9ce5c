// The option table of `ahrs run|record|replay` (see options.hpp).
#include "ahrs/io/options.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "ahrs/est/filter_params.hpp"
#include "ahrs/est/filters.hpp"

// The table's entries are designated initializers that name only what an option has; every
// member of RunOption has a default. GCC 12 still warns about each member left out.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace ahrs::io {
namespace {

constexpr std::uint8_t kLive = kRunCommand | kRecordCommand;
constexpr std::uint8_t kAll = kRunCommand | kRecordCommand | kReplayCommand;
constexpr std::uint8_t kEstimating = kRunCommand | kReplayCommand;

// Short ways to name a member of RunOptions.
PipelineConfig& pipe(RunOptions& o) { return o.session.pipeline; }

template <typename Formats>
ChoiceRef format_choice(Formats SessionConfig::*member) {
  return ChoiceRef{format_names<Formats>(),
                   [member](const RunOptions& o) { return format_name(o.session.*member); },
                   [member](RunOptions& o, std::string_view name) {
                     if (auto f = format_by_name<Formats>(name)) o.session.*member = *f;
                   }};
}

ChoiceRef filter_choice() {
  const auto names = est::AnyFilter::names();
  return ChoiceRef{std::vector<std::string_view>(names.begin(), names.end()),
                   [](const RunOptions& o) { return std::string_view(o.session.pipeline.filter); },
                   [](RunOptions& o, std::string_view name) { pipe(o).filter = name; }};
}

ChoiceRef frame_choice() {
  return ChoiceRef{{"ned", "enu"},
                   [](const RunOptions& o) -> std::string_view {
                     return o.session.pipeline.frame == NavFrame::kEnu ? "enu" : "ned";
                   },
                   [](RunOptions& o, std::string_view name) {
                     pipe(o).frame = name == "enu" ? NavFrame::kEnu : NavFrame::kNed;
                   }};
}

host::Expected<void> check_udp_target(std::string_view text) {
  if (text.empty()) return {};
  auto addr = parse_udp_target(text);
  if (!addr) return addr.error();
  return {};
}

// The estimator's descriptors as options: declination_deg in [filter], the rest in
// [filter.params].
void add_filter_params(std::vector<RunOption>& table, std::string_view section, bool declination) {
  for (const est::FilterParam& p : est::kFilterParams) {
    if ((p.key == "declination_deg") != declination) continue;
    RunOption o{.section = section, .name = p.key, .help = p.help, .unit = p.unit};
    if (p.number != nullptr) {
      o.range = {p.lo, p.hi};
      o.scale = p.scale;
      o.binding = OptionRef<double>(
          [m = p.number](RunOptions& r) -> double& { return pipe(r).filter_config.*m; });
    } else {
      o.binding = OptionRef<bool>(
          [m = p.flag](RunOptions& r) -> bool& { return pipe(r).filter_config.*m; });
    }
    table.push_back(std::move(o));
  }
}

std::vector<RunOption> make_table() {
  std::vector<RunOption> t;
  // ---- [input]
  t.push_back({.section = "input",
               .name = "serial",
               .flag = "--serial",
               .commands = kLive,
               .help = "serial device of the board (e.g. /dev/ttyUSB0)",
               .binding = OptionRef<std::string>([](RunOptions & o) -> auto& { return o.serial; }),
               .excludes = "can"});
  t.push_back({.section = "input",
               .name = "baud",
               .flag = "--baud",
               .commands = kLive,
               .help = "serial baud rate (the board: 115200, 230400, 460800, 921600)",
               .range = {9600, 4000000},
               .binding = OptionRef<std::uint32_t>(
                   [](RunOptions & o) -> auto& { return o.session.baud; })});
  t.push_back({.section = "input",
               .name = "can",
               .flag = "--can",
               .commands = kLive,
               .help = "SocketCAN interface of the board (e.g. can0, vcan0)",
               .binding = OptionRef<std::string>([](RunOptions & o) -> auto& { return o.can; }),
               .excludes = "serial"});
  t.push_back({.section = "input",
               .name = "can_base_id",
               .flag = "--can-base-id",
               .commands = kAll,
               .help = "first of the board's ten 11-bit CAN IDs",
               .range = {0, 0x7F6},
               .binding = OptionRef<std::uint16_t>(
                   [](RunOptions & o) -> auto& { return pipe(o).can_layout.base_id; }),
               .hex = true});
  t.push_back(
      {.section = "input",
       .name = "rate_hz",
       .flag = "--rate",
       .commands = kAll,
       .help = "board sample rate until the board reports its own",
       .unit = "Hz",
       .range = {0.1, 10000},
       .binding = OptionRef<double>([](RunOptions & o) -> auto& { return pipe(o).rate_hz; })});
  t.push_back({.section = "input",
               .name = "adopt_board_rate",
               .help = "use the sample rate from the board's status message",
               .binding = OptionRef<bool>(
                   [](RunOptions & o) -> auto& { return pipe(o).adopt_board_rate; })});
  t.push_back({.section = "input",
               .name = "wait_for_device",
               .flag = "--wait",
               .commands = kLive,
               .help = "start even when the device or interface is not there yet (retry)",
               .binding = OptionRef<bool>(
                   [](RunOptions & o) -> auto& { return o.session.wait_for_device; })});
  // ---- [calibration]
  t.push_back({.section = "calibration",
               .name = "file",
               .flag = "--calibration",
               .commands = kAll,
               .help = "calibration file (TOML schema v1; in the file: relative to its folder)",
               .binding = OptionRef<std::string>(
                   [](RunOptions & o) -> auto& { return o.calibration_file; }),
               .text = TextKind::kInputFile});
  t.push_back(
      {.section = "calibration",
       .name = "still_s",
       .flag = "--still",
       .commands = kAll,
       .help = "start-up still period for the gyro null (no gyro.null in the file)",
       .unit = "s",
       .range = {0.01, 300},
       .binding = OptionRef<double>([](RunOptions & o) -> auto& { return pipe(o).still_s; })});
  // 0 is the one value for "wait forever": a negative timeout means nothing more (see
  // docs/host.md), so the file and the command line both take 0 .. 86400.
  t.push_back({.section = "calibration",
               .name = "still_timeout_s",
               .flag = "--still-timeout",
               .commands = kAll,
               .help = "run with the nominal gyro null (output flagged) after this long without a "
                       "still start-up (0: wait forever)",
               .unit = "s",
               .range = {0, 86400},
               .binding = OptionRef<double>(
                   [](RunOptions & o) -> auto& { return pipe(o).still_timeout_s; })});
  t.push_back({.section = "calibration",
               .name = "still_max_p2p_codes",
               .help = "stillness bound per gyro axis over the still period: peak to peak",
               .unit = "codes",
               .range = {1, 65535},
               .binding = OptionRef<std::uint16_t>(
                   [](RunOptions & o) -> auto& { return pipe(o).still_max_p2p_codes; })});
  t.push_back({.section = "calibration",
               .name = "still_max_variance_codes2",
               .help = "stillness bound per gyro axis over the still period: variance",
               .unit = "codes^2",
               .range = {1, 1000000000},
               .binding = OptionRef<std::uint32_t>(
                   [](RunOptions & o) -> auto& { return pipe(o).still_max_variance_codes2; })});
  // ---- [filter], [filter.params]
  t.push_back({.section = "filter",
               .name = "name",
               .flag = "--filter",
               .commands = kEstimating,
               .help = "filter",
               .binding = filter_choice()});
  t.push_back({.section = "filter",
               .name = "frame",
               .flag = "--frame",
               .commands = kEstimating,
               .help = "navigation frame of the output",
               .binding = frame_choice()});
  add_filter_params(t, "filter", /*declination=*/true);
  add_filter_params(t, "filter.params", /*declination=*/false);
  // ---- [output]
  t.push_back({.section = "output",
               .name = "file",
               .flag = "--out",
               .commands = kEstimating,
               .help = "output file: \"-\" stdout, a path, or \"\" for none",
               .binding = OptionRef<std::string>(
                   [](RunOptions & o) -> auto& { return o.session.out_path; })});
  t.push_back({.section = "output",
               .name = "format",
               .flag = "--format",
               .commands = kEstimating,
               .help = "output format",
               .binding = format_choice(&SessionConfig::out_format)});
  t.push_back(
      {.section = "output",
       .name = "udp",
       .flag = "--udp",
       .commands = kEstimating,
       .help = "one UDP datagram per sample to HOST:PORT (PORT alone: 127.0.0.1; \"\": none)",
       .binding =
           OptionRef<std::string>([](RunOptions & o) -> auto& { return o.session.udp_target; }),
       .check = check_udp_target});
  t.push_back({.section = "output",
               .name = "udp_format",
               .flag = "--udp-format",
               .commands = kEstimating,
               .help = "UDP datagram format",
               .binding = format_choice(&SessionConfig::udp_format)});
  t.push_back(
      {.section = "output",
       .name = "http",
       .flag = "--http",
       .commands = kEstimating,
       .help = "live attitude page on [ADDR:]PORT (ADDR 127.0.0.1 unless given; \"\": none)",
       .binding = OptionRef<std::string>([](RunOptions & o) -> auto& { return o.http; })});
  t.push_back({.section = "output",
               .name = "status_interval_s",
               .flag = "--status-interval",
               .commands = kAll,
               .help = "status line period on stderr (0: off)",
               .unit = "s",
               .range = {0, 86400},
               .binding = OptionRef<double>(
                   [](RunOptions & o) -> auto& { return o.session.status_interval_s; })});
  // ---- [record]
  t.push_back({.section = "record",
               .name = "file",
               .flag = "--record",
               .commands = kRunCommand,
               .help = "also record the raw input: raw log (serial) or candump log (CAN)",
               .binding = OptionRef<std::string>(
                   [](RunOptions & o) -> auto& { return o.session.record_path; })});
  return t;
}

// A number as the reference writes it: integers in full ("4000000"), hexadecimal for the
// options that are IDs, others in the shortest form that reads back ("0.0707", "5e-06").
std::string number_text(double v, bool hex = false) {
  char buf[32];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    if (hex && v >= 0) {
      std::snprintf(buf, sizeof buf, "0x%llX", static_cast<unsigned long long>(v));
      return buf;
    }
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v));
    return buf;
  }
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string toml_string(std::string_view s) { return "\"" + std::string(s) + "\""; }

// The comment of an option in the reference: help, then choices or range and unit.
std::string reference_comment(const RunOption& o) {
  std::string c(o.help);
  if (const auto* choice = std::get_if<ChoiceRef>(&o.binding)) {
    c += ": ";
    for (std::size_t i = 0; i < choice->names.size(); ++i) {
      c += (i > 0 ? " | " : "") + std::string(choice->names[i]);
    }
  } else if (o.range.lo > -1e308 || o.range.hi < 1e308) {
    c += "; " + number_text(o.range.lo, o.hex) + " .. " + number_text(o.range.hi, o.hex);
    if (!o.unit.empty()) c += " " + std::string(o.unit);
  } else if (!o.unit.empty()) {
    c += ", " + std::string(o.unit);
  }
  return c;
}

// `text` as "# " comment lines of at most `width` columns.
std::string comment_lines(const std::string& text, std::size_t width) {
  std::string out, line = "#";
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t next = text.find(' ', pos);
    if (next == std::string::npos) next = text.size();
    const std::string word = text.substr(pos, next - pos);
    if (line.size() > 1 && line.size() + 1 + word.size() > width) {
      out += line + "\n";
      line = "#";
    }
    line += " " + word;
    pos = next + 1;
  }
  return out + line + "\n";
}

}  // namespace

std::string RunOption::key() const { return std::string(section) + "." + std::string(name); }

std::string RunOption::value_text(RunOptions& o) const {
  return std::visit(
      [&](const auto& b) -> std::string {
        using B = std::decay_t<decltype(b)>;
        if constexpr (std::is_same_v<B, ChoiceRef>) {
          return toml_string(b.get(o));
        } else if constexpr (std::is_same_v<B, OptionRef<std::string>>) {
          return toml_string(b(o));
        } else if constexpr (std::is_same_v<B, OptionRef<bool>>) {
          return b(o) ? "true" : "false";
        } else if constexpr (std::is_same_v<B, OptionRef<double>>) {
          return number_text(b(o) / scale);
        } else {
          return number_text(static_cast<double>(b(o)), hex);
        }
      },
      binding);
}

void RunOption::copy(RunOptions& to, RunOptions& from) const {
  std::visit(
      [&](const auto& b) {
        using B = std::decay_t<decltype(b)>;
        if constexpr (std::is_same_v<B, ChoiceRef>) {
          b.set(to, b.get(from));
        } else {
          b(to) = b(from);
        }
      },
      binding);
}

const std::vector<RunOption>& run_option_table() {
  static const std::vector<RunOption> table = make_table();
  return table;
}

std::vector<std::string_view> run_option_sections() {
  std::vector<std::string_view> out;
  for (const RunOption& o : run_option_table()) {
    if (out.empty() || out.back() != o.section) out.push_back(o.section);
  }
  return out;
}

std::string config_reference() {
  RunOptions defaults;
  std::string out;
  std::string_view section;
  for (const RunOption& o : run_option_table()) {
    if (o.section != section) {
      if (!section.empty()) out += "\n";
      section = o.section;
      out += "[" + std::string(section) + "]\n";
    }
    out += comment_lines(reference_comment(o), 99);
    out += std::string(o.name) + " = " + o.value_text(defaults) + "\n";
  }
  return out;
}

}  // namespace ahrs::io
