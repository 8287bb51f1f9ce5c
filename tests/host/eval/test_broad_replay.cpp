// Replay change indication: a filter over one BROAD trial, compared with its committed output
// (tests/data/broad_01_<filter>_every50.csv: every 50th output row, sensor-to-ENU, of
// 01_undisturbed_slow_rotation_A). A difference means the filter's behaviour changed; when the
// change is intended, regenerate the files and commit them:
//
//   AHRS_UPDATE_REPLAY=1 build/<dir>/tests/host/eval/eval_broad_replay_test
//
// The test also checks BROAD's metric over the whole trial against the committed figure, and
// against absolute bounds written in the test (which regenerating the files does not move).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "ahrs/eval/broad.hpp"
#include "ahrs/eval/imu_csv.hpp"
#include "ahrs/eval/runner.hpp"

namespace ahrs::eval {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTrial = "01_undisturbed_slow_rotation_A";
constexpr std::size_t kEvery = 50;
/// Quaternion agreement (angle between committed and recomputed attitude) and bias agreement.
/// Far below any real change of a filter, above last-bit differences between build types.
constexpr double kAngleTolDeg = 0.01;
constexpr double kBiasTolRadps = 1e-5;
constexpr double kRmseTolDeg = 0.005;

const std::string kRegenerate =
    "If the change of the filter is intended, regenerate the committed files with\n"
    "  AHRS_UPDATE_REPLAY=1 <build dir>/tests/host/eval/eval_broad_replay_test\n"
    "and commit tests/data/broad_01_*_every50.csv (see docs/evaluation.md).";

struct ReplayRow {
  double t = 0, qw = 0, qx = 0, qy = 0, qz = 0, bx = 0, by = 0, bz = 0;
};

fs::path trial_path() {
  return fs::path(AHRS_SOURCE_DIR) / ".." / "shared" / "data" / "broad" /
         (std::string(kTrial) + ".csv.gz");
}
fs::path committed_path(std::string_view filter) {
  return fs::path(AHRS_SOURCE_DIR) / "tests" / "data" /
         ("broad_01_" + std::string(filter) + "_every50.csv");
}

/// Every kEvery-th output row of `filter` over `trial` (ENU).
std::vector<ReplayRow> replay(const BroadTrial& trial, const std::string& filter) {
  std::vector<ReplayRow> out;
  const auto keep = [&](std::size_t i, const AttitudeRow& a) {
    if (i % kEvery != 0) return;
    out.push_back({a.t_s, a.q.w(), a.q.x(), a.q.y(), a.q.z(), a.gyro_bias_radps.x(),
                   a.gyro_bias_radps.y(), a.gyro_bias_radps.z()});
  };
  if (is_offline(filter)) {
    SmootherRunner runner(est::FilterConfig{}, NavFrame::kEnu);
    for (const ImuCsvRow& row : trial.data.rows) runner.add(row);
    runner.finish();
    for (std::size_t i = 0; i < runner.rows(); ++i) keep(i, runner.row(i));
    return out;
  }
  FilterRunner runner(*est::AnyFilter::make(filter), NavFrame::kEnu);
  for (std::size_t i = 0; i < trial.data.rows.size(); ++i) keep(i, runner.step(trial.data.rows[i]));
  return out;
}

class BroadReplay : public ::testing::TestWithParam<std::string> {};

TEST_P(BroadReplay, MatchesCommittedOutput) {
  const std::string filter = GetParam();
  if (!fs::exists(trial_path())) {
    GTEST_SKIP() << "BROAD data not present at " << trial_path();
  }
  host::Expected<BroadTrial> loaded = load_broad_trial(trial_path().string());
  ASSERT_TRUE(loaded.ok()) << loaded.message();
  const BroadTrial& trial = *loaded;

  // Recompute: the filter over the whole trial, ENU, keep every kEvery-th row.
  const std::vector<ReplayRow> now = replay(trial, filter);
  host::Expected<TrialScore> scored = score_trial(trial, filter, est::FilterConfig{});
  ASSERT_TRUE(scored.ok()) << scored.message();
  const TrialScore& score = *scored;

  const fs::path committed = committed_path(filter);
  if (const char* update = std::getenv("AHRS_UPDATE_REPLAY"); update != nullptr && *update == '1') {
    std::FILE* out = std::fopen(committed.string().c_str(), "w");
    ASSERT_NE(out, nullptr) << committed;
    std::fprintf(out,
                 "# %s over BROAD %s (every %zu-th output row, sensor-to-ENU); "
                 "rmse_deg total/heading/inclination = %.6f %.6f %.6f\n",
                 filter.c_str(), kTrial, kEvery, score.rmse.total, score.rmse.heading,
                 score.rmse.inclination);
    std::fprintf(out, "t,qw,qx,qy,qz,gyro_bias_x,gyro_bias_y,gyro_bias_z\n");
    for (const ReplayRow& r : now) {
      std::fprintf(out, "%.9g,%.12g,%.12g,%.12g,%.12g,%.9g,%.9g,%.9g\n", r.t, r.qw, r.qx, r.qy,
                   r.qz, r.bx, r.by, r.bz);
    }
    ASSERT_EQ(std::fclose(out), 0);
    GTEST_SKIP() << "regenerated " << committed << " (" << now.size() << " rows)";
  }

  std::ifstream in(committed);
  ASSERT_TRUE(in.good()) << committed << " is missing.\n" << kRegenerate;
  std::string comment, header;
  std::getline(in, comment);
  std::getline(in, header);
  ASSERT_EQ(header, "t,qw,qx,qy,qz,gyro_bias_x,gyro_bias_y,gyro_bias_z") << kRegenerate;
  double rmse[3] = {0, 0, 0};
  ASSERT_EQ(std::sscanf(comment.c_str() + comment.find("= ") + 2, "%lf %lf %lf", &rmse[0], &rmse[1],
                        &rmse[2]),
            3)
      << comment;
  std::vector<ReplayRow> then;
  for (std::string line; std::getline(in, line);) {
    ReplayRow r;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &r.t, &r.qw, &r.qx,
                          &r.qy, &r.qz, &r.bx, &r.by, &r.bz),
              8)
        << line;
    then.push_back(r);
  }
  ASSERT_EQ(then.size(), now.size()) << kRegenerate;

  double worst_deg = 0.0, worst_bias = 0.0;
  std::size_t worst_at = 0;
  for (std::size_t i = 0; i < now.size(); ++i) {
    ASSERT_NEAR(now[i].t, then[i].t, 1e-6) << "row " << i;
    const bool nan_now = std::isnan(now[i].qw), nan_then = std::isnan(then[i].qw);
    ASSERT_EQ(nan_now, nan_then) << "row " << i << "\n" << kRegenerate;
    if (nan_now) continue;
    // Angle between the two attitudes (both normalised: the file's digits are rounded).
    const Eigen::Quaterniond qa(now[i].qw, now[i].qx, now[i].qy, now[i].qz);
    const Eigen::Quaterniond qb(then[i].qw, then[i].qx, then[i].qy, then[i].qz);
    const double dot = std::abs(qa.normalized().dot(qb.normalized()));
    const double angle_deg = 2.0 * std::acos(std::min(1.0, dot)) * 180.0 / std::numbers::pi;
    const double bias =
        std::max({std::abs(now[i].bx - then[i].bx), std::abs(now[i].by - then[i].by),
                  std::abs(now[i].bz - then[i].bz)});
    if (angle_deg > worst_deg) {
      worst_deg = angle_deg;
      worst_at = i;
    }
    worst_bias = std::max(worst_bias, bias);
  }
  EXPECT_LE(worst_deg, kAngleTolDeg) << filter << ": attitude differs from the committed replay by "
                                     << worst_deg << " deg at t = " << now[worst_at].t << " s\n"
                                     << kRegenerate;
  EXPECT_LE(worst_bias, kBiasTolRadps)
      << filter << ": gyro bias differs by " << worst_bias << " rad/s\n"
      << kRegenerate;
  EXPECT_NEAR(score.rmse.total, rmse[0], kRmseTolDeg) << kRegenerate;
  EXPECT_NEAR(score.rmse.heading, rmse[1], kRmseTolDeg) << kRegenerate;
  EXPECT_NEAR(score.rmse.inclination, rmse[2], kRmseTolDeg) << kRegenerate;
  // Absolute bounds, written here and not read from the regenerated file: what each filter
  // measured on this trial (mekf 1.517 / 1.399 / 0.587, paper 3.405 / 3.297 / 0.851 deg total /
  // heading / inclination) plus 10 %. A regeneration that makes a filter worse fails here.
  const double bound_deg[3] = {filter == "mekf" ? 1.67 : 3.75, filter == "mekf" ? 1.54 : 3.63,
                               filter == "mekf" ? 0.65 : 0.94};
  EXPECT_LT(score.rmse.total, bound_deg[0]) << filter;
  EXPECT_LT(score.rmse.heading, bound_deg[1]) << filter;
  EXPECT_LT(score.rmse.inclination, bound_deg[2]) << filter;
  // And the replay is a real one: the trial's valid rows were scored.
  EXPECT_GT(score.valid_rows, 10000u);
  EXPECT_EQ(score.missing_est, 0u);
}

INSTANTIATE_TEST_SUITE_P(Filters, BroadReplay, ::testing::Values("mekf", "paper", "mekf-smooth"));

// Absolute bounds: the committed files above only say that the output changed; these say how good
// it must be, whatever is committed. Trial 01's RMSEs (total / heading / inclination) as measured
// when the bounds were set (docs/evaluation.md), with a margin of about 25 %.
struct Bound {
  const char* filter;
  double total, heading, inclination;
};
constexpr Bound kTrial01Bounds[] = {
    // measured 1.06 / 0.92 / 0.53 with the gyro scale state (0.78 / 0.54 / 0.56 before: on trial
    // 01 the gyro's drift in motion and the field's error there happened to cancel, which the
    // scale state undoes while the ten-trial mean improves; docs/evaluation.md)
    {"mekf", 1.33, 1.15, 0.66},
    // measured 1.12 / 0.99 / 0.53 with the causal filter as its forward pass and the gyro delay
    // (1.54 / 1.48 / 0.41 before; docs/evaluation.md)
    {"mekf-smooth", 1.40, 1.24, 0.66},
    {"paper", 4.3, 4.15, 1.1},  // measured 3.41 / 3.30 / 0.85
};

TEST(BroadReplayBounds, GivenTrial01_ThenEveryFilterIsWithinItsFixedBound) {
  if (!fs::exists(trial_path())) GTEST_SKIP() << "BROAD data not present at " << trial_path();
  host::Expected<BroadTrial> loaded = load_broad_trial(trial_path().string());
  ASSERT_TRUE(loaded.ok()) << loaded.message();
  const BroadTrial& trial = *loaded;
  for (const Bound& b : kTrial01Bounds) {
    host::Expected<TrialScore> s = score_trial(trial, b.filter, est::FilterConfig{});
    ASSERT_TRUE(s.ok()) << b.filter << ": " << s.message();
    EXPECT_LT(s->rmse.total, b.total) << b.filter;
    EXPECT_LT(s->rmse.heading, b.heading) << b.filter;
    EXPECT_LT(s->rmse.inclination, b.inclination) << b.filter;
  }
}

}  // namespace
}  // namespace ahrs::eval
