// A digest of calibrate() over every ADC code, to compare the fixed-point code as two compilers
// built it: the board's (arm-none-eabi, Cortex-M4, run in QEMU) and the host's. The
// static_asserts of calibration.hpp prove the constant evaluation only; this proves the code.
//
// For code k = 0 .. 65535 the sample set holds channel c = (k + 7919 c) mod 65536, so every
// channel sees every code once; the digest is the CRC-32 (checksum.hpp) over, per set, the nine
// Q12.20 values (little-endian int32), saturated_mask and railed_mask (little-endian u16) and
// gyro_null_nominal (one byte): 41 bytes a set, 2.6 MiB per calibration.
//
//   const std::uint32_t d = ahrs::all_codes_digest(calibration);
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/calibration.hpp"
#include "ahrs/checksum.hpp"

namespace ahrs {

/// Stride between the codes of neighbouring channels (a prime: all channels differ).
inline constexpr std::uint32_t kDigestChannelStride = 7919;
/// Bytes a sample set adds to the digest.
inline constexpr std::size_t kDigestBytesPerSet = kChannelCount * 4 + 2 + 2 + 1;

/// The sample set the digest uses for code k.
constexpr RawSample digest_sample(std::uint32_t k) {
  RawSample s{};
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    s.codes[c] = static_cast<std::uint16_t>((k + kDigestChannelStride * c) & 0xFFFFu);
  }
  return s;
}

/// CRC-32 of calibrate(cal, digest_sample(k)) for k = 0 .. 65535 (`cal` must be valid).
inline std::uint32_t all_codes_digest(const Calibration& cal) {
  std::uint32_t crc = 0;
  std::array<std::uint8_t, kDigestBytesPerSet> b{};
  for (std::uint32_t k = 0; k < 65536; ++k) {
    const CalibratedSample s = calibrate(cal, digest_sample(k));
    std::size_t at = 0;
    for (const std::int32_t v : s.value) {
      const auto u = static_cast<std::uint32_t>(v);
      for (int i = 0; i < 4; ++i) b[at++] = static_cast<std::uint8_t>(u >> (8 * i));
    }
    for (const std::uint16_t m : {s.saturated_mask, s.railed_mask}) {
      b[at++] = static_cast<std::uint8_t>(m);
      b[at++] = static_cast<std::uint8_t>(m >> 8);
    }
    b[at++] = s.gyro_null_nominal ? 1 : 0;
    crc = crc32(std::span<const std::uint8_t>(b.data(), at), crc);
  }
  return crc;
}

}  // namespace ahrs
