// Exit codes and values that tell the truth (issue 12): every numeric flag has its config key's
// range and refuses NaN; flags that would be ignored are refused; summaries give the time and
// rate of the run (a replay: of the log); `record` says nothing about a gyro null it does not
// need; a link lost before the end of --duration is an error with a final line saying so; a
// failing output prints no CSV header first.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <regex>
#include <span>
#include <string>
#include <variant>

#include "ahrs/can_layout.hpp"
#include "ahrs/io/options.hpp"
#include "ahrs/io/raw_log.hpp"
#include "cli_util.hpp"

namespace {

using namespace ahrs_cli_test;  // NOLINT(google-build-using-namespace): the test helpers

std::string q(const std::string& s) { return "'" + s + "'"; }

TEST(TruthfulExits, EveryNumericFlagRefusesNanAndValuesOutsideItsConfigKeysRange) {
  const std::string cal = calibration();
  int checked = 0;
  for (const ahrs::io::RunOption& o : ahrs::io::run_option_table()) {
    if (o.flag.empty() || (o.commands & ahrs::io::kRunCommand) == 0) continue;
    if (std::holds_alternative<ahrs::io::OptionRef<bool>>(o.binding) ||
        std::holds_alternative<ahrs::io::OptionRef<std::string>>(o.binding) ||
        std::holds_alternative<ahrs::io::ChoiceRef>(o.binding)) {
      continue;
    }
    const std::string flag(o.flag);
    std::vector<std::string> bad = {"nan"};
    if (o.range.hi < 1e300) bad.push_back("1e300");
    if (o.range.lo > -1e300) bad.push_back("-1e300");
    for (const std::string& v : bad) {
      const Result r = run(q(kAhrs) + " run --serial /dev/nonexistent-ahrs --calibration " +
                           q(cal) + " " + flag + " " + v);
      EXPECT_EQ(r.code, 105) << flag << " " << v << "\n" << r.err;
      EXPECT_NE(r.err.find(flag), std::string::npos) << r.err;
    }
    ++checked;
  }
  EXPECT_GE(checked, 5);
  // estimate's --declination-deg has the range of filter.declination_deg.
  spit(dir() + "/still.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,9.81,0,0,0\n0.01,0,0,9.81,0,0,0\n");
  for (const char* v : {"nan", "1e300", "181", "-inf"}) {
    const Result r = run(q(kAhrs) + " estimate --imu-csv " + q(dir() + "/still.csv") +
                         " --out /dev/null --declination-deg " + v);
    EXPECT_EQ(r.code, 105) << v << "\n" << r.err;
    EXPECT_NE(r.err.find("[-180"), std::string::npos) << r.err;
  }
  const Result ok = run(q(kAhrs) + " estimate --imu-csv " + q(dir() + "/still.csv") +
                        " --out /dev/null --declination-deg -12.5");
  EXPECT_EQ(ok.code, 0) << ok.err;
  // --duration -1: refused with a bound a user can read.
  const Result d = run(q(kAhrs) + " record --serial /dev/x --to /dev/null --duration -1");
  EXPECT_EQ(d.code, 105) << d.err;
  EXPECT_LT(d.err.size(), 200u) << d.err;
}

TEST(TruthfulExits, CrOnlyLineEndingsAreLineEnds) {
  std::string rows = "t,ax,ay,az,gx,gy,gz";
  for (int i = 0; i < 300; ++i) rows += "\r" + std::to_string(i * 0.01) + ",0,0,9.81,0,0,0";
  for (const char* eol : {"\r", "\r\n"}) {
    std::string text = rows + "\r";
    if (std::string(eol) == "\r\n") {
      text.clear();
      for (char c : rows + "\r") text += c == '\r' ? std::string("\r\n") : std::string(1, c);
    }
    spit(dir() + "/cr.csv", text);
    const Result r = run(q(kAhrs) + " estimate --imu-csv " + q(dir() + "/cr.csv") + " --out " +
                         q(dir() + "/cr-out.csv"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find(": 300 rows"), std::string::npos) << r.err;
    const std::string out = slurp(dir() + "/cr-out.csv");
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 301);
  }
}

TEST(TruthfulExits, TimeInMillisecondsIsRefusedWithTheReason) {
  std::string ms = "t,ax,ay,az,gx,gy,gz\n", s = ms;
  for (int i = 0; i < 500; ++i) {
    ms += std::to_string(i * 10) + ",0,0,9.81,0,0,0\n";
    s += std::to_string(i * 0.01) + ",0,0,9.81,0,0,0\n";
  }
  spit(dir() + "/ms.csv", ms);
  spit(dir() + "/s.csv", s);
  spit(dir() + "/ms-out.csv", "precious\n");
  const Result r = run(q(kAhrs) + " estimate --imu-csv " + q(dir() + "/ms.csv") + " --out " +
                       q(dir() + "/ms-out.csv"));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("ms.csv:17: the median time step of the first 17 rows is 10 s"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("milliseconds"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir() + "/ms-out.csv"), "precious\n");
  const Result ok =
      run(q(kAhrs) + " estimate --imu-csv " + q(dir() + "/s.csv") + " --out /dev/null");
  EXPECT_EQ(ok.code, 0) << ok.err;
}

TEST(TruthfulExits, TheScenarioFileRefusesNegativeTimesAndMisspelledKeysWithFileLineKey) {
  struct Case {
    std::string toml, says;
  };
  const std::vector<Case> cases = {
      {"scenario = \"still\"\n[still]\nduration_s = -5\n",
       "sc.toml:3: still.duration_s: value -5 out of range"},
      {"scenario = \"cart\"\n[cart]\nlead_in_s = -1\n", "sc.toml:3: cart.lead_in_s: value -1"},
      {"scenario = \"cart\"\n\n[cart]\nradius = 3\n", "sc.toml:4: cart.radius: unknown key"},
  };
  for (const Case& c : cases) {
    spit(dir() + "/sc.toml", c.toml);
    const Result r = run("cd " + q(dir()) + " && timeout -s KILL 20 " + q(kSim) +
                         " --scenario-file sc.toml --fast --out sc.bin");
    EXPECT_NE(r.code, 0) << c.toml;
    EXPECT_NE(r.code, 137) << "ran on: " << c.toml;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
}

TEST(TruthfulExits, TheConfigReferenceInDocsHostMdLoadsAsWritten) {
  const std::string doc = slurp(std::string(AHRS_SOURCE_DIR) + "/docs/host.md");
  const std::string begin = "<!-- config-reference: begin";
  const std::size_t at = doc.find("```toml\n", doc.find(begin));
  ASSERT_NE(at, std::string::npos);
  const std::size_t from = at + 8;
  spit(dir() + "/reference.toml", doc.substr(from, doc.find("```", from) - from));
  // As written it has no input, so `run` stops there (exit 2) and not at a key of the file.
  const Result r = run(q(kAhrs) + " run --config " + q(dir() + "/reference.toml"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("no input: give --serial DEV or --can IFACE"), std::string::npos) << r.err;
  // With the input filled in, the file is complete: the next thing missing is the device.
  const Result dev = run(q(kAhrs) + " run --config " + q(dir() + "/reference.toml") +
                         " --serial /dev/nonexistent-ahrs --calibration " + q(calibration()));
  EXPECT_EQ(dev.code, 1) << dev.err;
  EXPECT_NE(dev.err.find("/dev/nonexistent-ahrs: no such device"), std::string::npos) << dev.err;
}

std::string capture() {
  const std::string p = dir() + "/truth-cap.bin";
  const Result r =
      run(q(kSim) + " --scenario cart --rate 100 --fast --duration 10 --seed 2 --out " + q(p));
  EXPECT_EQ(r.code, 0) << r.err;
  return p;
}

TEST(TruthfulExits, FlagsThatWouldBeIgnoredAreRefused) {
  const std::string cal = calibration(), cap = capture();
  const Result speed =
      run(q(kAhrs) + " replay " + q(cap) + " --calibration " + q(cal) + " --speed 4");
  EXPECT_NE(speed.code, 0);
  EXPECT_NE(speed.err.find("--realtime"), std::string::npos) << speed.err;
  const Result plain =
      run(q(kAhrs) + " replay " + q(cap) + " --calibration " + q(cal) + " --realtime");
  EXPECT_EQ(plain.code, 2) << plain.err;
  EXPECT_NE(plain.err.find("plain bytes"), std::string::npos) << plain.err;
  EXPECT_EQ(plain.out, "");
}

/// "ahrs: 8.0 s | ... | 100.0 Hz" of the summary (its first line after the last status line).
void expect_summary_time_and_rate(const std::string& err, double min_s, double hz) {
  const std::regex line(R"(ahrs: ([0-9.]+) s \| samples [^\n]*\| ([0-9.]+) Hz)");
  std::smatch last;
  for (std::sregex_iterator it(err.begin(), err.end(), line), end; it != end; ++it) last = *it;
  ASSERT_FALSE(last.empty()) << err;
  EXPECT_GE(std::stod(last[1]), min_s) << err;
  EXPECT_NEAR(std::stod(last[2]), hz, 0.1 * hz) << err;
}

TEST(TruthfulExits, AReplaySummaryGivesTheLogsTimeAndRate) {
  const std::string cal = calibration(), cap = capture();
  const Result r =
      run(q(kAhrs) + " replay " + q(cap) + " --calibration " + q(cal) + " --out /dev/null");
  ASSERT_EQ(r.code, 0) << r.err;
  expect_summary_time_and_rate(r.err, 7.0, 100.0);  // 10 s minus the 2 s still start-up
}

TEST(TruthfulExits, LogFormatsAreDetectedFromMoreThanTheFirstLineOrForced) {
  const std::string cal = calibration(), cap = capture();
  // A raw log of the capture, in chunks of 64 bytes 10 ms apart.
  const std::string bytes = slurp(cap);
  {
    ahrs::io::RawLogWriter w;
    ASSERT_TRUE(w.open(dir() + "/det.log", "source=test").ok());
    for (std::size_t i = 0; i < bytes.size(); i += 64) {
      const std::string chunk = bytes.substr(i, 64);
      ASSERT_TRUE(w.write(1700000000000000LL + static_cast<std::int64_t>(i) * 100,
                          std::span<const char>(chunk.data(), chunk.size()))
                      .ok());
    }
    ASSERT_TRUE(w.close().ok());
  }
  const std::string raw = slurp(dir() + "/det.log");
  const std::string body = raw.substr(raw.find('\n') + 1);
  // A candump log: sample sets of the CAN layout.
  std::string can;
  const ahrs::CanLayout layout{};
  for (std::uint16_t c = 0; c < 400; ++c) {
    ahrs::RawSample smp;
    for (auto& code : smp.codes) code = 32768;
    smp[ahrs::Channel::kAccelZ] = 45862;
    const long long t_us = 1700000000000000LL + 10000LL * c;
    for (const auto& fr : ahrs::pack_sample(layout, smp, c)) {
      char line[96];
      int n = std::snprintf(line, sizeof line, "(%lld.%06lld) vcan0 %03X#", t_us / 1000000,
                            t_us % 1000000, fr.id);
      for (int i = 0; i < fr.dlc; ++i)
        n += std::snprintf(line + n, sizeof line - n, "%02X", fr.data[i]);
      can += std::string(line) + "\n";
    }
  }
  struct Case {
    std::string name, text, flags, kind;
  };
  const std::vector<Case> cases = {
      {"raw-no-header.log", body, "", "raw log"},
      {"raw-blank.log", "\n" + body, "", "raw log"},
      {"raw-garbage-first.log", "garbage line\n" + body, "", "raw log"},
      {"can-blank.candump", "\n" + can, "", "candump log"},
      {"can-comment.candump", "# captured on the bench\n" + can, "", "candump log"},
      {"can-malformed.candump", "(17000 vcan0 nonsense\n" + can, "", "candump log"},
      {"forced.candump", "junk\njunk\njunk\n" + can, "--input-format candump", "candump log"},
  };
  for (const Case& c : cases) {
    spit(dir() + "/" + c.name, c.text);
    const Result r = run(q(kAhrs) + " replay " + q(dir() + "/" + c.name) + " --calibration " +
                         q(cal) + " --out /dev/null " + c.flags);
    EXPECT_EQ(r.code, 0) << c.name << "\n" << r.err;
    EXPECT_EQ(r.err.find("no sample frames"), std::string::npos) << c.name << "\n" << r.err;
  }
  // Forcing the wrong format finds nothing: the flag is obeyed.
  const Result wrong = run(q(kAhrs) + " replay " + q(dir() + "/raw-no-header.log") +
                           " --calibration " + q(cal) + " --out /dev/null --input-format candump");
  EXPECT_EQ(wrong.code, 1) << wrong.err;
}

/// The simulated board for `board_s` on a pty; `ahrs ARGS --serial PTY`.
Result live(const std::string& args, const char* board_s) {
  const std::string sim_err = dir() + "/truth-sim.err";
  const pid_t sim =
      spawn({kSim, "--scenario", "cart", "--rate", "100", "--duration", board_s, "--out", "pty"},
            sim_err);
  const std::string pty = wait_for_pty(sim_err);
  EXPECT_FALSE(pty.empty()) << slurp(sim_err);
  Result r = run(q(kAhrs) + " " + args + " --serial " + q(pty));
  (void)wait_exit(sim);
  return r;
}

TEST(TruthfulExits, ALinkLostBeforeTheEndOfDurationIsAnErrorAndTheSummaryCountsTheOutage) {
  const std::string cal = calibration();
  const Result r = live(
      "run --calibration " + q(cal) + " --out /dev/null --status-interval 0 --duration 4.5", "2.5");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("the link was down at the end of the run, for the last"), std::string::npos)
      << r.err;
  // The outage that is still going on is counted: about 2 s without link, not 0.0.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.err, m, std::regex(R"(drop-outs, ([0-9.]+) s without link)")))
      << r.err;
  EXPECT_GT(std::stod(m[1]), 1.0) << r.err;
  // --status-interval 0: the summary still gives the rate (mean over the run, not 0.0 Hz).
  const std::regex hz(R"(\| ([0-9.]+) Hz)");
  ASSERT_TRUE(std::regex_search(r.err, m, hz)) << r.err;
  EXPECT_GT(std::stod(m[1]), 20.0) << r.err;
}

TEST(TruthfulExits, RecordSaysNothingAboutAGyroNull) {
  const Result r = live("record --to /dev/null --duration 2", "3");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("gyro null"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("still start-up"), std::string::npos) << r.err;
}

TEST(TruthfulExits, ARecordingThatCannotBeCreatedPrintsNoCsvHeader) {
  const Result r = live(
      "run --calibration " + q(calibration()) + " --record /nonexistent-ahrs/x.log --duration 2",
      "3");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("/nonexistent-ahrs/x.log: cannot create"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

}  // namespace
