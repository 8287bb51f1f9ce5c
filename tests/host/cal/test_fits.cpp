// The fits beyond the paper recover known parameters from synthetic noisy data, and the split
// into max/min + correction reproduces the true physical values through the fixed-point step.
#include "ahrs/cal/fits.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "ahrs/cal/calibration_file.hpp"

namespace ahrs::cal {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kG = 9.81;
constexpr double kField = 0.6;

Vector3 arr(const Vector3d& v) { return {v[0], v[1], v[2]}; }
Vector3d vec(const Vector3& v) { return {v[0], v[1], v[2]}; }
Matrix3d mat(const Matrix3& m) {
  Matrix3d e;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) e(i, j) = m[i][j];
  }
  return e;
}

Vector3d random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Vector3d u(n(rng), n(rng), n(rng));
  return u.normalized();
}

// A true accelerometer: v = T (c - null), T = misalignment * diag(scale).
struct AccelTruth {
  Vector3d null{32100.3, 33050.7, 31900.2};
  Vector3d scale{1.20e-3, 1.25e-3, 1.18e-3};  // m/s^2 per code
  Matrix3d mis = Matrix3d::Identity();
  [[nodiscard]] Matrix3d t() const { return mis * scale.asDiagonal(); }
  [[nodiscard]] Vector3d codes(const Vector3d& v) const { return null + t().inverse() * v; }
};

std::vector<AccelPosition> six_positions(const AccelTruth& truth, double noise, std::mt19937& rng,
                                         int repeats = 1) {
  std::normal_distribution<double> n(0, noise);
  std::vector<Vector3> codes;
  for (int rep = 0; rep < repeats; ++rep) {
    for (int axis = 0; axis < 3; ++axis) {
      for (int down = 0; down < 2; ++down) {
        Vector3d v = Vector3d::Zero();
        v[axis] = down ? kG : -kG;
        Vector3d c = truth.codes(v);
        for (int i = 0; i < 3; ++i) c[i] += n(rng);
        codes.push_back(arr(c));
      }
    }
  }
  auto labelled = label_positions(codes);
  EXPECT_TRUE(labelled.ok()) << labelled.error();
  return *labelled;
}

TEST(AccelSixPosition, LabelsPositions) {
  std::mt19937 rng(1);
  AccelTruth truth;
  const auto pos = six_positions(truth, 0.2, rng);
  ASSERT_EQ(pos.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(pos[k].axis, static_cast<int>(k / 2));
    EXPECT_EQ(pos[k].down, (k % 2) == 1);
  }
}

TEST(AccelSixPosition, DiagonalFitRecoversNullAndScale) {
  std::mt19937 rng(2);
  AccelTruth truth;
  for (int trial = 0; trial < 20; ++trial) {
    auto fit = fit_accel_six_position(six_positions(truth, 0.3, rng), kG, false);
    ASSERT_TRUE(fit.ok()) << fit.error();
    const Matrix3d t = mat(fit->matrix);
    const Vector3d null = -t.inverse() * vec(fit->offset);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(null[i], truth.null[i], 1.0) << i;
      EXPECT_NEAR(t(i, i) / truth.scale[i], 1.0, 2e-4) << i;
      for (int j = 0; j < 3; ++j) {
        if (i != j) {
          EXPECT_EQ(t(i, j), 0.0);
        }
      }
    }
    EXPECT_LT(fit->rms_residual, 0.01);
  }
}

TEST(AccelSixPosition, FullFitRecoversMisalignment) {
  std::mt19937 rng(3);
  AccelTruth truth;
  truth.mis << 1, 0.01, -0.005, 0.004, 1, 0.008, -0.006, 0.003, 1;
  auto fit = fit_accel_six_position(six_positions(truth, 0.3, rng, 2), kG, true);
  ASSERT_TRUE(fit.ok()) << fit.error();
  const Matrix3d t = mat(fit->matrix), tt = truth.t();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(t(i, j), tt(i, j), 3e-4 * tt(i, i)) << i << j;
  }
  const Vector3d null = -t.inverse() * vec(fit->offset);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(null[i], truth.null[i], 1.0);
  // The diagonal model cannot express it: its residual is much larger.
  auto diag = fit_accel_six_position(six_positions(truth, 0.3, rng, 2), kG, false);
  ASSERT_TRUE(diag.ok());
  EXPECT_GT(diag->rms_residual, 5 * fit->rms_residual);
}

CalibrationFile base_file() {
  CalibrationFile f;
  f.accel_max = {40000, 40000, 40000};
  f.accel_min = {24000, 24000, 24000};
  f.mag_max = {36000, 36000, 36000};
  f.mag_min = {30000, 30000, 30000};
  f.gyro_sensitivity_mv_per_dps = {0.67, 0.67, 0.67};
  f.gyro_null_codes = Vector3{32768, 32768, 32768};
  f.mounting = {{{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}};  // x/y swapped, z flipped
  return f;
}

// Through the file, the fixed-point step and the correction, the true specific force comes back.
TEST(AccelSixPosition, EndToEndThroughFixedPointAndCorrection) {
  std::mt19937 rng(4);
  AccelTruth truth;
  truth.mis << 1, 0.01, -0.005, 0.004, 1, 0.008, -0.006, 0.003, 1;
  auto fit = fit_accel_six_position(six_positions(truth, 0.2, rng, 2), kG, true);
  ASSERT_TRUE(fit.ok());
  CalibrationFile f = base_file();
  auto split = to_paper_and_correction(*fit, f.g_mps2, Sensor::kAccel, f.mounting);
  ASSERT_TRUE(split.ok()) << split.error();
  f.accel_max = split->max;
  f.accel_min = split->min;
  CalibrationFile paper_only = f;
  f.accel_correction = split->correction;
  auto with = HostCalibration::from_file(f);
  auto without = HostCalibration::from_file(paper_only);
  ASSERT_TRUE(with.ok() && without.ok());
  const Matrix3d p = -Matrix3d(mat({{{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}}));  // mounting * (-1)
  double worst_with = 0, worst_without = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vector3d v = kG * random_unit(rng);
    const Vector3d c = truth.codes(v);
    RawSample raw;
    raw.codes.fill(32768);
    for (int i = 0; i < 3; ++i)
      raw.codes[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(std::lround(c[i]));
    const Vector3d f_true = p * v;
    worst_with = std::max(worst_with, (vec(with->apply(raw).accel_mps2) - f_true).norm());
    worst_without = std::max(worst_without, (vec(without->apply(raw).accel_mps2) - f_true).norm());
  }
  std::printf("accel end to end: worst |f - f_true| %.5f m/s^2 with correction, %.5f without\n",
              worst_with, worst_without);
  // Code quantisation alone is up to 0.5 code * 1.25e-3 m/s^2 per axis.
  EXPECT_LT(worst_with, 0.005);
  EXPECT_GT(worst_without, 10 * worst_with);
}

TEST(AccelSixPosition, Rejections) {
  std::mt19937 rng(5);
  AccelTruth truth;
  std::vector<Vector3> codes;
  for (int axis = 0; axis < 3; ++axis) {
    for (int down = 0; down < 2; ++down) {
      Vector3d v = Vector3d::Zero();
      v[axis] = down ? kG : -kG;
      codes.push_back(arr(truth.codes(v)));
    }
  }
  ASSERT_TRUE(label_positions(codes).ok());
  auto five = codes;
  five.pop_back();
  auto r = label_positions(five);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("need at least 6"), std::string::npos) << r.error();
  auto tilted = codes;
  tilted.push_back(arr(truth.codes(Vector3d(kG, kG, 0) / std::sqrt(2.0))));
  r = label_positions(tilted);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("position 7"), std::string::npos) << r.error();
  auto dup = codes;
  dup[1] = dup[0];  // +x down twice, x up missing
  dup.push_back(codes[2]);
  EXPECT_FALSE(label_positions(dup).ok());
  std::vector<AccelPosition> missing = *label_positions(codes);
  missing.erase(missing.begin() + 3);
  auto fit = fit_accel_six_position(missing, kG, false);
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.message().find("missing position +y down"), std::string::npos) << fit.error();
}

// A true magnetometer: v = W (c - o), W symmetric positive definite (soft iron), o hard iron.
struct MagTruth {
  Vector3d o{33000, 32000, 34500};
  Matrix3d w;
  MagTruth() {
    Matrix3d soft;
    soft << 1, 0.05, 0.02, 0.05, 1, -0.03, 0.02, -0.03, 1;
    const Vector3d s(2.0e-4, 2.1e-4, 1.9e-4);
    w = s.cwiseSqrt().asDiagonal() * soft * s.cwiseSqrt().asDiagonal();
  }
  [[nodiscard]] Vector3d codes(const Vector3d& v) const { return o + w.inverse() * v; }
};

std::vector<Vector3> sweep(const MagTruth& truth, std::size_t n, double noise, std::mt19937& rng,
                           bool planar = false) {
  std::normal_distribution<double> nd(0, noise);
  std::vector<Vector3> out;
  for (std::size_t k = 0; k < n; ++k) {
    Vector3d u = random_unit(rng);
    if (planar) u = Vector3d(u[0], u[1], 0).normalized();
    Vector3d c = truth.codes(kField * u);
    for (int i = 0; i < 3; ++i) c[i] += nd(rng);
    out.push_back(arr(c));
  }
  return out;
}

TEST(MagEllipsoid, RecoversHardAndSoftIron) {
  std::mt19937 rng(6);
  MagTruth truth;
  for (int trial = 0; trial < 10; ++trial) {
    auto fit = fit_mag_ellipsoid(sweep(truth, 600, 1.0, rng));
    ASSERT_TRUE(fit.ok()) << fit.error();
    const Matrix3d w = mat(fit->matrix);
    const Vector3d o = -w.inverse() * vec(fit->offset);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(o[i], truth.o[i], 2.0) << i;
    EXPECT_LT((w - truth.w).norm() / truth.w.norm(), 0.005);
    EXPECT_NEAR(fit->rms_residual, 1.0 * 2.0e-4, 1.0e-4);  // the noise, in gauss
  }
}

TEST(MagEllipsoid, EndToEndHeadingField) {
  std::mt19937 rng(7);
  MagTruth truth;
  auto fit = fit_mag_ellipsoid(sweep(truth, 800, 1.0, rng));
  ASSERT_TRUE(fit.ok());
  CalibrationFile f = base_file();
  auto split = to_paper_and_correction(*fit, f.mag_field_gauss, Sensor::kMag, f.mounting);
  ASSERT_TRUE(split.ok()) << split.error();
  f.mag_max = split->max;
  f.mag_min = split->min;
  CalibrationFile paper_only = f;
  f.mag_correction = split->correction;
  auto with = HostCalibration::from_file(f);
  auto without = HostCalibration::from_file(paper_only);
  ASSERT_TRUE(with.ok() && without.ok());
  const Matrix3d p = -Matrix3d(mat({{{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}}));
  double worst_with = 0, worst_without = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vector3d v = kField * random_unit(rng);
    const Vector3d c = truth.codes(v);
    RawSample raw;
    raw.codes.fill(32768);
    for (int i = 0; i < 3; ++i)
      raw.codes[static_cast<std::size_t>(6 + i)] = static_cast<std::uint16_t>(std::lround(c[i]));
    const Vector3d b_true = p * v;
    worst_with = std::max(worst_with, (vec(with->apply(raw).mag_gauss) - b_true).norm());
    worst_without = std::max(worst_without, (vec(without->apply(raw).mag_gauss) - b_true).norm());
  }
  std::printf("mag end to end: worst |b - b_true| %.5f gauss with correction, %.5f without\n",
              worst_with, worst_without);
  EXPECT_LT(worst_with, 0.003);  // 0.5% of the field
  EXPECT_GT(worst_without, 5 * worst_with);
}

TEST(MagEllipsoid, Rejections) {
  std::mt19937 rng(8);
  MagTruth truth;
  auto few = fit_mag_ellipsoid(sweep(truth, 20, 1.0, rng));
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.message().find("20 points"), std::string::npos) << few.error();
  auto flat = fit_mag_ellipsoid(sweep(truth, 500, 0.0, rng, true));
  EXPECT_FALSE(flat.ok());
  std::vector<Vector3> constant(100, Vector3{30000, 30000, 30000});
  auto still = fit_mag_ellipsoid(constant);
  ASSERT_FALSE(still.ok());
  EXPECT_NE(still.message().find("do not change"), std::string::npos);
}

TEST(StillSegments, FindsSixPositionsInARecording) {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 2.0);
  std::uniform_int_distribution<int> jump(-3000, 3000);
  AccelTruth truth;
  std::vector<RawSample> rec;
  std::vector<Vector3d> expect;
  auto push = [&](const Vector3d& c) {
    RawSample s;
    s.codes.fill(32768);
    for (int i = 0; i < 3; ++i) {
      s.codes[static_cast<std::size_t>(i)] =
          static_cast<std::uint16_t>(std::lround(c[i] + noise(rng)));
    }
    rec.push_back(s);
  };
  for (int axis = 0; axis < 3; ++axis) {
    for (int down = 0; down < 2; ++down) {
      for (int k = 0; k < 120; ++k) push(truth.null + Vector3d(jump(rng), jump(rng), jump(rng)));
      Vector3d v = Vector3d::Zero();
      v[axis] = down ? kG : -kG;
      const Vector3d c = truth.codes(v);
      expect.push_back(c);
      for (int k = 0; k < 400; ++k) push(c);
    }
  }
  const auto segs = find_still_segments(rec);
  ASSERT_EQ(segs.size(), 6u);
  std::vector<Vector3> means;
  for (std::size_t k = 0; k < 6; ++k) {
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(segs[k].mean[static_cast<std::size_t>(i)], expect[k][i], 0.6);
    EXPECT_GE(segs[k].end - segs[k].begin, 300u);
    means.push_back({segs[k].mean[0], segs[k].mean[1], segs[k].mean[2]});
  }
  auto labelled = label_positions(means);
  ASSERT_TRUE(labelled.ok()) << labelled.error();
  auto fit = fit_accel_six_position(*labelled, kG, false);
  ASSERT_TRUE(fit.ok());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(fit->matrix[i][i] / truth.scale[i], 1.0, 1e-3);
}

}  // namespace
}  // namespace ahrs::cal
