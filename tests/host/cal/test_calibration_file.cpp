// Calibration file schema v1: round trip, every error names its key, the host calibration.
#include "ahrs/cal/calibration_file.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace ahrs::cal {
namespace {

const char* kGood = R"(version = 1
g_mps2 = 9.81
mag_field_gauss = 0.6
[accel]
max = [40000, 40500, 39800]
min = [24000, 24300, 25000]
[mag]
max = [36000, 36500, 37000]
min = [30000, 29800, 28000]
[gyro]
sensitivity_mv_per_dps = [0.67, 0.7, 0.65]
null = [32768, 32770.5, 32760]
[mounting]
matrix = [[1,0,0],[0,-1,0],[0,0,-1]]
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(CalibrationFile, ParsesSchemaV1) {
  auto f = parse_calibration_toml(kGood);
  ASSERT_TRUE(f.ok()) << f.error();
  EXPECT_EQ(f->accel_max[1], 40500);
  EXPECT_EQ(f->mag_min[2], 28000);
  EXPECT_DOUBLE_EQ(f->gyro_sensitivity_mv_per_dps[1], 0.7);
  ASSERT_TRUE(f->gyro_null_codes.has_value());
  EXPECT_DOUBLE_EQ((*f->gyro_null_codes)[1], 32770.5);
  EXPECT_EQ(f->mounting[1][1], -1);
  EXPECT_FALSE(f->accel_correction.has_value());
  auto in = to_input(*f);
  ASSERT_TRUE(in.ok()) << in.error();
  EXPECT_EQ(in->gravity_umps2, 9'810'000u);
  EXPECT_EQ(in->field_ugauss, 600'000u);
  EXPECT_EQ(in->gyro_sensitivity_nv_per_dps[1], 700'000u);
  ASSERT_TRUE(in->gyro_null_q15.has_value());
  EXPECT_EQ((*in->gyro_null_q15)[1], 32770 * 32768 + 16384);
}

TEST(CalibrationFile, OptionalKeysDefault) {
  std::string text = kGood;
  text = replace(text, "g_mps2 = 9.81\n", "");
  text = replace(text, "mag_field_gauss = 0.6\n", "");
  text = replace(text, "null = [32768, 32770.5, 32760]\n", "");
  text = replace(text, "[mounting]\nmatrix = [[1,0,0],[0,-1,0],[0,0,-1]]\n", "");
  auto f = parse_calibration_toml(text);
  ASSERT_TRUE(f.ok()) << f.error();
  EXPECT_DOUBLE_EQ(f->g_mps2, 9.81);
  EXPECT_DOUBLE_EQ(f->mag_field_gauss, 0.6);
  EXPECT_FALSE(f->gyro_null_codes.has_value());
  EXPECT_EQ(f->mounting[1][1], 1);
  auto h = HostCalibration::from_file(*f);
  ASSERT_TRUE(h.ok()) << h.error();
  EXPECT_TRUE(h->needs_gyro_null());
  ASSERT_TRUE(h->set_gyro_null({32768 << 15, 32768 << 15, 32768 << 15}).ok());
  EXPECT_FALSE(h->needs_gyro_null());
}

TEST(CalibrationFile, RoundTripThroughText) {
  auto f = parse_calibration_toml(kGood);
  ASSERT_TRUE(f.ok());
  AffineCorrection c;
  c.matrix = {{{1.001, 0.002, -0.0031}, {0.1 + 0.2, 0.999, 1e-9}, {-0.0, 0.0, 1.0 / 3.0}}};
  c.offset = {0.01, -0.02, 1e-7};
  f->accel_correction = c;
  c.offset = {0.003, 0.0, -0.1};
  f->mag_correction = c;
  f->g_mps2 = 9.80665;
  const std::string text = to_toml(*f);
  auto back = parse_calibration_toml(text, "roundtrip.toml");
  ASSERT_TRUE(back.ok()) << back.error() << "\n" << text;
  EXPECT_EQ(*back, *f) << text;
  f->gyro_null_codes.reset();
  back = parse_calibration_toml(to_toml(*f));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, *f);
}

TEST(CalibrationFile, SaveAndLoad) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("ahrs_cal_test_" + std::to_string(::getpid()) + ".toml");
  auto f = parse_calibration_toml(kGood);
  ASSERT_TRUE(f.ok());
  ASSERT_TRUE(save_calibration_file(path, *f).ok());
  auto back = load_calibration_file(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(*back, *f);
  auto h = HostCalibration::load(path);
  ASSERT_TRUE(h.ok()) << h.error();
  std::filesystem::remove(path);
  auto missing = load_calibration_file(path);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find(path.string() + ": cannot open"), std::string::npos);
  auto bad_dir = save_calibration_file("/nonexistent-dir/x.toml", *f);
  EXPECT_FALSE(bad_dir.ok());
}

struct BadCase {
  std::string from, to, expect;
};

TEST(CalibrationFile, ErrorsNameTheKey) {
  const BadCase cases[] = {
      {"max = [40000, 40500, 39800]", "max = [40000, 40500, 70000]",
       "calibration.toml:5: accel.max[2]: value 70000 out of range: expected 0 <= value <= 65535"},
      {"max = [40000, 40500, 39800]", "max = [40000, -1, 39800]",
       "calibration.toml:5: accel.max[1]: value -1 out of range: expected 0 <= value <= 65535"},
      {"max = [40000, 40500, 39800]", "max = [40000.5, 40500, 39800]",
       "calibration.toml:5: accel.max[0]: expected an integer, got a number"},
      {"max = [40000, 40500, 39800]", "max = [40000, 40500]",
       "calibration.toml:5: accel.max: expected an array of 3 integers, got an array of 2"},
      {"max = [40000, 40500, 39800]", "max = 5",
       "calibration.toml:5: accel.max: expected an array of 3 integers, got an integer"},
      {"max = [40000, 40500, 39800]", "max = [40000, 24300, 39800]",
       "calibration.toml:5: accel.max[1]: must be greater than accel.min[1] (got 24300 <= 24300)"},
      {"min = [30000, 29800, 28000]", "min = [30000, 29800, 28000]\nfoo = 1",
       "calibration.toml:10: mag.foo: unknown key (known here: max, min, correction)"},
      {"version = 1", "version = 1\ngain = 2", "calibration.toml:2: gain: unknown key"},
      {"version = 1", "version = 2",
       "calibration.toml:1: version: unsupported schema version 2 (this program reads version "
       "1)"},
      {"version = 1", "version = \"1\"",
       "calibration.toml:1: version: expected an integer, got a string"},
      {"version = 1\n", "", "calibration.toml: version: missing (required)"},
      {"g_mps2 = 9.81", "g_mps2 = -9.81",
       "calibration.toml:2: g_mps2: value -9.81 out of range: expected 0 < value < 2048"},
      {"g_mps2 = 9.81", "g_mps2 = nan",
       "calibration.toml:2: g_mps2: expected a finite number, got nan"},
      {"mag_field_gauss = 0.6", "mag_field_gauss = \"0.6\"",
       "calibration.toml:3: mag_field_gauss: expected a number, got a string"},
      {"[mag]\nmax = [36000, 36500, 37000]\nmin = [30000, 29800, 28000]\n", "",
       "calibration.toml: mag: missing (required)"},
      {"[accel]", "accel = 3\n[accelx]", "calibration.toml:5: accelx: unknown key"},
      {"sensitivity_mv_per_dps = [0.67, 0.7, 0.65]", "sensitivity_mv_per_dps = [0.67, 0, 0.65]",
       "calibration.toml:11: gyro.sensitivity_mv_per_dps[1]: value 0 out of range: expected 0 < "
       "value <= 4294.967295 mV/(deg/s)"},
      {"sensitivity_mv_per_dps = [0.67, 0.7, 0.65]", "",
       "calibration.toml:10: gyro.sensitivity_mv_per_dps: missing (required)"},
      {"null = [32768, 32770.5, 32760]", "null = [32768, 32770.5, 65536]",
       "calibration.toml:12: gyro.null[2]: value 65536 out of range: expected 0 <= value <= 65535 "
       "codes"},
      {"null = [32768, 32770.5, 32760]", "nul = [1, 2, 3]",
       "calibration.toml:12: gyro.nul: unknown key"},
      {"matrix = [[1,0,0],[0,-1,0],[0,0,-1]]", "matrix = [[1,0,0],[0,2,0],[0,0,-1]]",
       "calibration.toml:14: mounting.matrix[1][1]: value 2 out of range: expected -1 <= value <= "
       "1"},
      {"matrix = [[1,0,0],[0,-1,0],[0,0,-1]]", "matrix = [[1,0,0],[1,0,0],[0,0,-1]]",
       "calibration.toml:14: mounting.matrix: not a signed permutation"},
      // A reflection (determinant -1) is a signed permutation but no mounting: refused.
      {"matrix = [[1,0,0],[0,-1,0],[0,0,-1]]", "matrix = [[1,0,0],[0,1,0],[0,0,-1]]",
       "calibration.toml:14: mounting.matrix: determinant -1: a reflection, not a rotation"},
      {"matrix = [[1,0,0],[0,-1,0],[0,0,-1]]", "matrix = [[1,0,0],[0,-1,0]]",
       "calibration.toml:14: mounting.matrix: expected an array of 3 rows, got an array of 2"},
      {"[mounting]", "[mounting.extra]\n[mountingx]",
       "calibration.toml:14: mountingx: unknown key"},
      {"min = [24000, 24300, 25000]",
       "min = [24000, 24300, 25000]\n[accel.correction]\nmatrix = [[1,0,0],[0,1,0],[0,0,1]]\n"
       "offset = [0, \"x\", 0]",
       "calibration.toml:9: accel.correction.offset[1]: expected a number, got a string"},
      {"min = [24000, 24300, 25000]", "min = [24000, 24300, 25000]\n[accel.correction]\nscale = 1",
       "calibration.toml:8: accel.correction.scale: unknown key"},
      {"[gyro]", "[gyro", "calibration.toml:10: TOML syntax error"},
  };
  for (const auto& c : cases) {
    const std::string text = replace(kGood, c.from, c.to);
    auto f = parse_calibration_toml(text);
    ASSERT_FALSE(f.ok()) << c.to;
    EXPECT_EQ(f.message().rfind(c.expect, 0), 0u)
        << "got:      " << f.error() << "\nexpected: " << c.expect;
  }
}

TEST(CalibrationFile, ToInputRangeChecks) {
  auto f = parse_calibration_toml(kGood);
  ASSERT_TRUE(f.ok());
  CalibrationFile g = *f;
  g.gyro_sensitivity_mv_per_dps[0] = 1e-7;  // rounds to 0 nV
  auto in = to_input(g, "x.toml");
  ASSERT_FALSE(in.ok());
  EXPECT_EQ(in.message().rfind("x.toml: gyro.sensitivity_mv_per_dps[0]:", 0), 0u) << in.error();
  g = *f;
  g.accel_max[0] = g.accel_min[0];
  in = to_input(g);
  ASSERT_FALSE(in.ok());
  EXPECT_NE(in.message().find("accel.max[0]"), std::string::npos);
  g = *f;
  g.g_mps2 = 3000;
  EXPECT_FALSE(HostCalibration::from_file(g).ok());
  g = *f;
  g.mounting = {{{1, 0, 0}, {0, 1, 0}, {0, 0, -1}}};  // a reflection
  in = to_input(g);
  ASSERT_FALSE(in.ok());
  EXPECT_NE(in.message().find("mounting.matrix: determinant -1"), std::string::npos) << in.error();
}

TEST(HostCalibration, AppliesFixedPointThenCorrection) {
  auto f = parse_calibration_toml(kGood);
  ASSERT_TRUE(f.ok());
  auto plain = HostCalibration::from_file(*f);
  ASSERT_TRUE(plain.ok());
  RawSample raw;
  raw.codes = {32000, 32400, 25000, 32768, 32780, 32760, 30000, 33150, 32500};
  CalibratedSample fixed;
  const PhysicalSample p = plain->apply(raw, &fixed);
  const auto in = to_input(*f);
  ASSERT_TRUE(in.ok());
  const auto cal = compute_calibration(*in);
  ASSERT_TRUE(cal.ok());
  EXPECT_EQ(fixed, calibrate(*cal, raw));
  EXPECT_EQ(p.accel_mps2[2], to_physical(fixed).accel_mps2[2]);
  // Board upside down (mounting flips y and z): board z up reads its minimum, paper value -g,
  // board specific force +g, body z = -(+g): level body, f_z = -g.
  EXPECT_NEAR(p.accel_mps2[2], -9.81, 1e-5);

  CalibrationFile g = *f;
  AffineCorrection c;
  c.matrix = {{{2, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  c.offset = {0.5, 0, 0};
  g.accel_correction = c;
  c.offset = {0, 0, -0.25};
  g.mag_correction = c;
  auto corrected = HostCalibration::from_file(g);
  ASSERT_TRUE(corrected.ok());
  const PhysicalSample q = corrected->apply(raw);
  EXPECT_DOUBLE_EQ(q.accel_mps2[0], 2 * p.accel_mps2[0] + 0.5);
  EXPECT_DOUBLE_EQ(q.accel_mps2[1], p.accel_mps2[1]);
  EXPECT_DOUBLE_EQ(q.mag_gauss[0], 2 * p.mag_gauss[0]);
  EXPECT_DOUBLE_EQ(q.mag_gauss[2], p.mag_gauss[2] - 0.25);
  EXPECT_EQ(q.gyro_radps, p.gyro_radps);
}

}  // namespace
}  // namespace ahrs::cal
