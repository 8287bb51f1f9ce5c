// `ahrs calibrate accel|mag|gyro --serial` against the simulated board on a pty: a guided session
// that the board follows (scenario "positions"), with known sensor errors; the recovered errors,
// the heading after it on a full turn, the refusals; and the fixes to the recorded path that
// need the simulator (a still board's magnetometer capture, a 1 kHz still replay).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/sim/scenario.hpp"
#include "ahrs/sim/sensor_model.hpp"
#include "sim_config.hpp"

#ifndef AHRS_BIN
#error "AHRS_BIN and AHRS_BOARD_SIM must be defined"
#endif

namespace ahrs::cal {
namespace {

namespace fs = std::filesystem;

struct CmdResult {
  int status = -1;
  std::string output;
};

CmdResult run(const std::string& cmd) {
  CmdResult r;
  FILE* p = ::popen((cmd + " < /dev/null 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.output += buf;
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string ahrs(const std::string& args) { return std::string(AHRS_BIN) + " " + args; }
std::string sim(const std::string& args) { return std::string(AHRS_BOARD_SIM) + " " + args; }

/// The simulated board on a pty (link `pty`) while it lives; SIGTERM at the end.
class BoardOnPty {
 public:
  BoardOnPty(const std::string& scenario_file, const std::string& pty, const std::string& log) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::execl(AHRS_BOARD_SIM, AHRS_BOARD_SIM, "--scenario-file", scenario_file.c_str(), "--out",
              "pty", "--pty-hold", "--link", pty.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    for (int i = 0; i < 200 && !fs::exists(pty); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~BoardOnPty() {
    ::kill(pid_, SIGTERM);
    int st = 0;
    ::waitpid(pid_, &st, 0);
  }
  BoardOnPty(const BoardOnPty&) = delete;
  BoardOnPty& operator=(const BoardOnPty&) = delete;

 private:
  pid_t pid_ = -1;
};

// The board's known errors: accelerometer offsets, scales and misalignment; magnetometer hard
// iron (bias), scale and soft iron (a symmetric cross-coupling of up to 3 %).
constexpr const char* kErrors = R"(seed = 7
[accel]
bias_g = [0.030, -0.020, 0.025]
scale_error = [0.020, -0.015, 0.010]
misalignment_rad = [[0, 0.004, -0.003], [0.002, 0, 0.005], [-0.004, 0.003, 0]]
[mag]
bias_gauss = [0.060, -0.040, 0.030]
scale_error = [0.040, -0.030, 0.020]
misalignment_rad = [[0, 0.030, -0.020], [0.030, 0, 0.025], [-0.020, 0.025, 0]]
)";

// A datasheet board: the nominal sensitivities and nulls, no errors. The base calibration file.
constexpr const char* kDatasheet = R"([accel]
bias_g = [0, 0, 0]
scale_error = [0, 0, 0]
[mag]
bias_gauss = [0, 0, 0]
scale_error = [0, 0, 0]
)";

class GuidedCal : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ahrs_guided_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    write("datasheet.toml", kDatasheet);
    ASSERT_EQ(run(sim("--scenario-file " + path("datasheet.toml") + " --write-calibration " +
                      path("base.toml") + " --duration 0.01 --fast"))
                  .status,
              0);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }
  void write(const char* name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
  }

  fs::path dir_;
};

// Per sample of orientation, the calibrated accel and mag against the truth: the largest error.
struct Residual {
  double accel_mps2 = 0;
  double mag_deg = 0;
};

Residual residual(const HostCalibration& cal, const std::string& scenario_file) {
  board::SimOptions opt;
  EXPECT_TRUE(board::load_scenario_file(scenario_file, opt).ok());
  const sim::SensorModel model(opt.sensors, 100.0, opt.scenario.g_mps2);
  const sim::Scenario level(opt.scenario);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ang(-3.14159, 3.14159);
  Residual r;
  for (int k = 0; k < 300; ++k) {
    const double roll = ang(rng), pitch = ang(rng) / 2, yaw = ang(rng);
    sim::Truth t;
    t.specific_force_mps2 = sim::ned_to_body(roll, pitch, yaw, {0, 0, -opt.scenario.g_mps2});
    const double dip = opt.scenario.field.dip_deg * 3.14159265358979 / 180;
    const double b = opt.scenario.field.strength_gauss;
    t.field_gauss = sim::ned_to_body(roll, pitch, yaw, {b * std::cos(dip), 0, b * std::sin(dip)});
    const auto v = model.expected_volts(t);
    RawSample raw;
    for (std::size_t c = 0; c < kChannelCount; ++c) raw.codes[c] = model.code(v[c]);
    const PhysicalSample p = cal.apply(raw);
    double ea = 0, dot = 0, na = 0, nb = 0;
    for (std::size_t i = 0; i < 3; ++i) {
      ea += std::pow(p.accel_mps2[i] - t.specific_force_mps2[i], 2);
      dot += p.mag_gauss[i] * t.field_gauss[i];
      na += p.mag_gauss[i] * p.mag_gauss[i];
      nb += t.field_gauss[i] * t.field_gauss[i];
    }
    r.accel_mps2 = std::max(r.accel_mps2, std::sqrt(ea));
    r.mag_deg = std::max(
        r.mag_deg, std::acos(std::min(1.0, dot / std::sqrt(na * nb))) * 180 / 3.14159265358979);
  }
  (void)level;
  return r;
}

// The largest |yaw - true yaw| over the records after the first 10 s of a replay CSV.
double max_yaw_error_deg(const std::string& csv, const std::string& truth_csv) {
  std::map<long, double> truth;
  std::ifstream t(truth_csv);
  std::string line;
  std::getline(t, line);
  while (std::getline(t, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() >= 9) truth[std::stol(f[0])] = std::stod(f[8]);
  }
  std::ifstream o(csv);
  std::getline(o, line);  // t,t_host,counter,qw,qx,qy,qz,roll,pitch,yaw,...
  double worst = 0;
  std::size_t n = 0;
  while (std::getline(o, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() < 10 || std::stod(f[0]) < 10.0) continue;
    const auto it = truth.find(std::stol(f[2]));
    if (it == truth.end()) continue;
    double d = std::fmod(std::stod(f[9]) - it->second + 540.0, 360.0) - 180.0;
    worst = std::max(worst, std::fabs(d));
    ++n;
  }
  EXPECT_GT(n, 1000u) << csv;
  return worst;
}

// The guided session: six positions (the board first lies level, which the first prompt, x-down,
// refuses and asks again), then a sweep; the file and the board's record. Tolerances (stated in
// docs/calibration.md): accel null and span within four standard deviations of the averaged
// noise (below), mag null within 40 and
// span within 0.3 %; after calibration every orientation's accel within 0.02 m/s^2 and field
// direction within 0.5 deg; on a full 360 deg turn the heading within 2 deg after the first 10 s.
TEST_F(GuidedCal, AccelAndMagRecoverTheKnownErrorsAndTheHeading) {
  write("accel.toml", std::string("scenario = \"positions\"\n") + kErrors +
                          "[positions]\nsteps = \"z-down x-down x-up y-down y-up z-down z-up\"\n"
                          "hold_s = 2.8\nmove_s = 1.0\nlead_in_s = 1.0\nlead_out_s = 30\n");
  write("mag.toml", std::string("scenario = \"positions\"\n") + kErrors +
                        "[positions]\nsteps = \"sweep level\"\nsweep_s = 20\nlead_in_s = 1.0\n"
                        "lead_out_s = 30\n");
  write("accel.script",
        "# the positions in the board's order\nx-down 1.5\nx-up 1.5\ny-down 1.5\n"
        "y-up 1.5\nz-down 1.5\nz-up 1.5\n");
  write("mag.script", "sweep 18\n");
  write("errors.toml", kErrors);
  ASSERT_EQ(run(sim("--scenario-file " + path("errors.toml") + " --write-calibration " +
                    path("truth.toml") + " --duration 0.01 --fast"))
                .status,
            0);
  {
    BoardOnPty board(path("accel.toml"), path("pty"), path("sim.log"));
    const CmdResult r = run(ahrs("calibrate accel --serial " + path("pty") + " --script " +
                                 path("accel.script") + " --base " + path("base.toml") + " --out " +
                                 path("cal.toml") + " --misalignment"));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("x-down: refused: this is z-down"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("z-up: taken"), std::string::npos) << r.output;
  }
  fs::remove(path("pty"));
  {
    BoardOnPty board(path("mag.toml"), path("pty"), path("sim.log"));
    const CmdResult r =
        run(ahrs("calibrate mag --serial " + path("pty") + " --script " + path("mag.script") +
                 " --out " + path("cal.toml") + " --write-board"));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("read it back: identical"), std::string::npos) << r.output;
  }
  auto got = load_calibration_file(path("cal.toml"));
  auto truth = load_calibration_file(path("truth.toml"));
  ASSERT_TRUE(got.ok()) << got.error();
  ASSERT_TRUE(truth.ok()) << truth.error();
  const auto null = [](auto mx, auto mn) { return (double(mx) + double(mn)) / 2; };
  const auto span = [](auto mx, auto mn) { return double(mx) - double(mn); };
  // The accel bounds follow from the board's noise: each position is the mean of kAverageS of
  // samples, so max and min each carry sigma / sqrt(N) of noise; null and span are their half sum
  // and difference. Four standard deviations of each, and never below 3 codes (the floor of the
  // codes and the rounding of the file's integers).
  constexpr double kAverageS = 1.5;  // accel.script
  board::SimOptions errors_opt;
  ASSERT_TRUE(board::load_scenario_file(path("errors.toml"), errors_opt).ok());
  const sim::SensorModel errors_model(errors_opt.sensors, errors_opt.rate_hz,
                                      errors_opt.scenario.g_mps2);
  std::array<double, 3> null_bound{}, span_bound{};
  for (std::size_t i = 0; i < 3; ++i) {
    const double sigma_codes =
        errors_model.noise_sigma_v()[i] / errors_opt.sensors.vref_v * 65536.0;
    const double mean_sigma = sigma_codes / std::sqrt(kAverageS * errors_opt.rate_hz);
    null_bound[i] = std::max(3.0, 4 * mean_sigma / std::sqrt(2.0));
    span_bound[i] = std::max(3.0, 4 * mean_sigma * std::sqrt(2.0));
  }
  for (std::size_t i = 0; i < 3; ++i) {
    std::printf(
        "axis %zu: accel null %+.1f codes (bound %.1f), span %+.1f codes (bound %.1f); mag null "
        "%+.1f codes, span %+.3f %% (recovered - truth)\n",
        i,
        null(got->accel_max[i], got->accel_min[i]) - null(truth->accel_max[i], truth->accel_min[i]),
        null_bound[i],
        span(got->accel_max[i], got->accel_min[i]) - span(truth->accel_max[i], truth->accel_min[i]),
        span_bound[i],
        null(got->mag_max[i], got->mag_min[i]) - null(truth->mag_max[i], truth->mag_min[i]),
        100 * (span(got->mag_max[i], got->mag_min[i]) / span(truth->mag_max[i], truth->mag_min[i]) -
               1));
    EXPECT_NEAR(null(got->accel_max[i], got->accel_min[i]),
                null(truth->accel_max[i], truth->accel_min[i]), null_bound[i])
        << i;
    EXPECT_NEAR(span(got->accel_max[i], got->accel_min[i]),
                span(truth->accel_max[i], truth->accel_min[i]), span_bound[i])
        << i;
    EXPECT_NEAR(null(got->mag_max[i], got->mag_min[i]), null(truth->mag_max[i], truth->mag_min[i]),
                40.0)
        << i;
    const double s = span(truth->mag_max[i], truth->mag_min[i]);
    EXPECT_NEAR(span(got->mag_max[i], got->mag_min[i]) / s, 1.0, 0.003) << i;
  }
  auto cal = HostCalibration::from_file(*got);
  auto base = HostCalibration::load(path("base.toml"));
  ASSERT_TRUE(cal.ok() && base.ok());
  const Residual after = residual(*cal, path("errors.toml"));
  const Residual before = residual(*base, path("errors.toml"));
  std::printf(
      "largest error over 300 orientations: accel %.4f m/s^2 (datasheet: %.4f), field "
      "direction %.3f deg (datasheet: %.3f)\n",
      after.accel_mps2, before.accel_mps2, after.mag_deg, before.mag_deg);
  EXPECT_LT(after.accel_mps2, 0.02);
  EXPECT_LT(after.mag_deg, 0.5);
  EXPECT_GT(before.accel_mps2, 0.02);  // the errors matter: the datasheet file misses them
  EXPECT_GT(before.mag_deg, 0.5);

  // A full turn with the same errors, replayed with the guided calibration and with the
  // datasheet one.
  write("turn.toml", std::string("scenario = \"turn\"\n") + kErrors);
  ASSERT_EQ(run(sim("--scenario-file " + path("turn.toml") + " --fast --out " + path("turn.txt") +
                    " --truth " + path("turn_truth.csv")))
                .status,
            0);
  for (const char* which : {"cal.toml", "base.toml"}) {
    const CmdResult r = run(ahrs("replay " + path("turn.txt") + " --calibration " + path(which) +
                                 " --out " + path("turn.csv")));
    ASSERT_EQ(r.status, 0) << r.output;
    const double worst = max_yaw_error_deg(path("turn.csv"), path("turn_truth.csv"));
    std::printf("full turn, %s: largest heading error %.2f deg\n", which, worst);
    if (std::string(which) == "cal.toml") {
      EXPECT_LT(worst, 2.0);
    } else {
      EXPECT_GT(worst, 2.0);  // the bound tells the two apart
    }
  }
}

// Refusals: no terminal and no script; a script with a step it does not know; a still board in
// the guided magnetometer session (coverage below the required half of the sphere).
TEST_F(GuidedCal, Refusals) {
  CmdResult r = run(ahrs("calibrate accel --serial " + path("none") + " --base " +
                         path("base.toml") + " --out " + path("c.toml")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("no terminal to guide the accelerometer calibration on: give --script"),
            std::string::npos)
      << r.output;
  write("bad.script", "x-down\nx-sideways 2\n");
  r = run(ahrs("calibrate accel --serial " + path("none") + " --script " + path("bad.script") +
               " --base " + path("base.toml") + " --out " + path("c.toml")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bad.script:2: \"x-sideways\" is not a step"), std::string::npos)
      << r.output;
  r = run(ahrs("calibrate accel --codes " + path("x.csv") + " --serial " + path("none") +
               " --base " + path("base.toml") + " --out " + path("c.toml")));
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("excludes"), std::string::npos) << r.output;

  write("still.toml", std::string("scenario = \"positions\"\n") + kErrors +
                          "[positions]\nsteps = \"level\"\nlead_in_s = 1\nlead_out_s = 30\n");
  write("mag.script", "sweep 4\n");
  BoardOnPty board(path("still.toml"), path("pty"), path("sim.log"));
  r = run(ahrs("calibrate mag --serial " + path("pty") + " --script " + path("mag.script") +
               " --base " + path("base.toml") + " --out " + path("c.toml")));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("is below the 50 % required"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("c.toml")));
}

// The guided gyro null: a still board, the null of its still period, as the model's zero-rate
// codes (its bias of up to 0.35 deg/s, 57 codes) within 8 codes (0.05 deg/s): the gyro noise of
// about 33 codes per sample averages to about 2.3 codes over the 200 samples (3 sigma: 7).
TEST_F(GuidedCal, GyroNullFromAStillPeriod) {
  write("still.toml", std::string("scenario = \"positions\"\n") + kErrors +
                          "[positions]\nsteps = \"level\"\nlead_in_s = 1\nlead_out_s = 30\n");
  write("gyro.script", "still\n");
  board::SimOptions opt;
  ASSERT_TRUE(board::load_scenario_file(path("still.toml"), opt).ok());
  const sim::SensorModel model(opt.sensors, 100.0, opt.scenario.g_mps2);
  const auto truth = model.nominal_calibration(opt.scenario.field.strength_gauss).gyro_null;
  BoardOnPty board(path("still.toml"), path("pty"), path("sim.log"));
  const CmdResult r =
      run(ahrs("calibrate gyro --serial " + path("pty") + " --script " + path("gyro.script") +
               " --base " + path("base.toml") + " --out " + path("c.toml") + " --write-board"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("read it back: identical"), std::string::npos) << r.output;
  auto f = load_calibration_file(path("c.toml"));
  ASSERT_TRUE(f.ok() && f->gyro_null_codes.has_value());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR((*f->gyro_null_codes)[i], truth[i], 8.0) << i;
}

// The recorded path, `calibrate mag --gpadc` of a board that never moved: the ellipsoid fitted
// to its noise used to be written (spans of about 300 codes); now refused by the coverage.
TEST_F(GuidedCal, RecordedMagOfAStillBoardIsRefused) {
  // The simulator's default board (with the errors above its fit of noise fails on its own).
  ASSERT_EQ(run(sim("--scenario still --duration 20 --fast --out " + path("still.txt"))).status, 0);
  const CmdResult r = run(ahrs("calibrate mag --gpadc " + path("still.txt") + " --base " +
                               path("base.toml") + " --out " + path("c.toml")));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("sphere coverage 0 % (0 of 48 cells) is below the 50 % required"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(path("c.toml")));
}

// `ahrs replay` of a still 1 kHz capture without --rate: the rate comes from the capture's
// status sentence and the start-up null is measured, not refused and replaced by the nominal.
TEST_F(GuidedCal, ReplayOfAStillOneKilohertzCaptureTakesTheRateFromTheStream) {
  // --baud 0: at 115200 baud the line carries only about 140 sentences a second.
  ASSERT_EQ(run(sim("--scenario still --rate 1000 --baud 0 --duration 12 --fast --out " +
                    path("still.txt")))
                .status,
            0);
  const CmdResult r = run(ahrs("replay " + path("still.txt") + " --calibration " +
                               path("base.toml") + " --out " + path("o.csv")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("not still"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("nominal gyro null"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gyro null measured"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace ahrs::cal
