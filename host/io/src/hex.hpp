// Hexadecimal digits for the log formats (raw_log.cpp, candump_log.cpp). Internal to ahrs_io.
#pragma once

#include <cstdint>
#include <string>

namespace ahrs::io::detail {

inline constexpr char kHexDigits[] = "0123456789ABCDEF";

/// The value of one hex digit (either case), or -1.
inline int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// Appends `b` as two upper-case digits.
inline void append_hex_byte(std::string& out, std::uint8_t b) {
  out.push_back(kHexDigits[b >> 4]);
  out.push_back(kHexDigits[b & 0xF]);
}

}  // namespace ahrs::io::detail
