// Fixed-point calibration (see calibration.hpp for the formats and the error bound).
#include "ahrs/calibration.hpp"

#include "ahrs/checksum.hpp"

namespace ahrs {
namespace {

// Compile-time proof of the bits, evaluated by each compiler that builds common/ (the host's g++
// and arm-none-eabi-g++ for the STM32F405) with its own integer model. The expected values come
// from exact rational arithmetic in tests/common/calibration/golden_params.py, independent of
// this code; the tests there also check all 65536 codes against them at run time.
constexpr bool params_are(Result<ChannelParams> p, std::int32_t mant, int shift) {
  return p.ok() && p->scale_mant == mant && p->scale_shift == shift;
}
static_assert(params_are(compute_range_channel(40000, 24000, 9'810'000), 1348276134, 35));
static_assert(params_are(compute_range_channel(32768, 32767, 9'810'000), 1316675912, 21));
static_assert(params_are(compute_range_channel(65535, 0, 2'047'999'999), 1073758208, 29));
static_assert(params_are(compute_range_channel(12345, 2345, 123'456'789), 1696777188, 31));
static_assert(params_are(compute_range_channel(36000, 30000, 600'000), 1759218604, 38));
static_assert(params_are(compute_gyro_channel(670'000), 1092603203, 34));
static_assert(params_are(compute_gyro_channel(1), 1396263402, 15));
static_assert(params_are(compute_gyro_channel(4'294'967'295u), 1396263402, 47));
static_assert(params_are(compute_gyro_channel(666'667), 1098065670, 34));

// CRC-32 of the int32 little-endian outputs for the codes 0, 257, ..., 65535.
constexpr std::uint32_t sparse_digest(const ChannelParams& p) {
  std::uint32_t crc = 0;
  for (std::uint32_t code = 0; code <= 0xFFFF; code += 257) {
    const auto v =
        static_cast<std::uint32_t>(apply_channel(p, static_cast<std::uint16_t>(code)).value);
    const std::uint8_t le[4] = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                                static_cast<std::uint8_t>(v >> 16),
                                static_cast<std::uint8_t>(v >> 24)};
    crc = crc32(std::span<const std::uint8_t>(le, 4), crc);
  }
  return crc;
}
static_assert(sparse_digest(*compute_range_channel(40000, 24000, 9'810'000)) == 0x74D7CF35u);
static_assert(sparse_digest(*compute_range_channel(32768, 32767, 9'810'000)) == 0x60EF2958u);
static_assert(sparse_digest(*compute_gyro_channel(670'000)) == 0x8E03CEC8u);
static_assert(compute_range_channel(300, 300, 9'810'000).status().code() ==
              StatusCode::kInvalidArgument);
static_assert(!Mounting{{{{1, 0, 0}, {1, 0, 0}, {0, 0, 1}}}}.validate().ok());
static_assert(!Mounting{{{{1, 0, 0}, {0, 1, 0}, {0, 0, -1}}}}.validate().ok());  // reflection
static_assert(Mounting{{{{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}}}.validate().ok());

}  // namespace
double ChannelParams::scale_per_code() const {
  // m * 2^(kNullFracBits - shift - kValueFracBits)
  double v = static_cast<double>(scale_mant);
  int e = kNullFracBits - static_cast<int>(scale_shift) - kValueFracBits;
  for (; e < 0; ++e) v *= 0.5;
  for (; e > 0; --e) v *= 2.0;
  return v;
}

Status Calibration::validate() const {
  for (const auto& c : channel) {
    if (Status s = c.validate(); !s.ok()) return s;
  }
  return mounting.validate();
}

Result<Calibration> compute_calibration(const CalibrationInput& in) {
  Calibration cal;
  if (Status s = in.mounting.validate(); !s.ok()) return s;
  cal.mounting = in.mounting;
  for (std::size_t i = 0; i < 3; ++i) {
    auto a = compute_range_channel(in.accel_max[i], in.accel_min[i], in.gravity_umps2);
    if (!a) return a.status();
    cal.channel[i] = *a;
    auto m = compute_range_channel(in.mag_max[i], in.mag_min[i], in.field_ugauss);
    if (!m) return m.status();
    cal.channel[6 + i] = *m;
    const std::int32_t null_q15 = in.gyro_null_q15 ? (*in.gyro_null_q15)[i] : kNominalNullQ15;
    auto g = compute_gyro_channel(in.gyro_sensitivity_nv_per_dps[i], null_q15);
    if (!g) return g.status();
    cal.channel[3 + i] = *g;
  }
  cal.gyro_null_valid = in.gyro_null_q15.has_value();
  return cal;
}

Status set_gyro_null(Calibration& cal, const std::array<std::int32_t, 3>& null_q15) {
  for (std::int32_t n : null_q15) {
    if (!detail::null_in_range(n)) return StatusCode::kOutOfRange;
  }
  for (std::size_t i = 0; i < 3; ++i) cal.channel[3 + i].null_q15 = null_q15[i];
  cal.gyro_null_valid = true;
  return Status::Ok();
}

// ----------------------------------------------------------------------------------------------

GyroNullEstimator::GyroNullEstimator(const GyroNullConfig& config) : config_(config) {
  if (config_.samples < 1) config_.samples = 1;
  if (config_.samples > GyroNullConfig::kMaxSamples) config_.samples = GyroNullConfig::kMaxSamples;
}

void GyroNullEstimator::reset() {
  state_ = State::kCollecting;
  count_ = 0;
  first_ = {};
  min_ = {};
  max_ = {};
  other_min_ = {};
  other_max_ = {};
  sum_ = {};
  sumsq_ = {};
}

GyroNullEstimator::State GyroNullEstimator::add(const RawSample& raw) {
  if (state_ != State::kCollecting) return state_;
  if (config_.max_accel_mag_peak_to_peak_codes > 0) {
    constexpr std::array<std::size_t, 6> kOther = {0, 1, 2, 6, 7, 8};
    for (std::size_t i = 0; i < kOther.size(); ++i) {
      const std::uint16_t c = raw.codes[kOther[i]];
      if (count_ == 0 || c < other_min_[i]) other_min_[i] = c;
      if (count_ == 0 || c > other_max_[i]) other_max_[i] = c;
      if (other_max_[i] - other_min_[i] > config_.max_accel_mag_peak_to_peak_codes) {
        state_ = State::kNotStill;
        return state_;
      }
    }
  }
  return add_gyro(std::array<std::uint16_t, 3>{raw[Channel::kGyroX], raw[Channel::kGyroY],
                                               raw[Channel::kGyroZ]});
}

GyroNullEstimator::State GyroNullEstimator::add_gyro(const std::array<std::uint16_t, 3>& codes) {
  if (state_ != State::kCollecting) return state_;
  for (std::uint16_t c : codes) {
    if (c == 0 || c == 0xFFFF) {
      state_ = State::kSaturated;
      return state_;
    }
  }
  if (count_ == 0) {
    first_ = codes;
    min_ = codes;
    max_ = codes;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (codes[i] < min_[i]) min_[i] = codes[i];
    if (codes[i] > max_[i]) max_[i] = codes[i];
    if (max_[i] - min_[i] > config_.max_peak_to_peak_codes) {
      state_ = State::kNotStill;
      return state_;
    }
    const std::int64_t e = static_cast<std::int64_t>(codes[i]) - first_[i];
    sum_[i] += e;
    sumsq_[i] += static_cast<std::uint64_t>(e * e);
  }
  ++count_;
  if (count_ >= config_.samples) finish();
  return state_;
}

namespace {
// N * sum(e^2) - (sum e)^2 = N^2 * variance. With N <= 2^15 and |e| < 2^16 every term < 2^62.
std::uint64_t variance_times_n2(std::uint32_t n, std::int64_t sum, std::uint64_t sumsq) {
  const std::uint64_t abs_sum = static_cast<std::uint64_t>(sum < 0 ? -sum : sum);
  return static_cast<std::uint64_t>(n) * sumsq - abs_sum * abs_sum;
}
}  // namespace

void GyroNullEstimator::finish() {
  const std::uint64_t n2 = static_cast<std::uint64_t>(count_) * count_;
  for (std::size_t i = 0; i < 3; ++i) {
    if (variance_times_n2(count_, sum_[i], sumsq_[i]) >
        static_cast<std::uint64_t>(config_.max_variance_codes2) * n2) {
      state_ = State::kNotStill;
      return;
    }
  }
  state_ = State::kDone;
}

Result<std::array<std::int32_t, 3>> GyroNullEstimator::null_q15() const {
  switch (state_) {
    case State::kCollecting:
      return StatusCode::kUnavailable;
    case State::kNotStill:
      return StatusCode::kFailedPrecondition;
    case State::kSaturated:
      return StatusCode::kOutOfRange;
    case State::kDone:
      break;
  }
  std::array<std::int32_t, 3> out{};
  const std::int64_t n = count_;
  for (std::size_t i = 0; i < 3; ++i) {
    // mean(e) in Q15, rounded half away from zero; |sum * 2^15| < 2^46.
    const std::int64_t num = sum_[i] * (std::int64_t{1} << kNullFracBits);
    const std::int64_t mag = ((num < 0 ? -num : num) + n / 2) / n;
    const std::int64_t mean_q15 = num < 0 ? -mag : mag;
    std::int64_t v = (static_cast<std::int64_t>(first_[i]) << kNullFracBits) + mean_q15;
    if (v < 0) v = 0;
    if (v > kNullMaxQ15) v = kNullMaxQ15;
    out[i] = static_cast<std::int32_t>(v);
  }
  return out;
}

GyroNullEstimator::Stats GyroNullEstimator::stats() const {
  Stats s;
  s.count = count_;
  s.min_code = min_;
  s.max_code = max_;
  if (count_ > 0) {
    const std::uint64_t n2 = static_cast<std::uint64_t>(count_) * count_;
    for (std::size_t i = 0; i < 3; ++i) {
      const std::uint64_t v = variance_times_n2(count_, sum_[i], sumsq_[i]);
      s.variance_q8[i] = (v / n2) * 256u + ((v % n2) * 256u) / n2;
    }
  }
  return s;
}

}  // namespace ahrs
