// Raw log format (see raw_log.hpp).
#include "ahrs/io/raw_log.hpp"

#include <cerrno>
#include <charconv>
#include <cstring>

#include "hex.hpp"

namespace ahrs::io {
using detail::hex_value;

void escape_bytes(std::span<const char> bytes, std::string& out) {
  for (const char ch : bytes) {
    const auto b = static_cast<unsigned char>(ch);
    if (b >= 0x21 && b <= 0x7E && b != '\\') {
      out.push_back(ch);
    } else if (b == '\\') {
      out += "\\\\";
    } else if (b == '\r') {
      out += "\\r";
    } else if (b == '\n') {
      out += "\\n";
    } else if (b == '\t') {
      out += "\\t";
    } else {
      out += "\\x";
      detail::append_hex_byte(out, static_cast<std::uint8_t>(b));
    }
  }
}

bool unescape_bytes(std::string_view field, std::vector<char>& out) {
  out.clear();
  for (std::size_t i = 0; i < field.size(); ++i) {
    const auto b = static_cast<unsigned char>(field[i]);
    if (b != '\\') {
      if (b < 0x21 || b > 0x7E) return false;
      out.push_back(field[i]);
      continue;
    }
    if (++i >= field.size()) return false;
    switch (field[i]) {
      case '\\':
        out.push_back('\\');
        break;
      case 'r':
        out.push_back('\r');
        break;
      case 'n':
        out.push_back('\n');
        break;
      case 't':
        out.push_back('\t');
        break;
      case 'x': {
        if (i + 2 >= field.size()) return false;
        const int hi = hex_value(field[i + 1]);
        const int lo = hex_value(field[i + 2]);
        if (hi < 0 || lo < 0) return false;
        out.push_back(static_cast<char>((hi << 4) | lo));
        i += 2;
        break;
      }
      default:
        return false;
    }
  }
  return true;
}

void append_time_us(std::int64_t t_us, std::string& out) {
  if (t_us < 0) t_us = 0;
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, t_us / 1000000);
  out.append(buf, r.ptr);
  out.push_back('.');
  const auto frac = static_cast<int>(t_us % 1000000);
  char f[6];
  int v = frac;
  for (int k = 5; k >= 0; --k) {
    f[k] = static_cast<char>('0' + v % 10);
    v /= 10;
  }
  out.append(f, 6);
}

bool parse_time_us(std::string_view s, std::int64_t& t_us) {
  const std::size_t dot = s.find('.');
  const std::string_view secs = s.substr(0, dot);
  if (secs.empty() || secs.size() > 12) return false;
  std::int64_t sec = 0;
  for (char c : secs) {
    if (c < '0' || c > '9') return false;
    sec = sec * 10 + (c - '0');
  }
  std::int64_t us = 0;
  if (dot != std::string_view::npos) {
    const std::string_view frac = s.substr(dot + 1);
    if (frac.empty() || frac.size() > 6) return false;
    int digits = 0;
    for (char c : frac) {
      if (c < '0' || c > '9') return false;
      us = us * 10 + (c - '0');
      ++digits;
    }
    for (; digits < 6; ++digits) us *= 10;
  }
  t_us = sec * 1000000 + us;
  return true;
}

bool parse_raw_log_line(std::string_view line, RawLogLine& out) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);  // tolerate CRLF files
  const std::size_t sp = line.find(' ');
  if (sp == std::string_view::npos || sp == 0) return false;
  if (!parse_time_us(line.substr(0, sp), out.t_us)) return false;
  return unescape_bytes(line.substr(sp + 1), out.bytes);
}

RawLogWriter::~RawLogWriter() { (void)close(); }

host::Expected<void> RawLogWriter::open(const std::string& path, std::string_view source_note) {
  if (auto s = file_.open(path, host::WriteMode::kLive); !s) return s;
  line_.assign(kRawLogMagic);
  if (!source_note.empty()) {
    line_.push_back(' ');
    line_.append(source_note);
  }
  line_.push_back('\n');
  if (auto s = file_.write(line_); !s) return s;
  return file_.flush();
}

host::Expected<void> RawLogWriter::write(std::int64_t t_us, std::span<const char> bytes) {
  while (!bytes.empty()) {
    const std::size_t n = bytes.size() < kMaxChunkBytes ? bytes.size() : kMaxChunkBytes;
    line_.clear();
    append_time_us(t_us, line_);
    line_.push_back(' ');
    escape_bytes(bytes.first(n), line_);
    line_.push_back('\n');
    if (auto s = file_.write(line_); !s) return s;
    bytes_ += n;
    bytes = bytes.subspan(n);
  }
  return {};
}

host::Expected<void> RawLogWriter::write_link_down(std::int64_t t_us, std::string_view text) {
  line_.assign(kLinkDownTag);
  append_time_us(t_us, line_);
  line_.push_back(' ');
  for (char c : text) line_.push_back(c == '\n' || c == '\r' ? ' ' : c);
  line_.push_back('\n');
  return file_.write(line_);
}

host::Expected<void> RawLogWriter::flush() { return file_.flush(); }

host::Expected<void> RawLogWriter::close() { return file_.commit(); }

}  // namespace ahrs::io
