// The configuration file of the host program, read through the option table (see config.hpp).
#include "ahrs/io/config.hpp"

#include <filesystem>

#include "ahrs/host/toml_reader.hpp"

namespace ahrs::io {
namespace {

using host::Error;
using host::Expected;
using host::TomlTable;

// Reads one option from its table (absent: the value stays).
Expected<void> read_option(const RunOption& opt, const TomlTable& t, const std::string& base_dir,
                           RunOptions& o) {
  if (!t.has(opt.name)) return {};
  host::Range range = opt.range;
  range.unit = opt.unit;
  return std::visit(
      [&](const auto& b) -> Expected<void> {
        using B = std::decay_t<decltype(b)>;
        if constexpr (std::is_same_v<B, ChoiceRef>) {
          std::size_t i = 0;
          auto s = t.get_choice(opt.name, b.names, i);
          if (s) b.set(o, b.names[i]);
          return s;
        } else if constexpr (std::is_same_v<B, OptionRef<std::string>>) {
          std::string v;
          if (auto s = t.get(opt.name, v); !s) return s;
          if (opt.check) {
            if (auto s = opt.check(v); !s) return t.error(opt.name, s.message());
          }
          if (opt.text == TextKind::kInputFile && !v.empty()) {
            std::filesystem::path p(v);
            if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
            v = p.string();
          }
          if (opt.text != TextKind::kInputFile || !v.empty()) b(o) = v;
          return {};
        } else if constexpr (std::is_same_v<B, OptionRef<bool>>) {
          return t.get(opt.name, b(o));
        } else if constexpr (std::is_same_v<B, OptionRef<double>>) {
          double v = 0;
          auto s = t.get(opt.name, v, range);
          if (s) b(o) = v * opt.scale;
          return s;
        } else {
          return t.get(opt.name, b(o), range);
        }
      },
      opt.binding);
}

// The sub-sections of `section` ("" for the root): "filter" has "params".
std::vector<std::string_view> child_sections(std::string_view section) {
  std::vector<std::string_view> out;
  for (std::string_view s : run_option_sections()) {
    if (section.empty()) {
      if (s.find('.') == std::string_view::npos) out.push_back(s);
      continue;
    }
    if (s.size() <= section.size() + 1 || s.substr(0, section.size()) != section ||
        s[section.size()] != '.') {
      continue;
    }
    const std::string_view rest = s.substr(section.size() + 1);
    if (rest.find('.') == std::string_view::npos) out.push_back(rest);
  }
  return out;
}

// A text option set to "" is not given (the reference in docs/host.md writes `serial = ""` and
// `can = ""`, and must load as written).
bool given_in(const TomlTable& t, std::string_view name, std::string_view section, RunOptions& o) {
  if (!t.has(name)) return false;
  for (const RunOption& opt : run_option_table()) {
    if (opt.section != section || opt.name != name) continue;
    if (const auto* text = std::get_if<OptionRef<std::string>>(&opt.binding)) {
      return !(*text)(o).empty();
    }
  }
  return true;
}

// Two options of the table that exclude each other, both given: an error at the later one.
Expected<void> check_exclusive(const TomlTable& t, RunOptions& o) {
  for (const RunOption& opt : run_option_table()) {
    if (opt.section != t.key() || opt.excludes.empty()) continue;
    if (!given_in(t, opt.name, t.key(), o) || !given_in(t, opt.excludes, t.key(), o)) continue;
    const std::string_view at =
        t.line_of(opt.excludes) > t.line_of(opt.name) ? opt.excludes : opt.name;
    return t.error(
        at, "give either " + t.key_of(opt.name) + " or " + t.key_of(opt.excludes) + ", not both");
  }
  return {};
}

// Applies the table `t` (the section it stands for: t.key()) and its sub-tables.
Expected<void> apply_table(const TomlTable& t, const std::string& base_dir, RunOptions& o) {
  const std::vector<std::string_view> children = child_sections(t.key());
  std::vector<std::string_view> keys;
  for (const RunOption& opt : run_option_table()) {
    if (opt.section == t.key()) keys.push_back(opt.name);
  }
  keys.insert(keys.end(), children.begin(), children.end());
  if (auto s = t.only(keys); !s) return s;
  for (const RunOption& opt : run_option_table()) {
    if (opt.section != t.key()) continue;
    if (auto s = read_option(opt, t, base_dir, o); !s) return s;
  }
  if (auto s = check_exclusive(t, o); !s) return s;
  for (std::string_view child : children) {
    auto sub = t.table(child);
    if (!sub) return sub.error();
    if (*sub) {
      if (auto s = apply_table(**sub, base_dir, o); !s) return s;
    }
  }
  return {};
}

}  // namespace

Expected<void> apply_config_text(std::string_view text, std::string_view source_name,
                                 const std::string& base_dir, RunOptions& opts) {
  auto doc = host::TomlDocument::parse(text, source_name);
  if (!doc) return doc.error();
  RunOptions tmp = opts;  // all or nothing
  if (auto s = apply_table(doc->root(), base_dir, tmp); !s) return s;
  opts = tmp;
  return {};
}

Expected<void> load_config_file(const std::string& path, RunOptions& opts) {
  auto doc = host::TomlDocument::load(path);
  if (!doc) {
    return Error{doc.code(), doc.code() == StatusCode::kNotFound
                                 ? path + ": cannot open the configuration file"
                                 : doc.message()};
  }
  RunOptions tmp = opts;
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  if (auto s = apply_table(doc->root(), base_dir, tmp); !s) return s;
  opts = tmp;
  return {};
}

Expected<SessionConfig> make_session_config(const RunOptions& o, InputKind kind,
                                            const std::string& device, bool calibration_optional) {
  SessionConfig out = o.session;
  out.input = kind;
  out.device = device;
  if (o.calibration_file.empty()) {
    if (calibration_optional) return out;
    return Error{StatusCode::kFailedPrecondition,
                 "no calibration: give --calibration FILE (or calibration.file in --config); "
                 "`ahrs-board-sim --write-calibration FILE` writes the simulated board's"};
  }
  auto cal = cal::HostCalibration::load(o.calibration_file);
  if (!cal) return cal.error();
  out.pipeline.calibration = *cal;
  out.calibration_source = o.calibration_file;
  return out;
}

Expected<SessionConfig> live_session_config(const RunOptions& o, bool calibration_optional) {
  if (o.serial.empty() && o.can.empty()) {
    return Error{
        "no input: give --serial DEV or --can IFACE (or input.serial/input.can in "
        "--config)"};
  }
  const bool can = !o.can.empty();
  return make_session_config(o, can ? InputKind::kCan : InputKind::kSerial, can ? o.can : o.serial,
                             calibration_optional);
}

}  // namespace ahrs::io
