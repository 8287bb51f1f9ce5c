// Fixed-point calibration against a long-double reference, over all 65536 codes of every channel,
// for ordinary and extreme calibrations and all 48 mounting matrices.
#include "ahrs/calibration.hpp"

#include "ahrs/checksum.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace ahrs {
namespace {

using ld = long double;
constexpr ld kPi = 3.14159265358979323846264338327950288L;
constexpr ld kLsb = 1048576.0L;  // 2^20

// Reference scale in SI units per code.
ld ref_range_scale(std::uint16_t max, std::uint16_t min, std::uint32_t ref_micro) {
  return 2.0L * (static_cast<ld>(ref_micro) * 1e-6L) / static_cast<ld>(max - min);
}
ld ref_gyro_scale(std::uint32_t s_nv) {
  return (5000.0L / 65536.0L) / (static_cast<ld>(s_nv) * 1e-6L) * kPi / 180.0L;
}

// The scale mantissa the format would hold exactly: scale [SI/code] * 2^20 / 2^15 * 2^shift.
ld exact_mant(ld scale_si_per_code, int shift) {
  return std::ldexp(scale_si_per_code, kValueFracBits - kNullFracBits + shift);
}

// The exact value of eq. (1) with the stored parameters, in Q12.20 LSB (exact in long double:
// |d * m| < 2^62 < 2^64).
ld exact_value_lsb(const ChannelParams& p, std::uint16_t code) {
  const std::int64_t d = (std::int64_t{code} << kNullFracBits) - p.null_q15;
  return std::ldexp(static_cast<ld>(d) * static_cast<ld>(p.scale_mant), -p.scale_shift);
}

struct ErrorStats {
  ld max_apply_err = 0;  // vs the exact value of the stored parameters, LSB
  ld max_ref_err = 0;    // vs the double reference from the inputs, LSB
  ld max_ref_rel = 0;    // (ref error - 0.5 LSB) / |ref|
  std::size_t saturated = 0;
  std::size_t checked = 0;
};

// Checks all 65536 codes of one channel. ref_null_codes/ref_scale: the double-precision paper
// model. Returns the error statistics; fails the test on any violation of the stated bound.
void check_all_codes(const ChannelParams& p, ld ref_null_codes, ld ref_scale, const char* what,
                     ErrorStats& st) {
  st = ErrorStats{};
  for (std::uint32_t code = 0; code <= 0xFFFF; ++code) {
    const auto c = static_cast<std::uint16_t>(code);
    const ChannelValue v = apply_channel(p, c);
    const ld exact = exact_value_lsb(p, c);
    const ld ref = (static_cast<ld>(code) - ref_null_codes) * ref_scale * kLsb;
    // Rounding half up of the exact value, or saturation exactly where documented.
    if (exact >= static_cast<ld>(kValueMax) + 0.5L || exact < -static_cast<ld>(kValueMax) - 0.5L) {
      ASSERT_TRUE(v.saturated) << what << " code " << code;
      ASSERT_EQ(v.value, exact > 0 ? kValueMax : -kValueMax) << what << " code " << code;
      ++st.saturated;
      continue;
    }
    ASSERT_FALSE(v.saturated) << what << " code " << code;
    const ld apply_err = std::fabs(static_cast<ld>(v.value) - exact);
    ASSERT_LE(apply_err, 0.5L) << what << " code " << code;
    ASSERT_EQ(static_cast<ld>(v.value), std::floor(exact + 0.5L)) << what << " code " << code;
    const ld ref_err = std::fabs(static_cast<ld>(v.value) - ref);
    // The stated end-to-end bound: 0.5 LSB + |ref| * 2^-30 (+ a long-double rounding margin).
    ASSERT_LE(ref_err, 0.5L + std::fabs(ref) * std::ldexp(1.0L, -30) + 1e-6L)
        << what << " code " << code << " value " << v.value << " ref " << ref;
    st.max_apply_err = std::max(st.max_apply_err, apply_err);
    st.max_ref_err = std::max(st.max_ref_err, ref_err);
    if (ref != 0) st.max_ref_rel = std::max(st.max_ref_rel, (ref_err - 0.5L) / std::fabs(ref));
    ++st.checked;
  }
}

struct RangeCase {
  const char* name;
  std::uint16_t max, min;
  std::uint32_t ref_micro;
};

const std::vector<RangeCase>& range_cases() {
  static const std::vector<RangeCase> cases = {
      {"accel typical", 40000, 24000, kDefaultGravityUmps2},
      {"accel paper-like", 0x9298, 0x6C00, kDefaultGravityUmps2},
      {"mag typical", 36000, 30000, kDefaultFieldUgauss},
      {"tiny span 1 code", 32768, 32767, kDefaultGravityUmps2},
      {"tiny span 2 codes mag", 100, 98, kDefaultFieldUgauss},
      {"huge span 0..65535", 65535, 0, kDefaultGravityUmps2},
      {"null at upper rail", 65535, 65533, kDefaultGravityUmps2},
      {"null at lower rail", 2, 0, kDefaultGravityUmps2},
      {"span 1 at upper rail", 65535, 65534, kDefaultFieldUgauss},
      {"largest reference", 65535, 0, kReferenceMaxMicro},
      {"largest reference, span 1", 1, 0, kReferenceMaxMicro},
      {"smallest reference, huge span", 65535, 0, 1},
      {"smallest reference, span 1", 40000, 39999, 1},
      {"odd span", 50001, 14000, 9'806'650},
  };
  return cases;
}

TEST(CalibrationParams, RangeChannelMatchesReference) {
  for (const auto& c : range_cases()) {
    auto p = compute_range_channel(c.max, c.min, c.ref_micro);
    ASSERT_TRUE(p.ok()) << c.name << ": " << p.status().str();
    EXPECT_TRUE(p->validate().ok()) << c.name;
    // (2) exact.
    EXPECT_EQ(p->null_q15, (std::int32_t{c.max} + c.min) * 16384) << c.name;
    // (3): mantissa within 0.5 (+ truncation) of the exact ratio.
    const ld m_exact = exact_mant(ref_range_scale(c.max, c.min, c.ref_micro), p->scale_shift);
    EXPECT_GE(m_exact, 0x40000000L - 0.5L) << c.name;
    EXPECT_LT(m_exact, 0x80000000L + 0.5L) << c.name;
    EXPECT_LE(std::fabs(static_cast<ld>(p->scale_mant) - m_exact), 0.5L + std::ldexp(1.0L, -28))
        << c.name;
  }
}

TEST(CalibrationParams, RandomRangeChannelsMatchReference) {
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::uint32_t> code(0, 65535);
  std::uniform_int_distribution<std::uint32_t> ref(1, kReferenceMaxMicro);
  ld worst = 0;
  for (int i = 0; i < 200000; ++i) {
    auto a = static_cast<std::uint16_t>(code(rng)), b = static_cast<std::uint16_t>(code(rng));
    if (a == b) continue;
    const std::uint16_t mx = std::max(a, b), mn = std::min(a, b);
    const std::uint32_t r = (i % 2) ? ref(rng) : kDefaultGravityUmps2;
    auto p = compute_range_channel(mx, mn, r);
    ASSERT_TRUE(p.ok());
    const ld m_exact = exact_mant(ref_range_scale(mx, mn, r), p->scale_shift);
    const ld err = std::fabs(static_cast<ld>(p->scale_mant) - m_exact);
    ASSERT_LE(err, 0.5L + std::ldexp(1.0L, -28)) << mx << " " << mn << " " << r;
    worst = std::max(worst, err);
  }
  std::printf("range channel: worst |m - m_exact| = %.9Lf\n", worst);
}

TEST(CalibrationParams, GyroChannelMatchesReference) {
  std::vector<std::uint32_t> sens = {
      1, 2, 3, 670'000, 2'000'000, 12'500'000, 666'667, 1'000'000'000, 0xFFFFFFFFu, 0x80000000u};
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> any(1, 0xFFFFFFFFu);
  for (int i = 0; i < 100000; ++i) sens.push_back(any(rng));
  ld worst = 0;
  for (std::uint32_t s : sens) {
    auto p = compute_gyro_channel(s, kNominalNullQ15);
    ASSERT_TRUE(p.ok()) << s;
    EXPECT_TRUE(p->validate().ok());
    EXPECT_EQ(p->null_q15, kNominalNullQ15);
    const ld m_exact = exact_mant(ref_gyro_scale(s), p->scale_shift);
    const ld err = std::fabs(static_cast<ld>(p->scale_mant) - m_exact);
    ASSERT_LE(err, 0.5L + std::ldexp(1.0L, -28)) << s;
    worst = std::max(worst, err);
  }
  std::printf("gyro channel: worst |m - m_exact| = %.9Lf\n", worst);
}

TEST(CalibrationParams, ScalePerCodeHelper) {
  auto p = compute_range_channel(40000, 24000, kDefaultGravityUmps2);
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(p->scale_per_code(), 2 * 9.81 / 16000, 1e-12);
  EXPECT_DOUBLE_EQ(p->null_codes(), 32000.0);
}

TEST(CalibrationParams, RejectsBadInputs) {
  EXPECT_EQ(compute_range_channel(100, 200, kDefaultGravityUmps2).status().code(),
            StatusCode::kInvalidArgument);  // max < min
  EXPECT_EQ(compute_range_channel(65535, 0, kDefaultGravityUmps2).status().code(), StatusCode::kOk);
  EXPECT_EQ(compute_range_channel(0, 65535, kDefaultGravityUmps2).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(compute_range_channel(300, 300, kDefaultGravityUmps2).status().code(),
            StatusCode::kInvalidArgument);  // max == min: division by zero
  EXPECT_EQ(compute_range_channel(400, 300, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(compute_range_channel(400, 300, kReferenceMaxMicro + 1).status().code(),
            StatusCode::kOutOfRange);  // g would not fit Q12.20
  EXPECT_EQ(compute_gyro_channel(0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(compute_gyro_channel(670000, -1).status().code(), StatusCode::kOutOfRange);
  EXPECT_EQ(compute_gyro_channel(670000, kNullMaxQ15 + 1).status().code(), StatusCode::kOutOfRange);
  EXPECT_TRUE(compute_gyro_channel(670000, kNullMaxQ15).ok());
  EXPECT_TRUE(compute_gyro_channel(670000, 0).ok());
}

TEST(CalibrationParams, ValidateRejectsMalformedParams) {
  ChannelParams p = *compute_range_channel(40000, 24000, kDefaultGravityUmps2);
  EXPECT_TRUE(p.validate().ok());
  ChannelParams bad = p;
  bad.scale_mant = kScaleMantMin - 1;  // not normalised
  EXPECT_EQ(bad.validate().code(), StatusCode::kOutOfRange);
  bad.scale_mant = -5;
  EXPECT_EQ(bad.validate().code(), StatusCode::kOutOfRange);
  bad = p;
  bad.scale_shift = 0;
  EXPECT_EQ(bad.validate().code(), StatusCode::kOutOfRange);
  bad.scale_shift = 63;
  EXPECT_EQ(bad.validate().code(), StatusCode::kOutOfRange);
  bad = p;
  bad.null_q15 = -1;
  EXPECT_EQ(bad.validate().code(), StatusCode::kOutOfRange);
  bad.null_q15 = kNullMaxQ15 + 1;
  EXPECT_EQ(bad.validate().code(), StatusCode::kOutOfRange);
}

// --------------------------------------------------------------------------------------------

TEST(CalibrationApply, AllCodesRangeChannelsWithinBound) {
  ErrorStats worst;
  for (const auto& c : range_cases()) {
    auto p = compute_range_channel(c.max, c.min, c.ref_micro);
    ASSERT_TRUE(p.ok()) << c.name;
    ErrorStats st;
    check_all_codes(*p, (static_cast<ld>(c.max) + c.min) / 2,
                    ref_range_scale(c.max, c.min, c.ref_micro), c.name, st);
    if (HasFatalFailure()) return;
    std::printf("%-32s apply err %.6Lf LSB, vs reference %.6Lf LSB, rel %.3Le, saturated %zu\n",
                c.name, st.max_apply_err, st.max_ref_err, st.max_ref_rel, st.saturated);
    worst.max_apply_err = std::max(worst.max_apply_err, st.max_apply_err);
    worst.max_ref_rel = std::max(worst.max_ref_rel, st.max_ref_rel);
    EXPECT_EQ(st.checked + st.saturated, 65536u);
  }
  // Ordinary calibrations never saturate; extreme ones do, and only outside the range.
  EXPECT_LE(worst.max_apply_err, 0.5L);
  EXPECT_LE(worst.max_ref_rel, std::ldexp(1.0L, -30));
}

TEST(CalibrationApply, OrdinaryCalibrationsDoNotSaturate) {
  for (const auto& c : range_cases()) {
    if (c.ref_micro > 100'000'000u || c.max - c.min < 1000) continue;
    auto p = compute_range_channel(c.max, c.min, c.ref_micro);
    ASSERT_TRUE(p.ok());
    for (std::uint32_t code = 0; code <= 0xFFFF; ++code) {
      ASSERT_FALSE(apply_channel(*p, static_cast<std::uint16_t>(code)).saturated) << c.name;
    }
  }
}

TEST(CalibrationApply, AllCodesGyroChannelsWithinBound) {
  struct G {
    std::uint32_t s_nv;
    std::int32_t null_q15;
  };
  const G cases[] = {
      {670'000, kNominalNullQ15},           // Murata ENC-03 class, 0.67 mV/(deg/s)
      {12'500'000, (32768 << 15) + 12345},  // ADXRS150 class, fractional null
      {2'000'000, 0},                       // null at the lower rail
      {2'000'000, kNullMaxQ15},             // null at the upper rail
      {1, kNominalNullQ15},                 // absurdly sensitive: saturates almost everywhere
      {0xFFFFFFFFu, kNominalNullQ15},       // 4.29 V/(deg/s): tiny scale
  };
  for (const auto& g : cases) {
    auto p = compute_gyro_channel(g.s_nv, g.null_q15);
    ASSERT_TRUE(p.ok());
    char name[64];
    std::snprintf(name, sizeof name, "gyro S=%u nV null=%d", g.s_nv, g.null_q15);
    ErrorStats st;
    check_all_codes(*p, static_cast<ld>(g.null_q15) / 32768.0L, ref_gyro_scale(g.s_nv), name, st);
    if (HasFatalFailure()) return;
    std::printf("%-32s apply err %.6Lf LSB, vs reference %.6Lf LSB, rel %.3Le, saturated %zu\n",
                name, st.max_apply_err, st.max_ref_err, st.max_ref_rel, st.saturated);
  }
}

// --------------------------------------------------------------------------------------------

CalibrationInput typical_input() {
  CalibrationInput in;
  in.accel_max = {40000, 40500, 39800};
  in.accel_min = {24000, 24300, 25000};
  in.mag_max = {36000, 36500, 37000};
  in.mag_min = {30000, 29800, 28000};
  in.gyro_sensitivity_nv_per_dps = {670'000, 700'000, 650'000};
  return in;
}

/// The 48 signed permutations of the three axes.
std::vector<Mounting> all_signed_permutations() {
  std::vector<Mounting> out;
  int perm[3] = {0, 1, 2};
  do {
    for (int signs = 0; signs < 8; ++signs) {
      Mounting m;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) m.matrix[i][j] = 0;
        m.matrix[i][perm[i]] = static_cast<std::int8_t>((signs >> i) & 1 ? -1 : 1);
      }
      out.push_back(m);
    }
  } while (std::next_permutation(perm, perm + 3));
  return out;
}

/// The 24 of them that are rotations (determinant +1), the mountings a board can have.
std::vector<Mounting> rotation_mountings() {
  std::vector<Mounting> out;
  for (const Mounting& m : all_signed_permutations()) {
    if (m.determinant() == 1) out.push_back(m);
  }
  return out;
}

TEST(CalibrationMounting, ValidatesSignedPermutations) {
  const auto all = all_signed_permutations();
  ASSERT_EQ(all.size(), 48u);
  int rotations = 0;
  for (const auto& m : all) {
    // A reflection mirrors the heading: refused, as the host's calibration file refuses it.
    EXPECT_EQ(m.validate().ok(), m.determinant() == 1);
    if (m.determinant() == 1) ++rotations;
  }
  EXPECT_EQ(rotations, 24);
  Mounting bad;
  bad.matrix[0][0] = 2;
  EXPECT_EQ(bad.validate().code(), StatusCode::kInvalidArgument);
  bad = Mounting{};
  bad.matrix[0][1] = 1;  // two non-zeros in row 0, two in column 1
  EXPECT_EQ(bad.validate().code(), StatusCode::kInvalidArgument);
  bad = Mounting{};
  bad.matrix[2][2] = 0;  // zero row
  EXPECT_EQ(bad.validate().code(), StatusCode::kInvalidArgument);
  bad = Mounting{};
  bad.matrix[1] = {1, 0, 0};  // rows 0 and 1 both take column 0
  EXPECT_EQ(bad.validate().code(), StatusCode::kInvalidArgument);
  CalibrationInput in = typical_input();
  in.mounting = bad;
  EXPECT_EQ(compute_calibration(in).status().code(), StatusCode::kInvalidArgument);
}

// All 24 mountings x all 65536 codes on all nine channels: body = M * (paper sign * v), with
// saturation flags following the value and exact negation at the bounds.
TEST(CalibrationMounting, AllMountingsAllCodes) {
  CalibrationInput in = typical_input();
  in.accel_max[2] = 32768;  // one extreme channel per sensor so that saturation shows up
  in.accel_min[2] = 32767;
  in.gyro_sensitivity_nv_per_dps[1] = 1;
  in.mag_max[0] = 65535;
  in.mag_min[0] = 65534;
  in.gyro_null_q15 = std::array<std::int32_t, 3>{kNominalNullQ15, kNominalNullQ15, 0};
  for (const Mounting& m : rotation_mountings()) {
    in.mounting = m;
    auto cal = compute_calibration(in);
    ASSERT_TRUE(cal.ok());
    ASSERT_TRUE(cal->validate().ok());
    for (std::uint32_t code = 0; code <= 0xFFFF; ++code) {
      RawSample raw;
      raw.codes.fill(static_cast<std::uint16_t>(code));
      const CalibratedSample out = calibrate(*cal, raw);
      for (std::size_t k = 0; k < 3; ++k) {
        const int sign = paper_sign(static_cast<Sensor>(k));
        for (std::size_t i = 0; i < 3; ++i) {
          std::int64_t expect = 0;
          bool sat = false;
          for (std::size_t j = 0; j < 3; ++j) {
            if (m.matrix[i][j] == 0) continue;
            const ChannelValue v = apply_channel(cal->channel[3 * k + j], raw.codes[3 * k + j]);
            expect = static_cast<std::int64_t>(m.matrix[i][j]) * sign * v.value;
            sat = v.saturated;
          }
          ASSERT_EQ(out.value[3 * k + i], expect) << "code " << code;
          ASSERT_EQ(((out.saturated_mask >> (3 * k + i)) & 1u) != 0, sat);
        }
      }
      ASSERT_EQ(out.railed_mask, (code == 0 || code == 0xFFFF) ? 0x1FFu : 0u);
      ASSERT_FALSE(out.gyro_null_nominal);
    }
  }
}

// The header's worked example: the paper's sign convention maps onto FRD specific force.
TEST(CalibrationSigns, PaperConventionToFrd) {
  CalibrationInput in = typical_input();
  in.accel_max = {40000, 40000, 40000};
  in.accel_min = {24000, 24000, 24000};
  in.mag_max = {36000, 36000, 36000};
  in.mag_min = {30000, 30000, 30000};
  in.gyro_null_q15 = std::array<std::int32_t, 3>{kNominalNullQ15, kNominalNullQ15, kNominalNullQ15};
  auto cal = compute_calibration(in);
  ASSERT_TRUE(cal.ok());
  // Level at rest: z down reads max -> f = (0, 0, -9.81).
  RawSample level;
  level.codes = {32000, 32000, 40000, 32768, 32768, 32768, 30600, 33000, 33000};
  PhysicalSample p = to_physical(calibrate(*cal, level));
  EXPECT_NEAR(p.accel_mps2[0], 0.0, 1e-6);
  EXPECT_NEAR(p.accel_mps2[1], 0.0, 1e-6);
  EXPECT_NEAR(p.accel_mps2[2], -9.81, 1e-6);
  // Heading north: x reads below its null -> b_x positive.
  EXPECT_NEAR(p.mag_gauss[0], 0.48, 1e-6);
  EXPECT_NEAR(p.gyro_radps[0], 0.0, 1e-9);
  // Nose up 30 deg: x code 28000 -> f_x = +g sin(30 deg).
  RawSample pitched = level;
  pitched.codes[0] = 28000;
  p = to_physical(calibrate(*cal, pitched));
  EXPECT_NEAR(p.accel_mps2[0], 4.905, 1e-6);
  // Gyro: w = +v. One code above the null of a 0.67 mV/(deg/s) gyro.
  RawSample turning = level;
  turning.codes[5] = 32769;
  p = to_physical(calibrate(*cal, turning));
  const double one_code_radps = (5000.0 / 65536.0) / 0.65 * 3.14159265358979 / 180.0;
  EXPECT_NEAR(p.gyro_radps[2], one_code_radps, 1e-6);
  // A mounting that flips z (board upside down about x): the same level reading gives +g on z.
  in.mounting.matrix = {{{1, 0, 0}, {0, -1, 0}, {0, 0, -1}}};
  cal = compute_calibration(in);
  ASSERT_TRUE(cal.ok());
  p = to_physical(calibrate(*cal, level));
  EXPECT_NEAR(p.accel_mps2[2], 9.81, 1e-6);
  EXPECT_NEAR(p.mag_gauss[0], 0.48, 1e-6);
}

TEST(CalibrationFlags, NominalGyroNullAndRails) {
  CalibrationInput in = typical_input();
  auto cal = compute_calibration(in);
  ASSERT_TRUE(cal.ok());
  EXPECT_FALSE(cal->gyro_null_valid);
  for (std::size_t i = 3; i < 6; ++i) EXPECT_EQ(cal->channel[i].null_q15, kNominalNullQ15);
  RawSample raw;
  raw.codes = {32000, 0, 32000, 32768, 32768, 65535, 33000, 33000, 33000};
  CalibratedSample s = calibrate(*cal, raw);
  EXPECT_TRUE(s.gyro_null_nominal);
  EXPECT_EQ(s.railed_mask, (1u << 1) | (1u << 5));
  EXPECT_FALSE(s.clean());
  EXPECT_EQ(set_gyro_null(*cal, {-1, 0, 0}).code(), StatusCode::kOutOfRange);
  EXPECT_FALSE(cal->gyro_null_valid);
  ASSERT_TRUE(set_gyro_null(*cal, {32700 << 15, 32800 << 15, 32768 << 15}).ok());
  EXPECT_TRUE(cal->gyro_null_valid);
  raw.codes = {32000, 32000, 32000, 32700, 32800, 32768, 33000, 33000, 33000};
  s = calibrate(*cal, raw);
  EXPECT_TRUE(s.clean());
  EXPECT_EQ(s.value[3], 0);
  EXPECT_EQ(s.value[4], 0);
  EXPECT_EQ(s.value[5], 0);
}

// --------------------------------------------------------------------------------------------
// Golden vectors computed independently with exact rational arithmetic by golden_params.py (in
// this folder; run it to regenerate). They pin the bits: any platform (host, the STM32F405
// build) that computes other parameters or outputs fails here.

TEST(CalibrationGolden, ParametersMatchExactRationalArithmetic) {
  struct R {
    std::uint16_t max, min;
    std::uint32_t ref_micro;
    std::int32_t mant;
    int shift;
  };
  const R range[] = {
      {40000, 24000, 9810000u, 1348276134, 35},
      {37528, 27648, 9810000u, 1091721566, 34},
      {36000, 30000, 600000u, 1759218604, 38},
      {32768, 32767, 9810000u, 1316675912, 21},
      {65535, 0, 9810000u, 1316696003, 37},
      {65535, 0, 2047999999u, 1073758208, 29},
      {1, 0, 1u, 1125899907, 44},
      {50001, 14000, 9806650u, 1198025133, 36},
      {40275, 23925, 9810000u, 1319413953, 35},
      {12345, 2345, 123456789u, 1696777188, 31},
  };
  for (const auto& r : range) {
    auto p = compute_range_channel(r.max, r.min, r.ref_micro);
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(p->scale_mant, r.mant) << r.max << " " << r.min << " " << r.ref_micro;
    EXPECT_EQ(p->scale_shift, r.shift) << r.max << " " << r.min << " " << r.ref_micro;
  }
  struct G {
    std::uint32_t s_nv;
    std::int32_t mant;
    int shift;
  };
  const G gyro[] = {
      {1u, 1396263402, 15},       {3u, 1861684535, 17},          {670000u, 1092603203, 34},
      {700000u, 2091554704, 35},  {12500000u, 1874033015, 39},   {666667u, 1098065670, 34},
      {2000000u, 1464088293, 36}, {1000000000u, 1499226412, 45}, {4294967295u, 1396263402, 47},
  };
  for (const auto& g : gyro) {
    auto p = compute_gyro_channel(g.s_nv);
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(p->scale_mant, g.mant) << g.s_nv;
    EXPECT_EQ(p->scale_shift, g.shift) << g.s_nv;
  }
}

std::uint32_t output_digest(const ChannelParams& p) {
  std::uint32_t crc = 0;
  for (std::uint32_t code = 0; code <= 0xFFFF; ++code) {
    const auto v =
        static_cast<std::uint32_t>(apply_channel(p, static_cast<std::uint16_t>(code)).value);
    const std::uint8_t le[4] = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                                static_cast<std::uint8_t>(v >> 16),
                                static_cast<std::uint8_t>(v >> 24)};
    crc = crc32(std::span<const std::uint8_t>(le, 4), crc);
  }
  return crc;
}

TEST(CalibrationGolden, AllCodesOutputDigest) {
  struct D {
    std::uint16_t max, min;
    std::uint32_t ref_micro, digest;
  };
  const D cases[] = {
      {40000, 24000, 9810000u, 0x3E128FC7u},
      {36000, 30000, 600000u, 0x5DF356C3u},
      {32768, 32767, 9810000u, 0x60A8D885u},  // saturates: the bounds are pinned too
  };
  for (const auto& c : cases) {
    auto p = compute_range_channel(c.max, c.min, c.ref_micro);
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(output_digest(*p), c.digest) << c.max << " " << c.min;
  }
  auto g = compute_gyro_channel(670000, kNominalNullQ15);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(output_digest(*g), 0xE2B236B0u);
}

}  // namespace
}  // namespace ahrs
