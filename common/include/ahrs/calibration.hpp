// Fixed-point calibration of the nine ADC channels: the paper's equations (1)-(3), the gyro scale
// from the nominal sensitivity, a start-up gyro null estimator, the paper's sign convention and a
// per-board mounting matrix. Freestanding: no heap, no exceptions, no floating point in the
// computation. The same code runs on the board and on the host and gives identical bits.
//
// ---------------------------------------------------------------------------------------------
// The paper (section 2.3), per axis
//   (1) v     = (code - null) * scale
//   (2) null  = (max + min) / 2                 accelerometer and magnetometer
//   (3) scale = 2 * g / (max - min)             accelerometer, g = 9.81 m/s^2 (configurable)
//       scale = 2 * 0.6 gauss / (max - min)     magnetometer, 0.6 gauss the assumed field
//       scale = (5000 mV / 65536) / S * pi/180  gyro, S in mV/(deg/s), in rad/s per code
//       null  = mean of the gyro codes over a still start-up period (GyroNullEstimator)
//
// ---------------------------------------------------------------------------------------------
// Sign convention (paper) and how it maps onto body FRD (x forward, y right, z down)
//
// The paper calibrates each axis by pointing it down and up (accelerometer: axis down gives the
// maximum code) and north and south (magnetometer: axis north gives the MINIMUM code). So the
// paper value v of (1) is +g for "axis down" and -field for "axis north". In body FRD:
//   specific force  f = -v   (at rest an axis pointing down measures f = -g: level gives
//                             f = (0, 0, -9.81) m/s^2)
//   magnetic field  b = -v   (an axis pointing north measures +field; b points north and, in
//                             the northern hemisphere, down)
//   angular rate    w = +v   (the board's gyros are wired so that a positive code change is a
//                             positive right-handed rotation about the FRD axis)
// then the mounting matrix M (a signed permutation, board axes -> body FRD) gives
//   body = M * (sign * v)    per sensor triple, sign = -1, +1, -1 for accel, gyro, mag.
//
// Worked example, accelerometer z, identity mounting. Calibration: z down gave code 40000
// (max), z up gave 24000 (min). null = 32000, scale = 2 * 9.81 / 16000 = 0.00122625 m/s^2
// per code. The board lies level at rest and reads z = 40000:
//   v_z = (40000 - 32000) * 0.00122625 = +9.81  ->  f_z = -9.81 m/s^2  (FRD, as expected)
// Nose pitched up 30 deg, x code 32000 - 8000 * sin(30 deg) = 28000:
//   v_x = -4.905  ->  f_x = +4.905 m/s^2 (= g * sin(pitch), the FRD specific force).
// Magnetometer x, calibration: x north gave 30000 (min), x south gave 36000 (max); null 33000,
// scale 2 * 0.6 / 6000 = 0.0002 gauss/code. Heading north, x reads 30600:
//   v_x = -0.48  ->  b_x = +0.48 gauss (the horizontal field points forward = north).
//
// ---------------------------------------------------------------------------------------------
// Fixed-point formats (all integer; arithmetic right shifts of signed values, defined in C++20)
//
//   null   int32  Q16.15 ADC code units: null_q15 = null_codes * 2^15.
//                 Range 0 .. 65535 (0 .. 2147450880), resolution 2^-15 = 3.05e-5 code.
//                 (2) is exact in this format ((max + min) / 2 is a multiple of 1/2).
//   scale  mantissa m (int32, normalised to [2^30, 2^31)) and shift s (1 .. 62):
//                 scale = m * 2^-s output LSB per null LSB (2^-15 code), i.e.
//                 scale_per_code = m * 2^(15 - s) * 2^-20 [SI units per code].
//                 Relative resolution 2^-31 (4.7e-10), range 2^-47 .. 2^46 output LSB/code.
//   value  int32  Q12.20 SI units (accel m/s^2, gyro rad/s, mag gauss):
//                 value = round(((code << 15) - null_q15) * m / 2^s), round half up,
//                 saturated to [-kValueMax, +kValueMax] (kValueMax = 2^31 - 1, i.e.
//                 +-2047.999999 units; symmetric so that sign flips never overflow).
//                 Resolution 2^-20 = 9.54e-7 (m/s^2, rad/s = 0.197 deg/h, gauss).
//
// Intermediates: (code << 15) - null_q15 fits int32 (|.| < 2^31); the product with m fits int64
// (|.| < 2^62); the rounding addend 2^(s-1) <= 2^61 cannot overflow.
//
// Error bound (proved and tested exhaustively in tests/common/calibration):
//   apply:       |value - exact(code, stored params)| <= 0.5 LSB  (the rounding; nothing else)
//   parameters:  m is the exact ratio rounded to 31 significant bits after at most three
//                truncating 64-bit steps: |m - m_exact| <= 0.5 + 2^-28 (relative <= 2^-30).
//   end to end against double precision from max/min and the inputs as decimals:
//                |value - v_ref| <= 0.5 LSB + |v_ref| * 2^-30 + (gyro) null rounding
//                (<= 2^-16 code * scale) ; outside the saturation range value = +-kValueMax.
// Constants are entered in decimal micro units so that the usual decimal values are exact:
//   g in um/s^2 (9.81 m/s^2 = 9810000), field in micro-gauss (0.6 gauss = 600000), S in
//   nV/(deg/s) (0.67 mV/(deg/s) = 670000).
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>

#include "ahrs/sample.hpp"
#include "ahrs/status.hpp"

namespace ahrs {

/// Fractional bits of CalibratedSample::value (Q12.20).
inline constexpr int kValueFracBits = 20;
/// One output unit (1 m/s^2, 1 rad/s, 1 gauss) in Q12.20 LSB.
inline constexpr std::int32_t kValueOne = std::int32_t{1} << kValueFracBits;
/// Saturation bound of CalibratedSample::value (symmetric).
inline constexpr std::int32_t kValueMax = std::numeric_limits<std::int32_t>::max();
/// Fractional bits of ChannelParams::null_q15 (Q16.15 code units).
inline constexpr int kNullFracBits = 15;
/// Largest null_q15 (code 65535).
inline constexpr std::int32_t kNullMaxQ15 = std::int32_t{65535} << kNullFracBits;
/// Scale mantissa range [kScaleMantMin, kScaleMantMax] and shift range.
inline constexpr std::int32_t kScaleMantMin = std::int32_t{1} << 30;
inline constexpr std::int32_t kScaleMantMax = kValueMax;
inline constexpr int kScaleShiftMin = 1;
inline constexpr int kScaleShiftMax = 62;
/// Largest reference (g, field) the output format can hold, in micro units (2047.999999).
inline constexpr std::uint32_t kReferenceMaxMicro = 2'047'999'999u;

/// Paper defaults, in the decimal micro units of CalibrationInput.
inline constexpr std::uint32_t kDefaultGravityUmps2 = 9'810'000;  ///< 9.81 m/s^2
inline constexpr std::uint32_t kDefaultFieldUgauss = 600'000;     ///< 0.6 gauss
/// The nominal null of a 0..5 V sensor centred on 2.5 V (code 32768), Q16.15.
inline constexpr std::int32_t kNominalNullQ15 = std::int32_t{32768} << kNullFracBits;

/// Sensor triple of a channel: channels 0-2 accel, 3-5 gyro, 6-8 mag (RawSample order).
enum class Sensor : std::uint8_t { kAccel = 0, kGyro = 1, kMag = 2 };
constexpr Sensor sensor_of(std::size_t channel) { return static_cast<Sensor>(channel / 3); }
/// The paper-to-FRD sign of a sensor (see the header comment): -1 accel, +1 gyro, -1 mag.
constexpr int paper_sign(Sensor s) { return s == Sensor::kGyro ? 1 : -1; }

/// Fixed-point parameters of one channel: v = ((code << 15) - null_q15) * scale_mant / 2^shift.
struct ChannelParams {
  std::int32_t null_q15 = kNominalNullQ15;    ///< Q16.15 code units, 0 .. kNullMaxQ15
  std::int32_t scale_mant = kScaleMantMin;    ///< [2^30, 2^31), normalised
  std::uint8_t scale_shift = kScaleShiftMax;  ///< 1 .. 62

  /// ok, or kOutOfRange when a field lies outside the ranges above.
  [[nodiscard]] constexpr Status validate() const;
  /// The scale in SI units per code, for reports and tests (host; never used to calibrate).
  [[nodiscard]] double scale_per_code() const;
  [[nodiscard]] double null_codes() const { return null_q15 / 32768.0; }
  friend constexpr bool operator==(const ChannelParams&, const ChannelParams&) = default;
};

/// Board axes -> body FRD: body_i = sum_j matrix[i][j] * board_j. Entries -1/0/+1, exactly one
/// non-zero per row and per column, determinant +1 (a rotation: 24 of the 48 signed
/// permutations; a reflection would mirror the heading, since a board cannot be mounted
/// mirrored). The same matrix applies to all three sensors.
struct Mounting {
  std::array<std::array<std::int8_t, 3>, 3> matrix{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

  static constexpr Mounting identity() { return Mounting{}; }
  /// ok, or kInvalidArgument when the matrix is not a signed permutation or is a reflection.
  [[nodiscard]] constexpr Status validate() const;
  /// The determinant: +1 for a rotation, -1 for a reflection (of a signed permutation).
  [[nodiscard]] constexpr int determinant() const;
  friend constexpr bool operator==(const Mounting&, const Mounting&) = default;
};

/// A complete calibration of one board: what the flash record holds and what apply() uses.
struct Calibration {
  /// Channels in RawSample order (accel xyz, gyro xyz, mag xyz), board (sensor) axes.
  std::array<ChannelParams, kChannelCount> channel{};
  Mounting mounting{};
  /// false: the gyro nulls are the nominal kNominalNullQ15 placeholders and must be measured at
  /// start-up (GyroNullEstimator, then set_gyro_null()); calibrate() flags such samples.
  bool gyro_null_valid = false;

  /// ok, kOutOfRange (a channel) or kInvalidArgument (mounting).
  [[nodiscard]] Status validate() const;
  friend constexpr bool operator==(const Calibration&, const Calibration&) = default;
};

/// The paper's calibration inputs (what calibration.toml schema v1 holds), in integer units.
struct CalibrationInput {
  std::uint32_t gravity_umps2 = kDefaultGravityUmps2;  ///< g of eq. (3), um/s^2, 1 .. 2048e6-1
  std::uint32_t field_ugauss = kDefaultFieldUgauss;    ///< assumed field, micro-gauss
  std::array<std::uint16_t, 3> accel_max{};            ///< codes, axis pointing down
  std::array<std::uint16_t, 3> accel_min{};            ///< codes, axis pointing up
  std::array<std::uint16_t, 3> mag_max{};              ///< codes, axis pointing south
  std::array<std::uint16_t, 3> mag_min{};              ///< codes, axis pointing north
  /// Nominal gyro sensitivity S in nV/(deg/s) (1 mV/(deg/s) = 1000000), > 0.
  std::array<std::uint32_t, 3> gyro_sensitivity_nv_per_dps{};
  /// Gyro nulls, Q16.15 codes; nullopt = measure at start-up.
  std::optional<std::array<std::int32_t, 3>> gyro_null_q15{};
  Mounting mounting{};
};

/// Accelerometer or magnetometer channel from eq. (2), (3): reference = g (um/s^2) or the field
/// (micro-gauss). kInvalidArgument when max <= min or reference == 0; kOutOfRange when the
/// reference does not fit the output format (> kReferenceMaxMicro).
constexpr Result<ChannelParams> compute_range_channel(std::uint16_t max_code,
                                                      std::uint16_t min_code,
                                                      std::uint32_t reference_micro);

/// Gyro channel: scale from S (nV/(deg/s)), null_q15 as given (Q16.15, 0 .. kNullMaxQ15).
/// kInvalidArgument when S == 0; kOutOfRange when the null is outside 0 .. 65535 codes.
constexpr Result<ChannelParams> compute_gyro_channel(std::uint32_t sensitivity_nv_per_dps,
                                                     std::int32_t null_q15 = kNominalNullQ15);

/// All nine channels from the paper's inputs (errors as the two functions above; the mounting
/// must be a signed permutation).
Result<Calibration> compute_calibration(const CalibrationInput& input);

/// Installs measured gyro nulls (Q16.15) and marks them valid. kOutOfRange when outside 0..65535.
Status set_gyro_null(Calibration& cal, const std::array<std::int32_t, 3>& null_q15);

/// Result of the fixed-point step of one channel before sign and mounting: the paper value v of
/// eq. (1) in Q12.20, and whether it saturated.
struct ChannelValue {
  std::int32_t value = 0;
  bool saturated = false;
};
/// Eq. (1) in fixed point for one channel (params must be valid).
constexpr ChannelValue apply_channel(const ChannelParams& p, std::uint16_t code);

/// A calibrated sample set in body FRD.
struct CalibratedSample {
  /// Q12.20: [0..2] specific force f (m/s^2), [3..5] angular rate w (rad/s),
  /// [6..8] magnetic field b (gauss); each triple x forward, y right, z down.
  std::array<std::int32_t, kChannelCount> value{};
  /// Bit i set: value[i] (body channel) was saturated to +-kValueMax.
  std::uint16_t saturated_mask = 0;
  /// Bit i set: raw channel i (RawSample order) was at a rail (code 0 or 65535): the sensor or
  /// the ADC is out of range, so the value is a bound, not a measurement.
  std::uint16_t railed_mask = 0;
  /// The gyro nulls were the nominal placeholders (Calibration::gyro_null_valid false).
  bool gyro_null_nominal = false;

  [[nodiscard]] constexpr bool clean() const {
    return saturated_mask == 0 && railed_mask == 0 && !gyro_null_nominal;
  }
  friend constexpr bool operator==(const CalibratedSample&, const CalibratedSample&) = default;
};

/// Calibrates one raw sample set: eq. (1) per channel, paper sign convention, mounting.
/// `cal` must be valid (validate()/compute_calibration()/deserialize() guarantee it).
constexpr CalibratedSample calibrate(const Calibration& cal, const RawSample& raw);

// --------------------------------------------------------------------------------------------
// Conversions to floating point (host side; the M4F has an FPU for float).

/// Q12.20 -> double units.
constexpr double to_double(std::int32_t q12_20) {
  return static_cast<double>(q12_20) / static_cast<double>(kValueOne);
}

/// A calibrated sample in double SI units, body FRD.
struct PhysicalSample {
  std::array<double, 3> accel_mps2{};  ///< specific force
  std::array<double, 3> gyro_radps{};
  std::array<double, 3> mag_gauss{};
};

constexpr PhysicalSample to_physical(const CalibratedSample& s) {
  PhysicalSample p;
  for (std::size_t i = 0; i < 3; ++i) {
    p.accel_mps2[i] = to_double(s.value[i]);
    p.gyro_radps[i] = to_double(s.value[3 + i]);
    p.mag_gauss[i] = to_double(s.value[6 + i]);
  }
  return p;
}

// --------------------------------------------------------------------------------------------
// Start-up gyro null (the paper: "null = the codes at start-up"), with a stillness check.

struct GyroNullConfig {
  /// Samples to average (1 .. kMaxSamples). At 100 Hz the default is 2 s.
  std::uint32_t samples = 200;
  /// Largest accepted peak-to-peak spread per gyro axis, codes. The default (with the variance
  /// bound) suits the simulated board's 12.5 mV/(deg/s) gyro: 500 codes = 3 deg/s.
  std::uint16_t max_peak_to_peak_codes = 500;
  /// Largest accepted variance per gyro axis, codes^2 (4000: std 63 codes = 0.39 deg/s there).
  std::uint32_t max_variance_codes2 = 4000;
  /// Largest accepted peak-to-peak spread per accelerometer and magnetometer axis, codes, when
  /// fed whole sample sets (add(RawSample)); 0 = not checked. A rotation at a constant rate
  /// looks like a gyro bias to the gyro alone; it tilts the accelerometer or turns the
  /// magnetometer, which this check sees.
  std::uint16_t max_accel_mag_peak_to_peak_codes = 0;

  static constexpr std::uint32_t kMaxSamples = 32768;
};

/// Accumulates gyro codes over a still period and yields the null in Q16.15.
///
///   GyroNullEstimator est{GyroNullConfig{}};
///   while (est.state() == GyroNullEstimator::State::kCollecting) est.add(next_raw_sample());
///   auto null = est.null_q15();         // ok only in State::kDone
///   if (null) (void)set_gyro_null(cal, *null); else ... report, est.reset() and try again
///
/// Refuses (sticky until reset()) when any gyro code is at a rail (0 or 65535: kSaturated) and,
/// when the sample count is complete, when any axis' peak-to-peak or variance exceeds the
/// configured bound (kNotStill); with max_accel_mag_peak_to_peak_codes set, also when an
/// accelerometer or magnetometer axis spreads more than that (kNotStill). Peak-to-peak is
/// checked on every sample, so a start-up
/// that moves is refused as soon as the spread exceeds the bound.
class GyroNullEstimator {
 public:
  enum class State : std::uint8_t { kCollecting, kDone, kNotStill, kSaturated };

  /// Statistics of the samples so far, per axis (codes).
  struct Stats {
    std::uint32_t count = 0;
    std::array<std::uint16_t, 3> min_code{};
    std::array<std::uint16_t, 3> max_code{};
    /// Variance in codes^2, Q32.8 (variance * 256), valid when count > 0.
    std::array<std::uint64_t, 3> variance_q8{};
  };

  /// `config.samples` is clamped to 1 .. kMaxSamples.
  explicit GyroNullEstimator(const GyroNullConfig& config = GyroNullConfig{});

  /// Adds the gyro channels (3..5) of a sample set; ignored once not kCollecting.
  State add(const RawSample& raw);
  /// Adds gyro codes x, y, z.
  State add_gyro(const std::array<std::uint16_t, 3>& gyro_codes);

  [[nodiscard]] State state() const { return state_; }
  /// The averaged null (Q16.15, round half away from zero) when kDone; otherwise kUnavailable
  /// (still collecting), kFailedPrecondition (not still) or kOutOfRange (saturated code).
  [[nodiscard]] Result<std::array<std::int32_t, 3>> null_q15() const;
  [[nodiscard]] Stats stats() const;
  void reset();

 private:
  void finish();

  GyroNullConfig config_;
  State state_ = State::kCollecting;
  std::uint32_t count_ = 0;
  std::array<std::uint16_t, 3> first_{};
  std::array<std::uint16_t, 3> min_{};
  std::array<std::uint16_t, 3> max_{};
  std::array<std::uint16_t, 6> other_min_{};  ///< accel xyz, mag xyz
  std::array<std::uint16_t, 6> other_max_{};
  std::array<std::int64_t, 3> sum_{};     ///< sum of (code - first)
  std::array<std::uint64_t, 3> sumsq_{};  ///< sum of (code - first)^2
};

constexpr const char* to_string(GyroNullEstimator::State s) {
  switch (s) {
    case GyroNullEstimator::State::kCollecting:
      return "collecting";
    case GyroNullEstimator::State::kDone:
      return "done";
    case GyroNullEstimator::State::kNotStill:
      return "not still";
    case GyroNullEstimator::State::kSaturated:
      return "saturated";
  }
  return "unknown";
}

// ============================================================================================
// Implementation of the constexpr parts (constexpr so that the golden vectors are checked at
// compile time by both the host compiler and arm-none-eabi-g++; see calibration.cpp).

namespace detail {

/// A positive number mant * 2^exp with mant normalised to [2^63, 2^64): a tiny unsigned soft
/// float with truncating operations, used only to compute the scale parameters. Integer-only,
/// so the board and the host compute identical bits.
struct UFloat {
  std::uint64_t mant;
  int exp;
};

constexpr UFloat from_u64(std::uint64_t x) {  // x > 0
  const int n = std::countl_zero(x);
  return UFloat{x << n, -n};
}

/// floor(a / b) to 64 significant bits (truncation error < 2^-62 relative).
constexpr UFloat divide(UFloat a, UFloat b) {
  std::uint64_t r = a.mant;
  std::uint64_t q = 0;
  bool carry = false;  // bit 64 of the running remainder
  for (int i = 0; i < 64; ++i) {
    q <<= 1;
    if (carry || r >= b.mant) {
      r -= b.mant;
      q |= 1;
    }
    carry = (r >> 63) != 0;
    r <<= 1;
  }
  // q = floor(a.mant / b.mant * 2^63), in [2^62, 2^64).
  int exp = a.exp - b.exp - 63;
  if ((q >> 63) == 0) {
    // One more quotient bit from the remainder keeps 64 significant bits.
    q = (q << 1) | ((carry || r >= b.mant) ? 1u : 0u);
    --exp;
  }
  return UFloat{q, exp};
}

/// a * b truncated to 64 significant bits.
constexpr UFloat multiply(UFloat a, UFloat b) {
  const std::uint64_t a_lo = a.mant & 0xFFFFFFFFu, a_hi = a.mant >> 32;
  const std::uint64_t b_lo = b.mant & 0xFFFFFFFFu, b_hi = b.mant >> 32;
  const std::uint64_t ll = a_lo * b_lo, lh = a_lo * b_hi, hl = a_hi * b_lo, hh = a_hi * b_hi;
  const std::uint64_t mid = (ll >> 32) + (lh & 0xFFFFFFFFu) + (hl & 0xFFFFFFFFu);
  std::uint64_t hi = hh + (lh >> 32) + (hl >> 32) + (mid >> 32);
  const std::uint64_t lo = (mid << 32) | (ll & 0xFFFFFFFFu);
  int exp = a.exp + b.exp + 64;
  if ((hi >> 63) == 0) {
    hi = (hi << 1) | (lo >> 63);
    --exp;
  }
  return UFloat{hi, exp};
}

/// pi / 180 = 0x8EFA351294E9C8AE * 2^-69 (rounded to nearest; error 0.058 ulp).
inline constexpr UFloat kPiOver180{0x8EFA351294E9C8AEull, -69};

/// Rounds a scale (output LSB per null LSB) to the 31-bit mantissa and shift of ChannelParams
/// (round half up at bit 33 of the 64-bit mantissa).
constexpr Result<ChannelParams> to_scale(UFloat scale, std::int32_t null_q15) {
  std::uint64_t m = (scale.mant >> 33) + ((scale.mant >> 32) & 1u);
  int exp = scale.exp + 33;
  if (m == (std::uint64_t{1} << 31)) {
    m >>= 1;
    ++exp;
  }
  const int shift = -exp;
  if (shift < kScaleShiftMin || shift > kScaleShiftMax) return StatusCode::kOutOfRange;
  ChannelParams p;
  p.null_q15 = null_q15;
  p.scale_mant = static_cast<std::int32_t>(m);
  p.scale_shift = static_cast<std::uint8_t>(shift);
  return p;
}

constexpr bool null_in_range(std::int32_t null_q15) {
  return null_q15 >= 0 && null_q15 <= kNullMaxQ15;
}

}  // namespace detail

constexpr Status ChannelParams::validate() const {
  if (!detail::null_in_range(null_q15)) return StatusCode::kOutOfRange;
  if (scale_mant < kScaleMantMin) return StatusCode::kOutOfRange;  // also rejects <= 0
  if (scale_shift < kScaleShiftMin || scale_shift > kScaleShiftMax) {
    return StatusCode::kOutOfRange;
  }
  return Status::Ok();
}

constexpr Status Mounting::validate() const {
  std::array<int, 3> column_count{};
  for (const auto& row : matrix) {
    int row_count = 0;
    for (std::size_t j = 0; j < 3; ++j) {
      // int8_t entries -1/0/+1 are numbers, not characters.
      const int e = row[j];  // NOLINT(bugprone-signed-char-misuse)
      if (e < -1 || e > 1) return StatusCode::kInvalidArgument;
      if (e != 0) {
        ++row_count;
        ++column_count[j];
      }
    }
    if (row_count != 1) return StatusCode::kInvalidArgument;
  }
  for (int c : column_count) {
    if (c != 1) return StatusCode::kInvalidArgument;
  }
  if (determinant() != 1) return StatusCode::kInvalidArgument;
  return Status::Ok();
}

constexpr int Mounting::determinant() const {
  // int8_t entries are numbers, not characters.
  const auto e = [this](std::size_t i, std::size_t j) { return int{matrix[i][j]}; };
  return e(0, 0) * (e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1)) -
         e(0, 1) * (e(1, 0) * e(2, 2) - e(1, 2) * e(2, 0)) +
         e(0, 2) * (e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0));
}

constexpr Result<ChannelParams> compute_range_channel(std::uint16_t max_code,
                                                      std::uint16_t min_code,
                                                      std::uint32_t reference_micro) {
  if (max_code <= min_code || reference_micro == 0) return StatusCode::kInvalidArgument;
  if (reference_micro > kReferenceMaxMicro) return StatusCode::kOutOfRange;
  // (2): null = (max + min) / 2, exact in Q16.15.
  const std::int32_t null_q15 =
      (static_cast<std::int32_t>(max_code) + static_cast<std::int32_t>(min_code))
      << (kNullFracBits - 1);
  // (3): scale = 2 * ref / (max - min) per code = 2 * ref_micro / (1e6 * span) * 2^(20 - 15)
  // output LSB per null LSB.
  const auto span = static_cast<std::uint64_t>(max_code - min_code);
  detail::UFloat s = detail::divide(detail::from_u64(2ull * reference_micro),
                                    detail::from_u64(1'000'000ull * span));
  s.exp += kValueFracBits - kNullFracBits;
  return detail::to_scale(s, null_q15);
}

constexpr Result<ChannelParams> compute_gyro_channel(std::uint32_t sensitivity_nv_per_dps,
                                                     std::int32_t null_q15) {
  if (sensitivity_nv_per_dps == 0) return StatusCode::kInvalidArgument;
  if (!detail::null_in_range(null_q15)) return StatusCode::kOutOfRange;
  // scale = 5000 mV / 65536 / S * pi/180 rad/s per code, S = S_nv * 1e-6 mV/(deg/s)
  //       = (5e9 / S_nv) * (pi/180) * 2^-16 * 2^(20 - 15) output LSB per null LSB.
  detail::UFloat s = detail::multiply(
      detail::divide(detail::from_u64(5'000'000'000ull), detail::from_u64(sensitivity_nv_per_dps)),
      detail::kPiOver180);
  s.exp += kValueFracBits - kNullFracBits - 16;
  return detail::to_scale(s, null_q15);
}

constexpr ChannelValue apply_channel(const ChannelParams& p, std::uint16_t code) {
  // |d| <= 65535 * 2^15 < 2^31; |d * m| < 2^62; + 2^(s-1) <= 2^61: no overflow anywhere.
  const std::int32_t d = (static_cast<std::int32_t>(code) << kNullFracBits) - p.null_q15;
  const std::int64_t prod = static_cast<std::int64_t>(d) * p.scale_mant;
  const int s = p.scale_shift;
  const std::int64_t rounded = (prod + (std::int64_t{1} << (s - 1))) >> s;
  ChannelValue out;
  if (rounded > kValueMax) {
    out.value = kValueMax;
    out.saturated = true;
  } else if (rounded < -kValueMax) {
    out.value = -kValueMax;
    out.saturated = true;
  } else {
    out.value = static_cast<std::int32_t>(rounded);
  }
  return out;
}

constexpr CalibratedSample calibrate(const Calibration& cal, const RawSample& raw) {
  CalibratedSample out;
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    if (raw.codes[ch] == 0 || raw.codes[ch] == 0xFFFF) {
      out.railed_mask = static_cast<std::uint16_t>(out.railed_mask | (1u << ch));
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    std::array<ChannelValue, 3> v{};
    for (std::size_t j = 0; j < 3; ++j) {
      v[j] = apply_channel(cal.channel[3 * k + j], raw.codes[3 * k + j]);
    }
    const int sign = paper_sign(static_cast<Sensor>(k));
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t j = 0; j < 3; ++j) {
        // int8_t entries -1/0/+1 are numbers, not characters.
        // NOLINTNEXTLINE(bugprone-signed-char-misuse)
        const int e = cal.mounting.matrix[i][j];
        if (e == 0) continue;
        // The saturation bound is symmetric, so the negation is exact.
        out.value[3 * k + i] = (e * sign > 0) ? v[j].value : -v[j].value;
        if (v[j].saturated) {
          out.saturated_mask = static_cast<std::uint16_t>(out.saturated_mask | (1u << (3 * k + i)));
        }
      }
    }
  }
  out.gyro_null_nominal = !cal.gyro_null_valid;
  return out;
}

}  // namespace ahrs
