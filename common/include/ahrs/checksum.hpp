// Checksums used on the wire and in flash records.
//
//   nmea_checksum(): the NMEA-0183 sentence checksum, the XOR of every byte between '$' and '*'
//                    (both excluded), written as two upper-case hex digits after '*'.
//                    nmea_checksum("GPSTS,3600,360000,0,0,1.2,0,100,1,0,0,1,0,0,0,0,12,0")
//                    == 0x70 (the worked example of board_status.hpp).
//   crc32():         CRC-32/ISO-HDLC (the zlib/Ethernet CRC: reflected polynomial 0xEDB88320,
//                    init 0xFFFFFFFF, final XOR 0xFFFFFFFF). crc32("123456789") == 0xCBF43926.
//                    Bitwise, table-free (small on the target; records are short).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace ahrs {

/// XOR of all bytes of `body` (pass the bytes strictly between '$' and '*').
constexpr std::uint8_t nmea_checksum(std::span<const char> body) {
  std::uint8_t x = 0;
  for (char c : body) {
    x ^= static_cast<std::uint8_t>(c);
  }
  return x;
}
constexpr std::uint8_t nmea_checksum(std::string_view body) {
  return nmea_checksum(std::span<const char>(body.data(), body.size()));
}

/// Continues a CRC-32/ISO-HDLC over `data`; start with `crc = 0` for a fresh CRC.
/// crc32(b, crc32(a)) == crc32(a + b).
constexpr std::uint32_t crc32(std::span<const std::uint8_t> data, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::uint8_t b : data) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) {
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
  }
  return ~crc;
}
inline std::uint32_t crc32(std::span<const std::byte> data, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::byte b : data) {
    crc ^= static_cast<std::uint8_t>(b);
    for (int k = 0; k < 8; ++k) {
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
  }
  return ~crc;
}

/// Upper-case hex digit of the low nibble of `v`.
constexpr char hex_digit(unsigned v) { return "0123456789ABCDEF"[v & 0xFu]; }

/// Value of a hex digit (0-9, A-F, a-f), or -1.
constexpr int hex_value(char c) {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + 10;
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + 10;
  }
  return -1;
}

static_assert(nmea_checksum(std::string_view(
                  "GPSTS,3600,360000,0,0,1.2,0,100,1,0,0,1,0,0,0,0,12,0")) == 0x70);

}  // namespace ahrs
