// Shared helpers of the host io tests: a calibration like the simulated board's, frame makers.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/gpadc.hpp"
#include "ahrs/sample.hpp"

namespace ahrs::test {

/// The simulated board's nominal calibration (ahrs-board-sim --write-calibration), with or
/// without a gyro null.
inline std::string calibration_toml(bool with_null) {
  std::string s =
      "version = 1\n"
      "g_mps2 = 9.81\n"
      "mag_field_gauss = 0.5\n"
      "[accel]\nmax = [45862, 45888, 45862]\nmin = [19569, 19726, 19542]\n"
      "[mag]\nmax = [45665, 46111, 45678]\nmin = [19346, 19844, 19542]\n"
      "[gyro]\nsensitivity_mv_per_dps = [12.5, 12.5, 12.5]\n";
  if (with_null) s += "null = [32768, 32768, 32768]\n";
  return s;
}

inline cal::HostCalibration host_calibration(bool with_null) {
  auto f = cal::parse_calibration_toml(calibration_toml(with_null), "test-calibration.toml");
  EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.message());
  auto h = cal::HostCalibration::from_file(*f);
  EXPECT_TRUE(h.ok()) << (h.ok() ? "" : h.message());
  return *h;
}

/// A level, still board heading north (codes from the calibration above): accel z down at max,
/// x/y at null; gyro at 32768 (+ a small deterministic wobble `k`); mag north-and-down.
inline RawSample level_sample(std::uint32_t k = 0) {
  RawSample r;
  r[Channel::kAccelX] = (45862 + 19569) / 2;
  r[Channel::kAccelY] = (45888 + 19726) / 2;
  r[Channel::kAccelZ] = 45862;
  r[Channel::kGyroX] = static_cast<std::uint16_t>(32768 + (k % 7) - 3);
  r[Channel::kGyroY] = static_cast<std::uint16_t>(32768 + (k % 5) - 2);
  r[Channel::kGyroZ] = static_cast<std::uint16_t>(32768 + (k % 3) - 1);
  r[Channel::kMagX] = 25000;  // x north: below null (the paper's minimum side)
  r[Channel::kMagY] = (46111 + 19844) / 2;
  r[Channel::kMagZ] = 26000;  // z down, field dips down: below null too
  return r;
}

/// One encoded frame.
inline std::string frame_text(const RawSample& s, ahrs::FrameForm form, std::uint16_t counter) {
  char buf[ahrs::kMaxFrameLength];
  const std::size_t n = ahrs::encode_frame(s, form, counter, buf);
  return std::string(buf, n);
}

}  // namespace ahrs::test
