// The `ahrs run|record|replay` commands as a user runs them: every command-line and
// configuration error gives a clear message and a non-zero exit; replay is deterministic; a log
// recorded from ahrs-board-sim during a live run replays to the same attitude as the live run.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ahrs/can_layout.hpp"
#include "ahrs/gpadc.hpp"

#include "cli_util.hpp"

namespace {

using namespace ahrs_cli_test;  // NOLINT(google-build-using-namespace): the test helpers

struct BadCase {
  std::string args;
  std::string must_contain;
};

TEST(AhrsCli, EveryErrorPathGivesAClearMessageAndANonZeroExit) {
  const std::string cal = calibration();
  const std::string bad_cfg = dir() + "/bad.toml";
  spit(bad_cfg, "[input]\nserial = \"/dev/ttyUSB0\"\n[output]\nfromat = \"csv\"\n");
  const std::string bad_cal = dir() + "/bad-cal.toml";
  spit(bad_cal, "version = 1\n[accel]\nmax = [1, 2]\n");
  const std::string garbage = dir() + "/garbage.bin";
  spit(garbage, std::string(5000, 'x'));
  const std::string log = dir() + "/tiny.log";
  spit(log, "# ahrs-raw-log v1\n");

  const std::vector<BadCase> cases = {
      {"run", "no input: give --serial DEV or --can IFACE"},
      {"run --serial /dev/nonexistent-tty-ahrs --calibration " + cal,
       "/dev/nonexistent-tty-ahrs: no such device"},
      {"run --serial /dev/null --calibration " + cal, "not a terminal"},
      {"run --serial /dev/ttyX --can vcan0 --calibration " + cal, "excludes"},
      {"run --serial /dev/ttyX --baud 12345 --calibration " + cal, "unsupported baud rate 12345"},
      {"run --serial /dev/ttyX --baud 50 --calibration " + cal, "--baud"},
      // No --calibration: the board's record is asked for, and the choices are named.
      {"run --serial /dev/ttyX", "no calibration: the board's record cannot be read: /dev/ttyX"},
      {"run --serial /dev/ttyX", "give --calibration FILE"},
      {"run --serial /dev/ttyX", "ahrs board write-calibration --serial /dev/ttyX"},
      {"board info", "--serial DEV"},
      {"board set --serial /dev/ttyX", "nothing to set"},
      {"board set --serial /dev/ttyX --rate 5", "--rate"},
      {"board info --serial /dev/nonexistent-tty-ahrs", "/dev/nonexistent-tty-ahrs"},
      {"board write-calibration --serial /dev/ttyX --calibration " + bad_cal, "accel.max"},
      {"run --serial /dev/ttyX --calibration /nonexistent/cal.toml", "/nonexistent/cal.toml"},
      {"run --serial /dev/ttyX --calibration " + bad_cal, "accel.max"},
      {"run --serial /dev/ttyX --calibration " + cal + " --filter nope", "nope"},
      {"run --serial /dev/ttyX --calibration " + cal + " --frame up", "--frame"},
      {"run --serial /dev/ttyX --calibration " + cal + " --format xml", "--format"},
      {"run --serial /dev/ttyX --calibration " + cal + " --udp host:0", "bad UDP target"},
      {"run --serial /dev/ttyX --calibration " + cal + " --rate 0", "--rate"},
      {"run --serial /dev/ttyX --calibration " + cal + " --bogus", "bogus"},
      {"run --config " + bad_cfg, "output.fromat: unknown key"},
      {"run --config /nonexistent/ahrs.toml", "/nonexistent/ahrs.toml"},
      {"run --can nosuchcan0 --calibration " + cal, "nosuchcan0"},
      {"record --serial /dev/ttyX", "--to"},
      {"record --to " + dir() + "/x.log", "no input"},
      {"replay", "FILE"},
      {"replay /nonexistent/flight.log --calibration " + cal, "/nonexistent/flight.log"},
      {"replay " + garbage + " --calibration " + cal, "no sample frames found"},
      {"replay " + log + " --calibration " + cal, "no sample frames found"},
      {"replay " + log, "no calibration"},
      {"replay " + log + " --calibration " + cal + " --speed 0", "--speed"},
  };
  for (const auto& c : cases) {
    const Result r = run("'" + kAhrs + "' " + c.args);
    EXPECT_NE(r.code, 0) << "ahrs " << c.args;
    EXPECT_NE(r.err.find(c.must_contain), std::string::npos)
        << "ahrs " << c.args << "\nstderr: " << r.err;
  }
}

TEST(AhrsCli, EverySubcommandHasHelp) {
  for (const char* sub : {"run", "record", "replay"}) {
    const Result r = run("'" + kAhrs + "' " + sub + " --help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_NE(r.out.find("--calibration"), std::string::npos) << r.out;
  }
}

// A plain byte capture of the simulated board (its --out FILE writes the UART bytes).
std::string sim_capture(const char* form, const char* name) {
  const std::string p = dir() + "/" + name;
  const Result r =
      run("'" + kSim + "' --scenario cart --rate 100 --fast --duration 30 --seed 7 --form " + form +
          " --out '" + p + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  return p;
}

TEST(AhrsCli, ReplayIsByteIdenticalTwice) {
  const std::string cal = calibration();
  for (const char* form : {"checked", "paper"}) {
    const std::string cap = sim_capture(form, (std::string("cap-") + form + ".bin").c_str());
    for (const char* fmt : {"csv", "jsonl"}) {
      const std::string a = dir() + "/a." + fmt, b = dir() + "/b." + fmt;
      const std::string cmd = "'" + kAhrs + "' replay '" + cap + "' --calibration '" + cal +
                              "' --format " + fmt + " --out ";
      ASSERT_EQ(run(cmd + "'" + a + "'").code, 0);
      const Result rb = run(cmd + "'" + b + "'");
      ASSERT_EQ(rb.code, 0) << rb.err;
      const std::string ta = slurp(a), tb = slurp(b);
      EXPECT_GT(ta.size(), 1000u);
      EXPECT_EQ(ta, tb) << form << " " << fmt;
    }
  }
}

TEST(AhrsCli, CandumpLogReplaysDeterministically) {
  const std::string cal = calibration();
  const std::string path = dir() + "/gen.candump";
  {
    std::ofstream f(path);
    const ahrs::CanLayout layout{};
    for (std::uint16_t c = 0; c < 600; ++c) {
      ahrs::RawSample s;
      for (auto& code : s.codes) code = 32768;
      s[ahrs::Channel::kAccelZ] = 45862;
      s[ahrs::Channel::kMagX] = 25000;
      s[ahrs::Channel::kGyroZ] = static_cast<std::uint16_t>(32768 + (c % 5));
      const long long t_us = 1700000000000000LL + 10000LL * c;
      for (const auto& fr : ahrs::pack_sample(layout, s, c)) {
        char line[96];
        int n = std::snprintf(line, sizeof line, "(%lld.%06lld) vcan0 %03X#", t_us / 1000000,
                              t_us % 1000000, fr.id);
        for (int i = 0; i < fr.dlc; ++i)
          n += std::snprintf(line + n, sizeof line - n, "%02X", fr.data[i]);
        f << line << "\n";
      }
    }
  }
  const std::string cmd =
      "'" + kAhrs + "' replay '" + path + "' --calibration '" + cal + "' --out ";
  const Result a = run(cmd + "'" + dir() + "/can-a.csv'");
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(run(cmd + "'" + dir() + "/can-b.csv'").code, 0);
  const std::string ta = slurp(dir() + "/can-a.csv");
  EXPECT_EQ(ta, slurp(dir() + "/can-b.csv"));
  // 600 sets, 200 of them used for the start-up gyro null (2 s at 100 Hz): 400 rows + header.
  EXPECT_EQ(std::count(ta.begin(), ta.end(), '\n'), 401);
  EXPECT_NE(ta.find(",can\n"), std::string::npos);
}

TEST(AhrsCli, RecordedLiveRunReplaysToTheSameAttitude) {
  const std::string cal = calibration();
  const std::string sim_err = dir() + "/sim.err";
  const pid_t sim = spawn({kSim, "--scenario", "cart", "--rate", "100", "--duration", "9", "--out",
                           "pty", "--seed", "3"},
                          sim_err);
  const std::string pty = wait_for_pty(sim_err);
  ASSERT_FALSE(pty.empty()) << slurp(sim_err);
  const std::string live = dir() + "/live.csv", rec = dir() + "/live.log";
  const std::string run_err = dir() + "/run.err";
  // The host stops before the board: a link lost before the end of --duration is an error.
  const pid_t host = spawn({kAhrs, "run", "--serial", pty, "--calibration", cal, "--record", rec,
                            "--out", live, "--duration", "7", "--status-interval", "2"},
                           run_err);
  EXPECT_EQ(wait_exit(sim), 0) << slurp(sim_err);
  EXPECT_EQ(wait_exit(host), 0) << slurp(run_err);
  const std::string live_text = slurp(live);
  // About 7 s at 100 Hz minus the 2 s still period.
  EXPECT_GT(std::count(live_text.begin(), live_text.end(), '\n'), 400) << slurp(run_err);
  EXPECT_NE(slurp(run_err).find("samples"), std::string::npos);  // the status line

  const Result r = run("'" + kAhrs + "' replay '" + rec + "' --calibration '" + cal + "' --out '" +
                       dir() + "/replayed.csv'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(dir() + "/replayed.csv"), live_text);
}

}  // namespace
