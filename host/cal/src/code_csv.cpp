// CSV of raw codes (code_csv.hpp).
#include "ahrs/cal/code_csv.hpp"

#include <array>
#include <cerrno>
#include <charconv>
#include <fstream>
#include <string>
#include <system_error>

#include "ahrs/gpadc.hpp"

namespace ahrs::cal {

using host::Error;
using host::Expected;
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

constexpr std::array<std::array<std::string_view, 3>, kChannelCount> kNames = {{
    {"a_x", "ax", "c0"},
    {"a_y", "ay", "c1"},
    {"a_z", "az", "c2"},
    {"g_x", "gx", "c3"},
    {"g_y", "gy", "c4"},
    {"g_z", "gz", "c5"},
    {"m_x", "mx", "c6"},
    {"m_y", "my", "c7"},
    {"m_z", "mz", "c8"},
}};

bool parse_code(std::string_view s, std::uint16_t& out) {
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    s.remove_prefix(2);
    base = 16;
  }
  if (s.empty()) return false;
  unsigned v = 0;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v, base);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || v > 65535) return false;
  out = static_cast<std::uint16_t>(v);
  return true;
}

}  // namespace

Expected<std::vector<RawSample>> read_code_csv(std::istream& in, std::string_view source_name) {
  const std::string src(source_name);
  std::string line;
  std::size_t line_no = 0;
  std::vector<std::string_view> header;
  std::string header_line;
  std::array<std::size_t, kChannelCount> col{};
  bool have_header = false;
  std::vector<RawSample> out;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    if (!have_header) {
      header_line = std::string(t);
      header = split(header_line);
      for (std::size_t c = 0; c < kChannelCount; ++c) {
        bool found = false;
        for (std::size_t i = 0; i < header.size() && !found; ++i) {
          for (std::string_view name : kNames[c]) {
            if (header[i] == name) {
              col[c] = i;
              found = true;
              break;
            }
          }
        }
        if (!found) {
          return Error{src + ":" + std::to_string(line_no) + ": header has no column " +
                       std::string(kNames[c][0]) + " (or " + std::string(kNames[c][1]) + ", " +
                       std::string(kNames[c][2]) + ")"};
        }
      }
      have_header = true;
      continue;
    }
    const auto fields = split(t);
    if (fields.size() != header.size()) {
      return Error{src + ":" + std::to_string(line_no) + ": " + std::to_string(fields.size()) +
                   " fields, the header has " + std::to_string(header.size())};
    }
    RawSample s;
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      if (!parse_code(fields[col[c]], s.codes[c])) {
        return Error{src + ":" + std::to_string(line_no) + ": " + std::string(header[col[c]]) +
                     ": expected a code 0..65535 or 0x0000..0xFFFF, got '" +
                     std::string(fields[col[c]]) + "'"};
      }
    }
    out.push_back(s);
  }
  if (in.bad()) return Error{src + ": read error"};
  if (!have_header) return Error{src + ": no header line"};
  return out;
}

Expected<std::vector<RawSample>> read_code_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) {
    return Error{StatusCode::kNotFound,
                 path.string() +
                     ": cannot open: " + std::error_code(errno, std::generic_category()).message()};
  }
  return read_code_csv(in, path.string());
}

Expected<std::vector<RawSample>> read_gpadc_capture(std::istream& in, std::string_view source_name,
                                                    std::uint64_t* rejected) {
  ahrs::GpadcDecoder dec;
  std::vector<RawSample> out;
  std::array<char, 4096> buf{};
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    dec.feed(std::span<const char>(buf.data(), n), [&](const ahrs::Message& m) {
      if (m.kind == ahrs::MessageKind::kFrame) out.push_back(m.frame.sample);
    });
  }
  if (in.bad()) return Error{std::string(source_name) + ": read error"};
  if (rejected != nullptr) *rejected = dec.counters().rejected_total();
  if (out.empty()) {
    return Error{std::string(source_name) + ": no $GPADC frame found (" +
                 std::to_string(dec.counters().rejected_total()) + " rejected sentences)"};
  }
  return out;
}

Expected<std::vector<RawSample>> read_gpadc_capture(const std::filesystem::path& path,
                                                    std::uint64_t* rejected) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Error{StatusCode::kNotFound,
                 path.string() +
                     ": cannot open: " + std::error_code(errno, std::generic_category()).message()};
  }
  return read_gpadc_capture(in, path.string(), rejected);
}

}  // namespace ahrs::cal
