// `ahrs calibrate` end to end: synthetic recordings with known truth in, calibration file out.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/calibration_record.hpp"

#ifndef AHRS_BIN
#error "AHRS_BIN (path of the ahrs program) must be defined"
#endif

namespace ahrs::cal {
namespace {

namespace fs = std::filesystem;
using Eigen::Matrix3d;
using Eigen::Vector3d;

struct CmdResult {
  int status = -1;
  std::string output;
};

CmdResult run_ahrs(const std::string& args) {
  CmdResult r;
  const std::string cmd = std::string(AHRS_BIN) + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.output += buf;
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

class CalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ahrs_cal_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    std::ofstream base(dir_ / "base.toml");
    base << "version = 1\n[accel]\nmax = [40000, 40000, 40000]\nmin = [24000, 24000, 24000]\n"
            "[mag]\nmax = [36000, 36000, 36000]\nmin = [30000, 30000, 30000]\n"
            "[gyro]\nsensitivity_mv_per_dps = [12.5, 12.5, 12.5]\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

// Truth shared by the recordings.
const Vector3d kAccelNull{32100.3, 33050.7, 31900.2};
const Vector3d kAccelScale{1.20e-3, 1.25e-3, 1.18e-3};
const Vector3d kMagCentre{33000, 32000, 34500};
const Vector3d kGyroNull{32780.4, 32760.2, 32771.0};

Matrix3d mag_w() {
  Matrix3d soft;
  soft << 1, 0.05, 0.02, 0.05, 1, -0.03, 0.02, -0.03, 1;
  const Vector3d s(2.0e-4, 2.1e-4, 1.9e-4);
  return s.cwiseSqrt().asDiagonal() * soft * s.cwiseSqrt().asDiagonal();
}

void write_row(std::ofstream& f, const Vector3d& a, const Vector3d& g, const Vector3d& m) {
  for (int i = 0; i < 3; ++i) f << std::lround(a[i]) << ",";
  for (int i = 0; i < 3; ++i) f << std::lround(g[i]) << ",";
  for (int i = 0; i < 3; ++i) f << std::lround(m[i]) << (i == 2 ? "\n" : ",");
}

TEST_F(CalCli, AccelMagGyroShowRecord) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n1(0, 1.0), n2(0, 2.0), handling(0, 2000);
  const Matrix3d w = mag_w();
  const Vector3d north = kMagCentre + w.inverse() * Vector3d(0.6, 0, 0);
  {
    std::ofstream f(path("six.csv"));
    f << "a_x,a_y,a_z,g_x,g_y,g_z,m_x,m_y,m_z\n";
    for (int axis = 0; axis < 3; ++axis) {
      for (int down = 0; down < 2; ++down) {
        for (int k = 0; k < 150; ++k) {
          write_row(f, kAccelNull + Vector3d(handling(rng), handling(rng), handling(rng)),
                    kGyroNull, north);
        }
        Vector3d v = Vector3d::Zero();
        v[axis] = down ? 9.81 : -9.81;
        const Vector3d c = kAccelNull + v.cwiseQuotient(kAccelScale);
        for (int k = 0; k < 500; ++k) {
          write_row(f, c + Vector3d(n2(rng), n2(rng), n2(rng)), kGyroNull, north);
        }
      }
    }
  }
  {
    std::ofstream f(path("sweep.csv"));
    f << "c0,c1,c2,c3,c4,c5,c6,c7,c8\n";
    for (int k = 0; k < 1500; ++k) {
      Vector3d u(n1(rng), n1(rng), n1(rng));
      u.normalize();
      write_row(f, kAccelNull, kGyroNull,
                kMagCentre + w.inverse() * (0.6 * u) + Vector3d(n1(rng), n1(rng), n1(rng)));
    }
  }
  {
    std::ofstream f(path("still.csv"));
    f << "t,ax,ay,az,gx,gy,gz,mx,my,mz\n";
    for (int k = 0; k < 400; ++k) {
      f << k * 0.01 << ",";
      write_row(f, kAccelNull + Vector3d(0, 0, 9.81 / kAccelScale[2]),
                kGyroNull + Vector3d(n2(rng), n2(rng), n2(rng)), north);
    }
  }
  CmdResult r = run_ahrs("calibrate accel --codes " + path("six.csv") + " --base " +
                         path("base.toml") + " --out " + path("cal.toml"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("6 still positions"), std::string::npos) << r.output;
  r = run_ahrs("calibrate mag --codes " + path("sweep.csv") + " --out " + path("cal.toml"));
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_ahrs("calibrate gyro --codes " + path("still.csv") + " --out " + path("cal.toml"));
  ASSERT_EQ(r.status, 0) << r.output;

  auto f = load_calibration_file(path("cal.toml"));
  ASSERT_TRUE(f.ok()) << f.error();
  for (int i = 0; i < 3; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const double null = (f->accel_max[ui] + f->accel_min[ui]) / 2.0;
    const double span = f->accel_max[ui] - f->accel_min[ui];
    EXPECT_NEAR(null, kAccelNull[i], 1.0) << i;
    EXPECT_NEAR(span, 2 * 9.81 / kAccelScale[i], 2.0) << i;
    EXPECT_NEAR((f->mag_max[ui] + f->mag_min[ui]) / 2.0, kMagCentre[i], 2.0) << i;
    ASSERT_TRUE(f->gyro_null_codes.has_value());
    EXPECT_NEAR((*f->gyro_null_codes)[ui], kGyroNull[i], 0.5) << i;
  }
  ASSERT_TRUE(f->accel_correction.has_value());
  ASSERT_TRUE(f->mag_correction.has_value());
  EXPECT_NEAR(f->mag_correction->matrix[0][1], 0.05, 0.01);  // the soft iron

  r = run_ahrs("calibrate show --cal " + path("cal.toml"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("gyro null: from the file"), std::string::npos) << r.output;
  r = run_ahrs("calibrate record --cal " + path("cal.toml") + " --out " + path("rec.bin"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream rec(path("rec.bin"), std::ios::binary);
  std::array<std::byte, kRecordSize> bytes{};
  rec.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ASSERT_EQ(rec.gcount(), static_cast<std::streamsize>(kRecordSize));
  auto back = deserialize(bytes);
  ASSERT_TRUE(back.ok()) << back.status().str();
  auto h = HostCalibration::from_file(*f);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(*back, h->fixed());
}

TEST_F(CalCli, ErrorsAreClear) {
  {
    std::ofstream f(path("bad.csv"));
    f << "c0,c1,c2,c3,c4,c5,c6,c7,c8\n1,2,3,4,5,6,7,8,9\n1,2,3,4,5,6,7,8,99999\n";
  }
  CmdResult r = run_ahrs("calibrate accel --codes " + path("bad.csv") + " --base " +
                         path("base.toml") + " --out " + path("cal.toml"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad.csv:3: c8: expected a code"), std::string::npos) << r.output;
  {
    std::ofstream f(path("flat.csv"));
    f << "c0,c1,c2,c3,c4,c5,c6,c7,c8\n";
    for (int k = 0; k < 1000; ++k) f << "32768,32768,40000,32768,32768,32768,30000,33000,33000\n";
  }
  r = run_ahrs("calibrate accel --codes " + path("flat.csv") + " --base " + path("base.toml") +
               " --out " + path("cal.toml"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("need at least 6"), std::string::npos) << r.output;
  r = run_ahrs("calibrate mag --codes " + path("flat.csv") + " --out " + path("new.toml"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("does not exist yet: pass --base"), std::string::npos) << r.output;
  {
    std::ofstream f(path("badkey.toml"));
    f << "version = 1\n[accel]\nmax = [1, 2, 70000]\n";
  }
  r = run_ahrs("calibrate show --cal " + path("badkey.toml"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("badkey.toml:3: accel.max[2]: value 70000 out of range: expected 0 <= "
                          "value <= 65535"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(path("cal.toml")));  // nothing written on failure
}

// Six positions (x, y, z down then up), 500 samples each with accel noise of `noise_codes` std,
// 150 samples of handling between them.
void write_six_positions(const std::string& file, double noise_codes, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_codes), handling(0, 2000);
  const Vector3d north = kMagCentre + mag_w().inverse() * Vector3d(0.6, 0, 0);
  std::ofstream f(file);
  f << "a_x,a_y,a_z,g_x,g_y,g_z,m_x,m_y,m_z\n";
  for (int axis = 0; axis < 3; ++axis) {
    for (int down = 0; down < 2; ++down) {
      for (int k = 0; k < 150; ++k) {
        write_row(f, kAccelNull + Vector3d(handling(rng), handling(rng), handling(rng)), kGyroNull,
                  north);
      }
      Vector3d v = Vector3d::Zero();
      v[axis] = down ? 9.81 : -9.81;
      const Vector3d c = kAccelNull + v.cwiseQuotient(kAccelScale);
      for (int k = 0; k < 500; ++k) {
        write_row(f, c + Vector3d(noise(rng), noise(rng), noise(rng)), kGyroNull, north);
      }
    }
  }
}

// The simulator's accelerometer noise is about 20 codes, above the default --still-std of 8: the
// threshold adapts to the measured noise and says so; a --still-std given too low is kept and
// the output suggests a value.
TEST_F(CalCli, AccelStillThresholdFollowsTheNoise) {
  write_six_positions(path("six.csv"), 20.0, 3);
  CmdResult r = run_ahrs("calibrate accel --codes " + path("six.csv") + " --base " +
                         path("base.toml") + " --out " + path("cal.toml"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("accel noise 2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("still threshold 6"), std::string::npos) << r.output;  // 3 x ~20
  EXPECT_NE(r.output.find("6 still positions"), std::string::npos) << r.output;
  fs::remove(path("cal.toml"));
  r = run_ahrs("calibrate accel --codes " + path("six.csv") + " --base " + path("base.toml") +
               " --out " + path("cal.toml") + " --still-std 8");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("still threshold 8.0 codes (--still-std)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("try --still-std 6"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("cal.toml")));
}

}  // namespace
}  // namespace ahrs::cal
