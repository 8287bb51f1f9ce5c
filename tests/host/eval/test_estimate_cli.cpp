// `ahrs estimate` end to end as a process: header, exactly one output row per
// input row, frames, and the exit codes of bad input. AHRS_BIN is the built `ahrs` program.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "ahrs/eval/imu_csv.hpp"

#ifndef AHRS_BIN
#error "AHRS_BIN (path of the ahrs program) must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;

struct ProcessResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}

class EstimateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ahrs_estimate_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Runs `ahrs ARGS` with stdout and stderr captured.
  ProcessResult ahrs(const std::string& args) {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = std::string("'") + AHRS_BIN + "' " + args + " >'" + out.string() +
                            "' 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    ProcessResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }

  /// A level FRD sensor facing north at rest, 100 Hz, `n` rows; rows listed in `nan_rows` get a
  /// NaN gyro field.
  std::string still_file(const std::string& name, int n, const std::vector<int>& nan_rows = {}) {
    const std::string path = (dir_ / name).string();
    ahrs::eval::ImuCsvWriter w;
    EXPECT_TRUE(w.open(path, true).ok());
    for (int i = 0; i < n; ++i) {
      ahrs::eval::ImuCsvRow r;
      r.t_s = 10.0 + i * 0.01;
      r.accel_mps2 = {0.0, 0.0, -9.81};
      r.gyro_radps = {0.0, 0.0, 0.0};
      r.mag = {0.2, 0.0, 0.45};
      r.has_mag = true;
      for (int k : nan_rows) {
        if (k == i) r.gyro_radps[1] = std::nan("");
      }
      EXPECT_TRUE(w.write(r).ok());
    }
    EXPECT_TRUE(w.close().ok());
    return path;
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }

  fs::path dir_;
};

TEST_F(EstimateCli, OneOutputRowPerInputRowWithTheFixedColumns) {
  // GIVEN 500 rows, three of them with a NaN gyro field
  const std::string in = still_file("in.csv", 500, {0, 250, 499});
  // WHEN estimated with the default filter
  const ProcessResult r = ahrs("estimate --imu-csv " + in + " --out " + path("out.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // THEN the output has the header and exactly 500 rows, in input order
  const std::vector<std::string> lines = lines_of(slurp(path("out.csv")));
  ASSERT_EQ(lines.size(), 501u);
  EXPECT_EQ(lines[0].rfind("t,qw,qx,qy,qz,roll,pitch,yaw", 0), 0u) << lines[0];
  const std::vector<std::string> header = split(lines[0]);
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> f = split(lines[i]);
    ASSERT_EQ(f.size(), header.size()) << "line " << i + 1;
    EXPECT_NEAR(std::stod(f[0]), 10.0 + static_cast<double>(i - 1) * 0.01, 1e-9);
  }
  // The NaN rows are counted and kept; the first has no estimate yet.
  EXPECT_EQ(split(lines[1])[1], "nan");
  EXPECT_EQ(split(lines[1]).back(), "0");
  EXPECT_EQ(split(lines[251]).back(), "0");
  EXPECT_EQ(split(lines[251])[1], split(lines[250])[1]);  // carries the previous estimate
  EXPECT_EQ(split(lines[252]).back(), "1");
  EXPECT_NE(r.err.find("500 rows"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("3 non-finite rows skipped"), std::string::npos) << r.err;
  // Level and facing north: roll, pitch, yaw near 0 at the end.
  const std::vector<std::string> end = split(lines[500]);
  for (int k = 5; k <= 7; ++k) EXPECT_NEAR(std::stod(end[static_cast<std::size_t>(k)]), 0.0, 0.5);
}

TEST_F(EstimateCli, EveryFilterAndEnuFrameAndStdoutAndGzip) {
  const std::string in = still_file("in.csv.gz", 200);
  for (const char* filter : {"mekf", "paper", "gyro", "mekf-smooth"}) {
    const ProcessResult r = ahrs(std::string("estimate --imu-csv ") + in + " --filter " + filter +
                                 " --frame enu --out - --quiet");
    ASSERT_EQ(r.exit_code, 0) << filter << ": " << r.err;
    EXPECT_EQ(r.err, "");  // --quiet
    const std::vector<std::string> lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 201u) << filter;
    // ENU: body forward (north) has yaw 90 deg from east.
    const std::vector<std::string> last = split(lines.back());
    EXPECT_NEAR(std::stod(last[7]), 90.0, 0.5) << filter;
  }
}

TEST_F(EstimateCli, AbsurdFiniteSampleIsRejectedAndCountedAndNothingTurnsNaN) {
  // GIVEN one row with a gyro value of 1e155 rad/s (finite, physically impossible)
  std::string text = "t,ax,ay,az,gx,gy,gz,mx,my,mz\n";
  for (int i = 0; i < 300; ++i) {
    const std::string gx = i == 150 ? "1e155" : "0";
    text += std::to_string(i * 0.01) + ",0,0,-9.81," + gx + ",0,0,0.2,0,0.45\n";
  }
  const std::string in = write("absurd.csv", text);
  for (const char* filter : {"mekf", "gyro", "paper", "mekf-smooth"}) {
    const ProcessResult r = ahrs(std::string("estimate --imu-csv ") + in + " --filter " + filter +
                                 " --out " + path("out.csv"));
    ASSERT_EQ(r.exit_code, 0) << filter << ": " << r.err;
    // THEN that row is rejected (used = 0), counted, and every row after it has a finite attitude
    EXPECT_NE(r.err.find("1 rejected by the filter (1 out of physical range)"), std::string::npos)
        << filter << ": " << r.err;
    const std::vector<std::string> lines = lines_of(slurp(path("out.csv")));
    ASSERT_EQ(lines.size(), 301u);
    EXPECT_EQ(split(lines[151]).back(), "0") << filter;
    for (std::size_t i = 152; i < lines.size(); ++i) {
      const std::vector<std::string> f = split(lines[i]);
      ASSERT_TRUE(std::isfinite(std::stod(f[1])) && std::isfinite(std::stod(f[7])))
          << filter << " line " << i + 1 << ": " << lines[i];
      ASSERT_EQ(f.back(), "1") << filter << " line " << i + 1;
    }
  }
}

TEST_F(EstimateCli, BadInputFailsWithFileAndLineAndLeavesNoOutput) {
  const std::string header = "t,ax,ay,az,gx,gy,gz,mx,my,mz\n";
  const std::string ok_row = "0,0,0,-9.81,0,0,0,0.2,0,0.45\n";
  struct Case {
    const char* name;
    std::string text;
    std::string expect;  // in stderr
  };
  const std::vector<Case> cases = {
      {"missing.csv", "t,ax,ay,az,gx,gy\n0,0,0,-9.81,0,0\n",
       "missing.csv:1: missing column(s): gz"},
      {"text.csv", header + ok_row + "0.01,0,zero,-9.81,0,0,0,0.2,0,0.45\n",
       "text.csv:3: column 'ay' (field 3): 'zero' is not a number"},
      {"count.csv", header + ok_row + "0.01,0,0,-9.81,0,0,0,0.2,0\n",
       "count.csv:3: 9 fields, but the header has 10 columns"},
      {"time.csv", header + ok_row + "0.01,0,0,-9.81,0,0,0,0.2,0,0.45\n" + ok_row,
       "time.csv:4: time 0 s does not increase"},
      {"empty.csv", "", "empty.csv: empty file"},
  };
  for (const Case& c : cases) {
    const std::string in = write(c.name, c.text);
    const std::string out = path(std::string(c.name) + ".out");
    const ProcessResult r = ahrs("estimate --imu-csv " + in + " --out " + out);
    EXPECT_EQ(r.exit_code, 1) << c.name;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find("ahrs estimate: error: "), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.name << ": a bad input must not leave an output file";
  }
  const ProcessResult missing =
      ahrs("estimate --imu-csv " + path("nope.csv") + " --out " + path("o.csv"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope.csv: cannot open"), std::string::npos) << missing.err;
}

TEST_F(EstimateCli, BadArgumentsFail) {
  const std::string in = still_file("in.csv", 10);
  const ProcessResult filter =
      ahrs("estimate --imu-csv " + in + " --filter kalman --out " + path("o.csv"));
  EXPECT_EQ(filter.exit_code, 2);
  EXPECT_NE(filter.err.find("unknown filter 'kalman'"), std::string::npos) << filter.err;
  const ProcessResult frame =
      ahrs("estimate --imu-csv " + in + " --frame xyz --out " + path("o.csv"));
  EXPECT_EQ(frame.exit_code, 2);
  EXPECT_NE(frame.err.find("'xyz' is not ned or enu"), std::string::npos) << frame.err;
  const ProcessResult no_out = ahrs("estimate --imu-csv " + in);
  EXPECT_NE(no_out.exit_code, 0);
  EXPECT_NE(no_out.err.find("--out"), std::string::npos) << no_out.err;
  const ProcessResult bad_dir =
      ahrs("estimate --imu-csv " + in + " --out " + path("no/such/dir/o.csv"));
  EXPECT_EQ(bad_dir.exit_code, 3);
  EXPECT_NE(bad_dir.err.find("cannot create"), std::string::npos) << bad_dir.err;
}

}  // namespace

namespace {

/// `ahrs eval` on two constructed BROAD-style trials: a level FRD sensor facing north at rest.
/// Truth of trial "a" is that attitude (sensor-to-ENU), truth of trial "b" is it turned by 10 deg
/// about the vertical: every filter must score ~0 on "a" and a 10 deg heading error on "b".
TEST_F(EstimateCli, EvalScoresConstructedTrialsInEnu) {
  const fs::path broad = dir_ / "broad";
  fs::create_directories(broad);
  const double s = std::sqrt(0.5);
  const double c5 = std::cos(5.0 * std::numbers::pi / 180.0);
  const double s5 = std::sin(5.0 * std::numbers::pi / 180.0);
  // q_b = qz(10 deg) (x) [0, s, s, 0]
  const double qb[4] = {0.0, (c5 - s5) * s, (c5 + s5) * s, 0.0};
  for (const char* name : {"a", "b"}) {
    std::ofstream f(broad / (std::string(name) + ".csv"));
    f << "t,ax,ay,az,gx,gy,gz,mx,my,mz,qw,qx,qy,qz,valid\n";
    for (int i = 0; i < 1000; ++i) {
      f << i * 0.01 << ",0,0,-9.81,0,0,0,0.2,0,0.45,";
      if (std::string(name) == "a") {
        f << "0," << s << "," << s << ",0";
      } else {
        f << qb[0] << "," << qb[1] << "," << qb[2] << "," << qb[3];
      }
      f << "," << (i >= 200 && i % 7 != 0 ? 1 : 0) << "\n";
    }
  }
  const ProcessResult r = ahrs("eval --broad " + broad.string() + " --csv " + path("e.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 trials"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("VQF"), std::string::npos);
  const std::vector<std::string> rows = lines_of(slurp(path("e.csv")));
  int checked = 0;
  for (const std::string& line : rows) {
    const std::vector<std::string> f = split(line);
    if (f.size() < 8 || f[0].find("published") != std::string::npos || f[0] == "filter") continue;
    const double total = std::stod(f[2]), heading = std::stod(f[3]), incl = std::stod(f[4]);
    if (f[1] == "a") {
      EXPECT_LT(total, 0.5) << line;
      EXPECT_EQ(f[5], "686");  // valid rows: 800 minus every 7th
      ++checked;
    } else if (f[1] == "b") {
      EXPECT_NEAR(heading, 10.0, 0.5) << line;
      EXPECT_LT(incl, 0.5) << line;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8);  // four filters (mekf, paper, gyro, mekf-smooth) x two trials
}

}  // namespace
