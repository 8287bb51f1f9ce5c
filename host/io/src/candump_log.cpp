// candump -l log lines (see candump_log.hpp).
#include "ahrs/io/candump_log.hpp"

#include "ahrs/io/raw_log.hpp"
#include "hex.hpp"

namespace ahrs::io {
namespace {

using detail::hex_value;
using detail::kHexDigits;

bool parse_hex(std::string_view s, std::uint32_t& v) {
  v = 0;
  if (s.empty()) return false;
  for (char c : s) {
    const int h = hex_value(c);
    if (h < 0) return false;
    v = (v << 4) | static_cast<std::uint32_t>(h);
  }
  return true;
}

void put_hex(std::uint32_t v, int digits, std::string& out) {
  for (int k = digits - 1; k >= 0; --k) out.push_back(kHexDigits[(v >> (4 * k)) & 0xF]);
}

}  // namespace

CandumpParse parse_candump_line(std::string_view line, CandumpRecord& out) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.size() < 4 || line.front() != '(') return CandumpParse::kMalformed;
  const std::size_t close = line.find(')');
  if (close == std::string_view::npos) return CandumpParse::kMalformed;
  if (!parse_time_us(line.substr(1, close - 1), out.t_us)) return CandumpParse::kMalformed;
  std::string_view rest = line.substr(close + 1);
  if (rest.empty() || rest.front() != ' ') return CandumpParse::kMalformed;
  rest.remove_prefix(1);
  const std::size_t sp = rest.find(' ');
  if (sp == std::string_view::npos || sp == 0) return CandumpParse::kMalformed;
  out.interface.assign(rest.substr(0, sp));
  std::string_view frame = rest.substr(sp + 1);
  // A trailing comment or flags field (newer candump versions may add " T"/" R") is ignored.
  if (const std::size_t sp2 = frame.find(' '); sp2 != std::string_view::npos) {
    frame = frame.substr(0, sp2);
  }
  const std::size_t hash = frame.find('#');
  if (hash == std::string_view::npos) return CandumpParse::kMalformed;
  const std::string_view id_text = frame.substr(0, hash);
  std::string_view data = frame.substr(hash + 1);
  if (!data.empty() && data.front() == '#') return CandumpParse::kFd;

  std::uint32_t id = 0;
  if (!parse_hex(id_text, id)) return CandumpParse::kMalformed;
  out.frame = hal::CanFrame{};
  out.error_frame = false;
  if (id_text.size() == 3) {
    if (id > 0x7FF) return CandumpParse::kMalformed;
    out.frame.id = id;
  } else if (id_text.size() == 8) {
    if (id & kCanErrFlag) {
      out.error_frame = true;
      out.frame.id = id & 0x1FFFFFFFu;
    } else {
      out.frame.extended = true;
      out.frame.id = id & 0x1FFFFFFFu;
    }
  } else {
    return CandumpParse::kMalformed;
  }

  if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    out.frame.remote = true;
    out.frame.dlc = 0;
    if (data.size() == 2 && data[1] >= '0' && data[1] <= '8') {
      out.frame.dlc = static_cast<std::uint8_t>(data[1] - '0');
    } else if (data.size() != 1) {
      return CandumpParse::kMalformed;
    }
    return CandumpParse::kOk;
  }
  // Data bytes, optionally separated by '.' (canplayer accepts that form too).
  std::size_t n = 0;
  for (std::size_t i = 0; i < data.size();) {
    if (data[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= data.size() || n >= 8) return CandumpParse::kMalformed;
    const int hi = hex_value(data[i]);
    const int lo = hex_value(data[i + 1]);
    if (hi < 0 || lo < 0) return CandumpParse::kMalformed;
    out.frame.data[n++] = static_cast<std::byte>((hi << 4) | lo);
    i += 2;
  }
  out.frame.dlc = static_cast<std::uint8_t>(n);
  return CandumpParse::kOk;
}

void format_candump_line(std::int64_t t_us, std::string_view interface, const hal::CanFrame& frame,
                         bool error_frame, std::string& out) {
  out.push_back('(');
  // candump writes the seconds zero-padded to ten digits.
  std::string t;
  append_time_us(t_us, t);
  const std::size_t dot = t.find('.');
  for (std::size_t k = dot; k < 10; ++k) out.push_back('0');
  out += t;
  out += ") ";
  out.append(interface);
  out.push_back(' ');
  if (error_frame) {
    put_hex((frame.id & 0x1FFFFFFFu) | kCanErrFlag, 8, out);
  } else if (frame.extended) {
    put_hex(frame.id & 0x1FFFFFFFu, 8, out);
  } else {
    put_hex(frame.id & 0x7FFu, 3, out);
  }
  out.push_back('#');
  if (frame.remote) {
    // candump writes a remote frame's DLC after the R unless it is 0 (can-utils lib.c).
    out.push_back('R');
    if (frame.dlc > 0) out.push_back(static_cast<char>('0' + (frame.dlc > 8 ? 8 : frame.dlc)));
  } else {
    const std::size_t n = frame.dlc > 8 ? 8 : frame.dlc;
    for (std::size_t i = 0; i < n; ++i) {
      const auto b = static_cast<unsigned>(frame.data[i]);
      detail::append_hex_byte(out, static_cast<std::uint8_t>(b));
    }
  }
  out.push_back('\n');
}

}  // namespace ahrs::io
