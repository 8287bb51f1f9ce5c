// Real data: the ten BROAD trials (../shared/data/broad). Requires the data; skipped without it.
//  - the default filter beats VQF's published total, heading and inclination figures (mean
//    RMSE), and stays within 10 % of its own;
//  - the paper's filter within 10 % of its measured per-trial and mean RMSE;
//  - a replay of trial 01 against the committed change-indication file
//    tests/host/estimator/data/broad01_mekf.csv (regenerate: AHRS_UPDATE_GOLDEN=1).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "broad_data.hpp"
#include "sensor_sim.hpp"

using namespace ahrs::est;
using namespace ahrs::est::sim;

TEST(Broad, GivenTenTrials_ThenDefaultFilterBeatsVqf) {
  const auto files = broad_files();
  if (files.size() < 10) GTEST_SKIP() << "BROAD data not found in " << broad_dir();
  double t = 0, h = 0, i = 0;
  for (const auto& p : files) {
    BroadTrial tr;
    ASSERT_TRUE(read_broad(p, tr)) << p;
    AnyFilter f = *AnyFilter::make("mekf");
    const BroadErrors e = run_broad(f, tr);
    ASSERT_GT(e.rows, 1000u);
    std::printf("  %-44s %6.2f %6.2f %6.2f\n", tr.name.c_str(), e.total_deg, e.heading_deg,
                e.inclination_deg);
    t += e.total_deg;
    h += e.heading_deg;
    i += e.inclination_deg;
  }
  const double n = static_cast<double>(files.size());
  std::printf("  %-44s %6.2f %6.2f %6.2f\n", "mean (VQF: 3.03 2.89 0.76)", t / n, h / n, i / n);
  EXPECT_LT(t / n, 3.03);
  EXPECT_LT(h / n, 2.89);
  EXPECT_LT(i / n, 0.76);
  // And within 10 % of what it measures (docs/evaluation.md: 1.413 / 1.282 / 0.532 with the
  // scale state, the azimuth check and the gyro delay), so that a change that spoils the whole
  // fails here and not only on trial 01.
  EXPECT_LT(t / n, 1.10 * 1.413);
  EXPECT_LT(h / n, 1.10 * 1.282);
  EXPECT_LT(i / n, 1.10 * 0.532);
}

// The paper's filter (the reproduction, not the default) is bounded on its own figures, so that
// a change that spoils it fails here and not only in the golden file of trial 01: each trial's
// total RMSE and the mean RMSE, as measured (docs/estimator.md), plus 10 %.
TEST(Broad, GivenTenTrials_ThenPaperFilterStaysWithinItsMeasuredAccuracy) {
  const auto files = broad_files();
  if (files.size() < 10) GTEST_SKIP() << "BROAD data not found in " << broad_dir();
  constexpr double kMargin = 1.10;
  // Total RMSE per trial, deg, in the order of broad_files() (01 04 06 10 15 21 24 26 28 32).
  constexpr double kTrialTotalDeg[10] = {3.41,  2.30, 7.28, 4.51,  58.94,
                                         25.49, 3.20, 4.65, 23.66, 63.14};
  constexpr double kMeanDeg[3] = {19.66, 18.45, 5.88};  // total, heading, inclination
  double t = 0, h = 0, i = 0;
  for (std::size_t k = 0; k < files.size(); ++k) {
    BroadTrial tr;
    ASSERT_TRUE(read_broad(files[k], tr)) << files[k];
    AnyFilter f = *AnyFilter::make("paper");
    const BroadErrors e = run_broad(f, tr);
    ASSERT_GT(e.rows, 1000u);
    std::printf("  paper %-38s %6.2f %6.2f %6.2f\n", tr.name.c_str(), e.total_deg, e.heading_deg,
                e.inclination_deg);
    EXPECT_LT(e.total_deg, kMargin * kTrialTotalDeg[k]) << tr.name;
    t += e.total_deg;
    h += e.heading_deg;
    i += e.inclination_deg;
  }
  const double n = static_cast<double>(files.size());
  std::printf("  paper %-38s %6.2f %6.2f %6.2f\n", "mean", t / n, h / n, i / n);
  EXPECT_LT(t / n, kMargin * kMeanDeg[0]);
  EXPECT_LT(h / n, kMargin * kMeanDeg[1]);
  EXPECT_LT(i / n, kMargin * kMeanDeg[2]);
}

TEST(Broad, GivenTrial01_ThenReplayMatchesCommittedChangeIndicationFile) {
  const auto files = broad_files();
  if (files.empty()) GTEST_SKIP() << "BROAD data not found";
  BroadTrial tr;
  ASSERT_TRUE(read_broad(files.front(), tr));
  const std::string golden =
      std::string(AHRS_SOURCE_DIR) + "/tests/host/estimator/data/broad01_mekf.csv";
  AnyFilter f = *AnyFilter::make("mekf");
  std::ostringstream out;
  out << "i,t,qw,qx,qy,qz,bx,by,bz\n";
  char buf[256];
  for (std::size_t k = 0; k < tr.samples.size(); ++k) {
    const Estimate& e = f.update(tr.samples[k]);
    if (k % 1000) continue;
    std::snprintf(buf, sizeof buf, "%zu,%.6f,%.9f,%.9f,%.9f,%.9f,%.9e,%.9e,%.9e\n", k, e.t_s,
                  e.q_nb.w(), e.q_nb.x(), e.q_nb.y(), e.q_nb.z(), e.gyro_bias_radps.x(),
                  e.gyro_bias_radps.y(), e.gyro_bias_radps.z());
    out << buf;
  }
  if (std::getenv("AHRS_UPDATE_GOLDEN")) {
    std::ofstream(golden) << out.str();
    GTEST_SKIP() << "wrote " << golden;
  }
  std::ifstream in(golden);
  ASSERT_TRUE(in) << "missing " << golden;
  std::istringstream now(out.str());
  std::string a, b;
  std::getline(in, a);
  std::getline(now, b);
  EXPECT_EQ(a, b);
  int rows = 0;
  while (std::getline(now, b)) {
    ASSERT_TRUE(std::getline(in, a)) << "golden file shorter than the replay";
    double va[9], vb[9];
    ASSERT_EQ(std::sscanf(a.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &va[0], &va[1], &va[2],
                          &va[3], &va[4], &va[5], &va[6], &va[7], &va[8]),
              9);
    ASSERT_EQ(std::sscanf(b.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &vb[0], &vb[1], &vb[2],
                          &vb[3], &vb[4], &vb[5], &vb[6], &vb[7], &vb[8]),
              9);
    const Eigen::Quaterniond qa(va[2], va[3], va[4], va[5]), qb(vb[2], vb[3], vb[4], vb[5]);
    EXPECT_LT(angle_between(qa, qb), 1e-6) << "row " << va[0];  // 1e-6 rad: rounding only
    for (int j = 6; j < 9; ++j) EXPECT_NEAR(va[j], vb[j], 1e-8) << "row " << va[0];
    ++rows;
  }
  EXPECT_GT(rows, 40);
}
