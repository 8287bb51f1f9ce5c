// ahrs-board-sim as a process: a still scenario written to a file and to stdout, decoded with
// the common decoder; clean exits on SIGTERM, on a closed pipe and on a closed pty peer.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "../../decoded_text.hpp"
#include "ahrs/gpadc.hpp"
#include "ahrs/sim/scenario.hpp"
#include "ahrs/sim/sensor_model.hpp"

namespace ahrs {
namespace {

struct Proc {
  pid_t pid = -1;
  int out_fd = -1;  // child's stdout (pipe), when captured
  int err_fd = -1;  // child's stderr (pipe)
};

Proc spawn(const std::vector<std::string>& args, bool capture_stdout) {
  int out[2] = {-1, -1}, err[2] = {-1, -1};
  if (capture_stdout) {
    EXPECT_EQ(::pipe2(out, O_CLOEXEC), 0);
  }
  EXPECT_EQ(::pipe2(err, O_CLOEXEC), 0);
  Proc p;
  p.pid = ::fork();
  if (p.pid == 0) {
    if (capture_stdout) ::dup2(out[1], 1);
    ::dup2(err[1], 2);
    std::vector<char*> argv;
    std::string bin = AHRS_BOARD_SIM;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  if (capture_stdout) {
    ::close(out[1]);
    p.out_fd = out[0];
  }
  ::close(err[1]);
  p.err_fd = err[0];
  return p;
}

std::string read_all(int fd) {
  std::string s;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    s.append(buf, static_cast<std::size_t>(n));
  }
  return s;
}

std::string read_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return {};
  std::string s = read_all(fd);
  ::close(fd);
  return s;
}

int wait_exit(pid_t pid, int timeout_s = 30) {
  for (int i = 0; i < timeout_s * 100; ++i) {
    int st = 0;
    if (::waitpid(pid, &st, WNOHANG) == pid)
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return -1;
}

std::string temp_path(const char* name) {
  return ::testing::TempDir() + "/fw_board_" + std::to_string(::getpid()) + "_" + name;
}

using test::decode;
using test::Decoded;

// The still scenario's frames: the configured rate, consecutive counters, all valid, and codes
// matching the sensor model within its noise.
TEST(BoardSim, StillScenarioToFileMatchesTheSensorModel) {
  const std::string out = temp_path("still.txt"), truth = temp_path("truth.csv");
  // 200 Hz of 83-byte frames needs more than 115200 baud: 230400.
  Proc p = spawn({"--scenario", "still", "--rate", "200", "--baud", "230400", "--duration", "10",
                  "--fast", "--out", out, "--truth", truth, "--seed", "7"},
                 false);
  const std::string err = read_all(p.err_fd);
  ASSERT_EQ(wait_exit(p.pid), 0) << err;
  EXPECT_NE(err.find("duration reached"), std::string::npos) << err;

  const std::string text = read_file(out);
  const Decoded d = decode(text);
  EXPECT_EQ(d.counters.rejected_total(), 0u);
  EXPECT_EQ(d.counters.garbage_bytes, 0u);
  ASSERT_EQ(d.frames.size(), 2000u);
  for (std::size_t i = 0; i < d.frames.size(); ++i) {
    ASSERT_TRUE(d.frames[i].has_counter);
    ASSERT_EQ(d.frames[i].counter, static_cast<std::uint16_t>(i)) << "frame " << i;
  }
  // Ticks at t = counter / rate: 0 .. 9.995 s; status at 1 .. 9 s (after tick 200 k).
  ASSERT_EQ(d.status.size(), 9u);
  EXPECT_EQ(d.status.back().sample_rate_hz, 200);
  EXPECT_EQ(d.status.back().samples, 1801u);
  EXPECT_EQ(d.status.back().uart_frames_dropped, 0u);
  EXPECT_EQ(d.status.back().calibration_state, ahrs::CalibrationState::kMissing);

  // Codes against the model: mean over the first second (drift 0.003 deg/s^2 is small there).
  sim::ScenarioConfig sc;
  sc.kind = sim::ScenarioKind::kStill;
  sim::SensorModelConfig mc;
  const sim::SensorModel model(mc, 200, sc.g_mps2);
  const auto expect_v = model.expected_volts(sim::Scenario(sc).at(0.5));
  const auto sigma_v = model.noise_sigma_v();
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    double sum = 0;
    for (std::size_t i = 0; i < 200; ++i) sum += d.frames[i].sample.codes[ch];
    const double mean = sum / 200;
    const double expect = expect_v[ch] / 5.0 * 65536.0 - 0.5;  // floor of noisy codes
    const double sigma_codes = sigma_v[ch] / 5.0 * 65536.0;
    // 5 sigma of the mean, plus the gyro random walk (~0.003 deg/s/sqrt(s) -> <= 3 codes).
    const double tol = 5 * sigma_codes / std::sqrt(200.0) + (ch >= 3 && ch < 6 ? 4.0 : 1.0);
    EXPECT_NEAR(mean, expect, tol) << "channel " << ch;
  }

  // Truth: one row per sample, same counter.
  const std::string csv = read_file(truth);
  EXPECT_EQ(csv.rfind("counter,t,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg\n", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 2001);
  EXPECT_NE(csv.find("\n1999,9.995000,"), std::string::npos);
  std::remove(out.c_str());
  std::remove(truth.c_str());
}

TEST(BoardSim, StdoutPaperFormIsByteForByte) {
  Proc p = spawn({"--scenario", "still", "--duration", "1", "--fast", "--out", "stdout", "--form",
                  "paper", "--no-status"},
                 true);
  const std::string text = read_all(p.out_fd);
  const std::string err = read_all(p.err_fd);
  ASSERT_EQ(wait_exit(p.pid), 0) << err;
  ASSERT_EQ(text.size(), 100 * ahrs::kPaperFrameLength);
  const Decoded d = decode(text);
  EXPECT_EQ(d.frames.size(), 100u);
  EXPECT_EQ(d.counters.rejected_total(), 0u);
  EXPECT_EQ(text.substr(0, 7), "$GPADC,");
  EXPECT_EQ(text[ahrs::kPaperFrameLength - 1], 'N');
}

TEST(BoardSim, ThousandHertzAt115200DropsWholeFramesAndCountsThem) {
  Proc p = spawn(
      {"--scenario", "still", "--rate", "1000", "--duration", "2", "--fast", "--out", "stdout"},
      true);
  const std::string text = read_all(p.out_fd);
  const std::string err = read_all(p.err_fd);
  ASSERT_EQ(wait_exit(p.pid), 0) << err;
  const Decoded d = decode(text);
  EXPECT_EQ(d.counters.rejected_total(), 0u);  // only whole frames on the wire
  // 115200 baud = 11520 bytes/s; an 83-byte frame: about 139 frames/s fit.
  EXPECT_GT(d.frames.size(), 250u);
  EXPECT_LT(d.frames.size(), 300u);
  ASSERT_FALSE(d.status.empty());
  EXPECT_GT(d.status.back().uart_frames_dropped, 800u);
  EXPECT_NE(err.find("frames_dropped "), std::string::npos);
}

TEST(BoardSim, SigtermStopsCleanlyWithCounters) {
  const std::string out = temp_path("rt.txt");
  Proc p = spawn({"--scenario", "cart", "--duration", "0", "--out", out}, false);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ::kill(p.pid, SIGTERM);
  const int rc = wait_exit(p.pid, 5);
  const std::string err = read_all(p.err_fd);
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("stopped (signal)"), std::string::npos) << err;
  // Real-time pacing: about 0.7 s worth of samples, not thousands.
  const std::string text = read_file(out);
  const Decoded d = decode(text);
  EXPECT_GT(d.frames.size(), 30u);
  EXPECT_LT(d.frames.size(), 200u);
  std::remove(out.c_str());
}

TEST(BoardSim, ClosedPipeEndsTheRun) {
  Proc p = spawn({"--scenario", "still", "--duration", "0", "--out", "stdout"}, true);
  char buf[300];
  std::size_t got = 0;
  while (got < sizeof buf) {
    const ssize_t n = ::read(p.out_fd, buf + got, sizeof buf - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  EXPECT_EQ(got, sizeof buf);
  ::close(p.out_fd);  // the reader goes away
  const int rc = wait_exit(p.pid, 10);
  const std::string err = read_all(p.err_fd);
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("output closed"), std::string::npos) << err;
}

TEST(BoardSim, PtyPeerClosingEndsTheRun) {
  Proc p = spawn({"--scenario", "still", "--duration", "0", "--out", "pty"}, false);
  // First stderr line: "pty: /dev/pts/N".
  std::string first;
  char c;
  while (::read(p.err_fd, &c, 1) == 1 && c != '\n') first += c;
  ASSERT_EQ(first.rfind("pty: ", 0), 0u) << first;
  const std::string path = first.substr(5);
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(fd, 0) << path;
  std::string got;
  for (int i = 0; i < 200 && got.size() < 500; ++i) {
    pollfd pf{fd, POLLIN, 0};
    if (::poll(&pf, 1, 20) > 0) {
      char buf[256];
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n > 0) got.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  EXPECT_NE(got.find("$GPADC,"), std::string::npos);
  const int rc = wait_exit(p.pid, 10);
  const std::string err = read_all(p.err_fd);
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("pty peer closed"), std::string::npos) << err;
}

TEST(BoardSim, LinkNamesThePtyAndGoesAtExit) {
  const std::string link = temp_path("ttyBOARD");
  const std::string regular = temp_path("not-a-link");
  {
    std::FILE* f = std::fopen(regular.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fclose(f);
  }
  ::unlink(link.c_str());
  // A stale link (a board killed earlier) is replaced.
  ASSERT_EQ(::symlink("/dev/pts/no-such-pty", link.c_str()), 0);
  Proc p = spawn({"--scenario", "still", "--duration", "0", "--out", "pty", "--link", link}, false);
  std::string first;
  char c;
  while (::read(p.err_fd, &c, 1) == 1 && c != '\n') first += c;
  ASSERT_EQ(first.rfind("pty: ", 0), 0u) << first;
  const std::string pty = first.substr(5);
  char target[256] = {};
  ASSERT_GT(::readlink(link.c_str(), target, sizeof target - 1), 0);
  EXPECT_EQ(std::string(target), pty);
  // Frames arrive through the link.
  const int fd = ::open(link.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(fd, 0) << link;
  std::string got;
  for (int i = 0; i < 200 && got.find("$GPADC,") == std::string::npos; ++i) {
    pollfd pf{fd, POLLIN, 0};
    if (::poll(&pf, 1, 20) > 0) {
      char buf[256];
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n > 0) got.append(buf, static_cast<std::size_t>(n));
    }
  }
  EXPECT_NE(got.find("$GPADC,"), std::string::npos);
  ::kill(p.pid, SIGTERM);
  EXPECT_EQ(wait_exit(p.pid, 10), 0) << read_all(p.err_fd);
  ::close(fd);
  struct stat st {};
  EXPECT_NE(::lstat(link.c_str(), &st), 0) << "the link outlived the board";

  // Something that is not a symlink is never replaced: a clear error, exit 1.
  Proc q =
      spawn({"--scenario", "still", "--duration", "0", "--out", "pty", "--link", regular}, false);
  const int rc = wait_exit(q.pid, 10);
  const std::string err = read_all(q.err_fd);
  EXPECT_NE(rc, 0);
  EXPECT_NE(err.find("not a symlink"), std::string::npos) << err;
  ASSERT_EQ(::lstat(regular.c_str(), &st), 0);
  EXPECT_TRUE(S_ISREG(st.st_mode));
  std::remove(regular.c_str());
}

TEST(BoardSim, FaultInjectionShowsInTheStatus) {
  Proc p = spawn({"--scenario", "still", "--duration", "3", "--fast", "--out", "stdout", "--fault",
                  "miso-high:1@1.0"},
                 true);
  const std::string text = read_all(p.out_fd);
  const std::string err = read_all(p.err_fd);
  ASSERT_EQ(wait_exit(p.pid), 0) << err;
  const Decoded d = decode(text);
  EXPECT_EQ(d.frames.size(), 100u);             // ticks 0..99 (t < 1.0 s) before the fault
  ASSERT_EQ(d.status.size(), 2u);               // at 1 s and 2 s
  EXPECT_EQ(d.status.back().spi_faults, 101u);  // ticks 100..200
}

TEST(BoardSim, WritesCalibrationAndExits) {
  const std::string cal = temp_path("cal.toml");
  Proc p = spawn({"--write-calibration", cal}, false);
  const std::string err = read_all(p.err_fd);
  ASSERT_EQ(wait_exit(p.pid), 0) << err;
  const std::string text = read_file(cal);
  EXPECT_NE(text.find("version = 1"), std::string::npos);
  EXPECT_NE(text.find("[mounting]"), std::string::npos);
  std::remove(cal.c_str());
}

TEST(BoardSim, BadArgumentsAreRefused) {
  for (const std::vector<std::string>& a : {std::vector<std::string>{"--rate", "0"},
                                            {"--rate", "2000"},
                                            {"--scenario", "moon"},
                                            {"--can-base-id", "0x7FF"},
                                            {"--fault", "dead:12"},
                                            {"--scenario-file", "/nonexistent.toml"}}) {
    Proc p = spawn(a, false);
    const std::string err = read_all(p.err_fd);
    EXPECT_NE(wait_exit(p.pid), 0) << a[0] << " " << a[1] << ": " << err;
  }
}

}  // namespace
}  // namespace ahrs
