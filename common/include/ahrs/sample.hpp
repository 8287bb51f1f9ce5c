// One sample set as the board captures it: nine 16-bit ADC codes, in the paper's frame order.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace ahrs {

/// Number of ADC channels in one sample set.
inline constexpr std::size_t kChannelCount = 9;

/// Channel order, the same on the wire ($GPADC fields, CAN signals) and in memory:
/// accelerometer X Y Z, gyro X Y Z, magnetometer X Y Z (paper section 2.2).
enum class Channel : std::uint8_t {
  kAccelX = 0,
  kAccelY,
  kAccelZ,
  kGyroX,
  kGyroY,
  kGyroZ,
  kMagX,
  kMagY,
  kMagZ,
};

constexpr std::size_t index(Channel c) { return static_cast<std::size_t>(c); }

/// Raw ADC codes of one sample set (0..65535 each, 5 V reference: code = V / 5 V * 65536).
struct RawSample {
  std::array<std::uint16_t, kChannelCount> codes{};

  constexpr std::uint16_t operator[](Channel c) const { return codes[index(c)]; }
  constexpr std::uint16_t& operator[](Channel c) { return codes[index(c)]; }
  friend constexpr bool operator==(const RawSample&, const RawSample&) = default;
};

}  // namespace ahrs
