// FilterRunner and AttitudeCsvWriter (ahrs/eval/runner.hpp): one output row per input row, NaN
// rows carried, NED/ENU output, CSV formatting.
#include "ahrs/eval/runner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace ahrs::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A level FRD sensor at rest facing north: specific force up (-z), field north and down.
ImuCsvRow still_row(double t) {
  ImuCsvRow r;
  r.t_s = t;
  r.accel_mps2 = {0.0, 0.0, -9.81};
  r.gyro_radps = {0.0, 0.0, 0.0};
  r.mag = {0.2, 0.0, 0.45};
  r.has_mag = true;
  r.finite = true;
  return r;
}

ImuCsvRow nan_row(double t) {
  ImuCsvRow r = still_row(t);
  r.accel_mps2[1] = kNaN;
  r.finite = false;
  return r;
}

FilterRunner make(std::string_view name, NavFrame frame) {
  std::optional<est::AnyFilter> f = est::AnyFilter::make(name);
  EXPECT_TRUE(f.has_value()) << name;
  return FilterRunner(std::move(*f), frame);
}

TEST(FilterRunner, NonFiniteRowsKeepOneOutputRowCarryingThePreviousEstimate) {
  for (std::string_view name : est::AnyFilter::names()) {
    FilterRunner run = make(name, NavFrame::kNed);
    // GIVEN a first row that is not finite: no estimate exists yet
    const AttitudeRow first = run.step(nan_row(0.0));
    EXPECT_FALSE(first.valid) << name;
    EXPECT_FALSE(first.used);
    EXPECT_TRUE(std::isnan(first.q.w()));
    EXPECT_TRUE(std::isnan(first.euler_deg[2]));
    EXPECT_EQ(first.t_s, 0.0);
    AttitudeRow last;
    for (int i = 1; i <= 100; ++i) last = run.step(still_row(i * 0.01));
    EXPECT_TRUE(last.valid);
    EXPECT_TRUE(last.used);
    // WHEN a NaN row arrives
    const AttitudeRow mid = run.step(nan_row(1.005));
    // THEN it gets an output row with the previous attitude, marked unused, with its own time
    EXPECT_FALSE(mid.used) << name;
    EXPECT_TRUE(mid.valid);
    EXPECT_EQ(mid.t_s, 1.005);
    EXPECT_EQ(mid.q.coeffs(), last.q.coeffs());
    const AttitudeRow after = run.step(still_row(1.01));
    EXPECT_TRUE(after.used);
    EXPECT_EQ(run.stats().rows, 103u);
    EXPECT_EQ(run.stats().skipped_rows, 2u);
    EXPECT_EQ(run.stats().rejected_rows, 0u);
    // The filter itself never saw the NaN rows.
    EXPECT_EQ(run.filter().counters().rejected_nonfinite, 0u);
    EXPECT_EQ(run.filter().counters().samples, 101u);
  }
}

TEST(FilterRunner, LevelNorthFacingSensorInNedAndEnu) {
  for (std::string_view name : est::AnyFilter::names()) {
    FilterRunner ned = make(name, NavFrame::kNed);
    FilterRunner enu = make(name, NavFrame::kEnu);
    AttitudeRow a, b;
    for (int i = 0; i < 300; ++i) {
      a = ned.step(still_row(i * 0.01));
      b = enu.step(still_row(i * 0.01));
    }
    // THEN in NED: level, yaw 0 (forward = north), q ~ identity with w >= 0
    EXPECT_NEAR(a.euler_deg[0], 0.0, 0.5) << name;
    EXPECT_NEAR(a.euler_deg[1], 0.0, 0.5) << name;
    EXPECT_NEAR(a.euler_deg[2], 0.0, 0.5) << name;
    EXPECT_GE(a.q.w(), 0.0);
    // AND in ENU the same attitude maps body forward to north (+y) and body down to -z
    const Eigen::Vector3d fwd = b.q * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d down = b.q * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(fwd.y(), 1.0, 1e-3) << name;
    EXPECT_NEAR(down.z(), -1.0, 1e-3) << name;
    EXPECT_GE(b.q.w(), 0.0);
    EXPECT_NEAR(b.q.norm(), 1.0, 1e-12);
    // Euler angles are those of the ENU quaternion: yaw of body x from east = 90 deg.
    EXPECT_NEAR(b.euler_deg[2], 90.0, 0.5) << name;
    EXPECT_NEAR(std::abs(b.euler_deg[0]), 180.0, 0.5) << name;
  }
}

TEST(FilterRunner, RowsWithoutMagnetometerAreFedAsSixAxis) {
  FilterRunner run = make(est::AnyFilter::kDefaultName, NavFrame::kNed);
  for (int i = 0; i < 50; ++i) {
    ImuCsvRow r = still_row(i * 0.01);
    if (i % 2 == 1) {
      r.has_mag = false;
      r.mag = {kNaN, kNaN, kNaN};
    }
    EXPECT_TRUE(run.step(r).used);
  }
  EXPECT_EQ(run.stats().mag_missing_rows, 25u);
  EXPECT_EQ(run.stats().skipped_rows, 0u);
}

TEST(AttitudeCsvWriter, HeaderAndRowFieldsLineUp) {
  const std::string header = AttitudeCsvWriter::header();
  EXPECT_EQ(header.rfind("t,qw,qx,qy,qz,roll,pitch,yaw,", 0), 0u);
  FilterRunner run = make(est::AnyFilter::kDefaultName, NavFrame::kNed);
  std::string line;
  AttitudeCsvWriter::format(run.step(nan_row(0.25)), line);
  auto count = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  EXPECT_EQ(count(line), count(header));
  EXPECT_EQ(line.rfind("0.25,nan,nan,nan,nan,nan,nan,nan,", 0), 0u) << line;
  line.clear();
  AttitudeCsvWriter::format(run.step(still_row(0.5)), line);
  EXPECT_EQ(count(line), count(header));
  // t, then q parses back to a unit quaternion
  std::stringstream ss(line);
  std::vector<double> v;
  for (std::string field; std::getline(ss, field, ',');) v.push_back(std::stod(field));
  EXPECT_EQ(v[0], 0.5);
  EXPECT_NEAR(v[1] * v[1] + v[2] * v[2] + v[3] * v[3] + v[4] * v[4], 1.0, 1e-8);
  EXPECT_EQ(v.back(), 1.0);  // used
}

TEST(AttitudeRow, YawAndRollAreInMinus180To180AndNeverWrittenAsMinus180) {
  // A half turn about the vertical whose numerator is -0.0: atan2(-0.0, -1) = -pi.
  est::Estimate e;
  e.q_nb = Eigen::Quaterniond(-0.0, -0.0, 0.0, 1.0);
  e.flags.initialised = true;
  AttitudeRow row;
  fill_row(e, NavFrame::kNed, row);
  EXPECT_EQ(row.euler_deg[2], 180.0);
  std::string line;
  AttitudeCsvWriter::format(row, line);
  EXPECT_NE(line.find(",180.000000,"), std::string::npos) << line;
  EXPECT_EQ(line.find("-180.000000"), std::string::npos) << line;
  // An angle a hair above -180 that rounds to -180.000000 at 6 decimals is written 180.000000.
  row.euler_deg = Eigen::Vector3d(-179.99999996, 0.0, -179.9999999996);
  line.clear();
  AttitudeCsvWriter::format(row, line);
  EXPECT_EQ(line.find("-180.000000"), std::string::npos) << line;
  EXPECT_NE(line.find(",180.000000,0.000000,180.000000,"), std::string::npos) << line;
  // A turn of -179.999 deg stays as it is.
  row.euler_deg = Eigen::Vector3d(0.0, 0.0, -179.999);
  line.clear();
  AttitudeCsvWriter::format(row, line);
  EXPECT_NE(line.find(",-179.999000,"), std::string::npos) << line;
}

TEST(ParseNavFrame, OnlyNedAndEnu) {
  NavFrame f{};
  EXPECT_TRUE(parse_nav_frame("enu", f));
  EXPECT_EQ(f, NavFrame::kEnu);
  EXPECT_TRUE(parse_nav_frame("ned", f));
  EXPECT_EQ(f, NavFrame::kNed);
  EXPECT_FALSE(parse_nav_frame("NED ", f));
  EXPECT_FALSE(parse_nav_frame("", f));
}

}  // namespace
}  // namespace ahrs::eval
