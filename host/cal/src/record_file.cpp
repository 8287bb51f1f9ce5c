// Calibration record -> calibration file (record_file.hpp).
#include "ahrs/cal/record_file.hpp"

#include <cmath>
#include <numbers>
#include <optional>
#include <string>

namespace ahrs::cal {
namespace {

struct Range {
  std::uint16_t max = 0;
  std::uint16_t min = 0;
};

/// The max/min codes that give `p` with `ref_micro`, searched near the span the scale implies.
std::optional<Range> range_for(const ChannelParams& p, std::uint32_t ref_micro) {
  if (p.null_q15 % (1 << (kNullFracBits - 1)) != 0) return std::nullopt;
  const std::int64_t sum = p.null_q15 >> (kNullFracBits - 1);  // max + min
  const double span = 2.0 * ref_micro * 1e-6 / p.scale_per_code();
  if (!(span >= 1 && span <= 65535)) return std::nullopt;
  const auto guess = static_cast<std::int64_t>(std::llround(span));
  for (std::int64_t s = guess - 2; s <= guess + 2; ++s) {
    if (s < 1 || (s + sum) % 2 != 0) continue;
    const std::int64_t max = (sum + s) / 2;
    const std::int64_t min = (sum - s) / 2;
    if (min < 0 || max > 65535) continue;
    const auto r = compute_range_channel(static_cast<std::uint16_t>(max),
                                         static_cast<std::uint16_t>(min), ref_micro);
    if (r.ok() && *r == p)
      return Range{static_cast<std::uint16_t>(max), static_cast<std::uint16_t>(min)};
  }
  return std::nullopt;
}

/// The reference (g or field, micro units) shared by channels [first, first+3) and their ranges:
/// the default when it fits, else the one nearest to it that fits every channel.
std::optional<std::uint32_t> reference_for(const Calibration& c, std::size_t first,
                                           std::uint32_t default_micro, std::array<Range, 3>& out) {
  const auto fits = [&](std::uint32_t ref) {
    for (std::size_t i = 0; i < 3; ++i) {
      const auto r = range_for(c.channel[first + i], ref);
      if (!r) return false;
      out[i] = *r;
    }
    return true;
  };
  if (fits(default_micro)) return default_micro;
  // ref / span is what the scale holds: every span of the first channel gives a candidate.
  std::optional<std::uint32_t> best;
  const double per_span = c.channel[first].scale_per_code() / 2.0 * 1e6;
  for (std::uint32_t span = 1; span <= 65535; ++span) {
    const double ref = per_span * span;
    if (ref < 1 || ref > kReferenceMaxMicro) continue;
    const auto cand = static_cast<std::uint32_t>(std::llround(ref));
    if (best && std::abs(static_cast<double>(cand) - default_micro) >=
                    std::abs(static_cast<double>(*best) - default_micro)) {
      continue;
    }
    if (range_for(c.channel[first], cand) && fits(cand)) best = cand;
  }
  if (best) (void)fits(*best);
  return best;
}

std::optional<std::uint32_t> sensitivity_for(const ChannelParams& p) {
  const double s_mv = (5000.0 / 65536.0) * (std::numbers::pi / 180.0) / p.scale_per_code();
  const auto guess = static_cast<std::int64_t>(std::llround(s_mv * 1e6));
  for (std::int64_t s = guess - 3; s <= guess + 3; ++s) {
    if (s < 1 || s > 0xFFFFFFFFLL) continue;
    const auto r = compute_gyro_channel(static_cast<std::uint32_t>(s), p.null_q15);
    if (r.ok() && *r == p) return static_cast<std::uint32_t>(s);
  }
  return std::nullopt;
}

}  // namespace

host::Expected<CalibrationFile> file_from_record(const Calibration& fixed) {
  CalibrationFile f;
  std::array<Range, 3> acc{};
  std::array<Range, 3> mag{};
  const auto g = reference_for(fixed, 0, kDefaultGravityUmps2, acc);
  if (!g) return host::Error{"record: accel: no max/min codes and g give its nulls and scales"};
  const auto field = reference_for(fixed, 6, kDefaultFieldUgauss, mag);
  if (!field)
    return host::Error{"record: mag: no max/min codes and field give its nulls and scales"};
  f.g_mps2 = *g / 1e6;
  f.mag_field_gauss = *field / 1e6;
  for (std::size_t i = 0; i < 3; ++i) {
    f.accel_max[i] = acc[i].max;
    f.accel_min[i] = acc[i].min;
    f.mag_max[i] = mag[i].max;
    f.mag_min[i] = mag[i].min;
    const auto s = sensitivity_for(fixed.channel[3 + i]);
    if (!s) {
      return host::Error{"record: gyro " + std::to_string(i) + ": no sensitivity gives its scale"};
    }
    f.gyro_sensitivity_mv_per_dps[i] = *s / 1e6;
    for (std::size_t j = 0; j < 3; ++j) f.mounting[i][j] = fixed.mounting.matrix[i][j];
  }
  if (fixed.gyro_null_valid) {
    Vector3 n{};
    for (std::size_t i = 0; i < 3; ++i) n[i] = fixed.channel[3 + i].null_q15 / 32768.0;
    f.gyro_null_codes = n;
  }
  // The proof: the file computes back to the record, bit for bit.
  auto back = HostCalibration::from_file(f, "record");
  if (!back) return back.error();
  if (!(back->fixed() == fixed)) {
    return host::Error{"record: the calibration file found does not compute back to the record"};
  }
  return f;
}

}  // namespace ahrs::cal
