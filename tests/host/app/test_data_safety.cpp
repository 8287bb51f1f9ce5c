// Nothing a user has is lost (issue 12, "Data loss"): no command writes over one of its inputs or
// another of its outputs under any spelling of the path; a failed command leaves an existing
// output file as it was and no partial or temporary file; a full disk or /dev/full is an error
// with exit code 3 for every output, including the live ones (record, run --out, run --record).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "cli_util.hpp"

namespace {

using namespace ahrs_cli_test;  // NOLINT(google-build-using-namespace): the test helpers
namespace fs = std::filesystem;

/// A fresh directory for one test.
std::string case_dir(const std::string& name) {
  const std::string d = dir() + "/" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// Every file in `d` (names), to see that no temporary file is left.
std::vector<std::string> listing(const std::string& d) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(d)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

/// A still IMU CSV of `rows` rows at 100 Hz.
std::string imu_csv(std::size_t rows) {
  std::string s = "t,ax,ay,az,gx,gy,gz\n";
  for (std::size_t i = 0; i < rows; ++i) {
    s += std::to_string(static_cast<double>(i) * 0.01) + ",0,0,9.81,0.001,0,0\n";
  }
  return s;
}

/// A plain byte capture of the simulated board, 10 s at 100 Hz.
std::string capture(const std::string& d) {
  const std::string p = d + "/flight.bin";
  const Result r = run("'" + kSim + "' --scenario cart --rate 100 --fast --duration 10 --seed 5 " +
                       "--out '" + p + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  return p;
}

std::string q(const std::string& s) { return "'" + s + "'"; }

TEST(DataSafety, EstimateRefusesToWriteOverItsInputUnderAnySpelling) {
  const std::string d = case_dir("est-same");
  const std::string in = d + "/x.csv";
  spit(in, imu_csv(500));
  const std::string original = slurp(in);
  fs::create_hard_link(in, d + "/hard.csv");
  fs::create_symlink("x.csv", d + "/soft.csv");
  for (const std::string& out :
       {in, d + "/./x.csv", d + "/../" + fs::path(d).filename().string() + "/x.csv",
        d + "/hard.csv", d + "/soft.csv"}) {
    const Result r = run(q(kAhrs) + " estimate --imu-csv " + q(in) + " --out " + q(out));
    EXPECT_EQ(r.code, 2) << out << "\n" << r.err;
    EXPECT_NE(r.err.find("is the same file as --imu-csv"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(in), original) << out;
  }
  // stdout redirected onto the input.
  const Result r =
      run(q(kAhrs) + " estimate --imu-csv " + q(in) + " --out /dev/stdout 1<>" + q(in) + " #");
  EXPECT_EQ(slurp(in), original);
  EXPECT_EQ(r.code, 2);
}

TEST(DataSafety, ReplayAndRunRefuseAnOutputThatIsAnInputOrTheOtherOutput) {
  const std::string d = case_dir("session-same");
  const std::string log = capture(d), cal = calibration();
  const std::string log_text = slurp(log), cal_text = slurp(cal);
  const std::string cfg = d + "/ahrs.toml";
  spit(cfg, "[calibration]\nfile = \"" + cal + "\"\n");
  const std::string cfg_text = slurp(cfg);
  struct Case {
    std::string args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"replay " + q(log) + " --calibration " + q(cal) + " --out " + q(d + "/./flight.bin"),
       "--out " + d + "/./flight.bin: is the same file as the log"},
      {"replay " + q(log) + " --calibration " + q(cal) + " --out " + q(cal), "--calibration"},
      {"replay " + q(log) + " --config " + q(cfg) + " --out " + q(cfg), "--config"},
      {"run --serial /dev/nonexistent-ahrs --calibration " + q(cal) + " --record " +
           q(d + "/both.log") + " --out " +
           q(d + "/../" + fs::path(d).filename().string() + "/both.log"),
       "is the same file as --out"},
      {"record --serial /dev/nonexistent-ahrs --config " + q(cfg) + " --to " + q(cal),
       "--to " + cal},
      {"run --serial /dev/nonexistent-ahrs --calibration " + q(cal) + " --record /dev/stdout >" +
           q(d + "/redirected"),
       "--record /dev/stdout: is the same file as --out -"},
  };
  for (const Case& c : cases) {
    const Result r = run(q(kAhrs) + " " + c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(r.out, "") << c.args;  // not even a CSV header
    EXPECT_EQ(r.err.find("no such device"), std::string::npos) << "checked first: " << r.err;
  }
  EXPECT_EQ(slurp(log), log_text);
  EXPECT_EQ(slurp(cal), cal_text);
  EXPECT_EQ(slurp(cfg), cfg_text);
  EXPECT_FALSE(fs::exists(d + "/both.log"));
}

TEST(DataSafety, ABadInputLeavesAnExistingOutputAsItWasAndNoOtherFile) {
  const std::string d = case_dir("bad-input");
  const std::string keep = d + "/keep.csv";
  // A bad line 6; a gzip cut in half.
  std::string bad = imu_csv(10);
  bad.insert(bad.find('\n', bad.find("0.04")) + 1, "0.045,zero,0,9.81,0,0,0\n");
  spit(d + "/bad.csv", bad);
  spit(d + "/big.csv", imu_csv(20000));
  ASSERT_EQ(run("gzip -k " + q(d + "/big.csv")).code, 0);
  const std::string gz = slurp(d + "/big.csv.gz");
  spit(d + "/cut.csv.gz", gz.substr(0, gz.size() / 2));
  for (const char* input : {"bad.csv", "cut.csv.gz"}) {
    spit(keep, "precious\n");
    const auto before = listing(d);
    const Result r =
        run(q(kAhrs) + " estimate --imu-csv " + q(d + "/" + input) + " --out " + q(keep));
    EXPECT_EQ(r.code, 1) << input << "\n" << r.err;
    EXPECT_EQ(slurp(keep), "precious\n") << input;
    EXPECT_EQ(listing(d), before) << input;
  }
  // A log cut in half (item 4): an error in replay too, with the same message as estimate's.
  const std::string flight = capture(d);
  ASSERT_EQ(run("gzip " + q(flight)).code, 0);
  const std::string flight_gz = slurp(flight + ".gz");
  spit(d + "/cut.bin.gz", flight_gz.substr(0, flight_gz.size() / 2));
  fs::remove(flight + ".gz");
  {
    spit(keep, "precious\n");
    const auto before = listing(d);
    const Result r = run(q(kAhrs) + " replay " + q(d + "/cut.bin.gz") + " --calibration " +
                         q(calibration()) + " --out " + q(keep));
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("read error after"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("unexpected end of file"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(keep), "precious\n");
    EXPECT_EQ(listing(d), before);
  }
  // replay of a file without frames (item 6): estimate and replay agree, the file is left alone.
  spit(d + "/empty.log", "# ahrs-raw-log v1\n");
  spit(keep, "precious\n");
  const auto before = listing(d);
  const Result r = run(q(kAhrs) + " replay " + q(d + "/empty.log") + " --calibration " +
                       q(calibration()) + " --out " + q(keep));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("no sample frames found"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(keep), "precious\n");
  EXPECT_EQ(listing(d), before);
}

// The plot's PNG is written beside --out and renamed into place: a hard link to the old file
// keeps the old bytes (a write in place would change them), and no temporary file is left.
TEST(DataSafety, PlotRenamesItsPngIntoPlace) {
  const std::string d = case_dir("plot-rename");
  spit(d + "/in.csv", imu_csv(400));
  spit(d + "/p.png", "precious");
  ASSERT_EQ(::link((d + "/p.png").c_str(), (d + "/old.png").c_str()), 0);
  const Result r =
      run(q(kAhrs) + " plot --imu-csv " + q(d + "/in.csv") + " --out " + q(d + "/p.png"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(d + "/p.png").substr(1, 3), "PNG");
  EXPECT_EQ(slurp(d + "/old.png"), "precious");
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(d)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 3u);  // in.csv, p.png, old.png
}

TEST(DataSafety, AFullDiskIsExitCode3AndLeavesTheOldFileAndNoPartialOne) {
  const std::string d = case_dir("full");
  const std::string log = capture(d), cal = calibration();
  spit(d + "/in.csv", imu_csv(20000));
  const std::string keep = d + "/keep.csv";
  // A 16 KiB file size limit stands in for a full disk (SIGXFSZ ignored: writes fail EFBIG).
  const std::string limit = "trap '' XFSZ; ulimit -f 16; ";
  const std::vector<std::string> commands = {
      "estimate --imu-csv " + q(d + "/in.csv") + " --out " + q(keep),
      "replay " + q(log) + " --calibration " + q(cal) + " --out " + q(keep),
  };
  for (const std::string& c : commands) {
    spit(keep, "precious\n");
    const auto before = listing(d);
    const Result r = run(limit + q(kAhrs) + " " + c);
    EXPECT_EQ(r.code, 3) << c << "\n" << r.err;
    EXPECT_NE(r.err.find(keep + ": write failed: File too large"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(keep), "precious\n") << c;
    EXPECT_EQ(listing(d), before) << c;
    const Result full = run(q(kAhrs) + " " + c.substr(0, c.rfind("--out")) + "--out /dev/full");
    EXPECT_EQ(full.code, 3) << c << "\n" << full.err;
    EXPECT_NE(full.err.find("/dev/full: write failed: No space left on device"), std::string::npos)
        << full.err;
  }
}

/// Runs `ahrs ARGS` against the simulated board on a pty for about 3 s; returns its exit code
/// and stderr.
/// `ahrs ARGS --serial PTY` against the simulated board: for 3 s, or for a `board` command (no
/// --duration) against a board with its calibration record in flash.
Result live(const std::string& prefix, const std::string& args, bool board_command = false) {
  const std::string sim_err = dir() + "/live-sim.err";
  std::vector<std::string> sim_args = {kSim,         "--scenario", "cart",  "--rate", "100",
                                       "--duration", "4",          "--out", "pty"};
  if (board_command) sim_args.emplace_back("--cal-in-flash");
  const pid_t sim = spawn(sim_args, sim_err);
  const std::string pty = wait_for_pty(sim_err);
  EXPECT_FALSE(pty.empty()) << slurp(sim_err);
  Result r = run(prefix + q(kAhrs) + " " + args + " --serial " + q(pty) +
                 (board_command ? "" : " --duration 3"));
  (void)wait_exit(sim);
  return r;
}

// `ahrs run` without --rate against a 1 kHz board: the start-up null waits for the board's
// status (its rate), as the replay of the run's record does, so both measure the null from the
// same samples and give the same rows. Before, the live run judged 1 kHz noise at the 100 Hz
// default, refused every start-up and ran on the nominal null, while the replay measured one
// (the one-hour soak's record then replayed to other rows).
TEST(DataSafety, OneKilohertzRunReplaysToTheSameRows) {
  const std::string d = case_dir("khz");
  const std::string cal = calibration();
  const std::string sim_err = d + "/sim.err";
  const pid_t sim = spawn({kSim, "--scenario", "cart", "--rate", "1000", "--baud", "921600",
                           "--duration", "6", "--out", "pty"},
                          sim_err);
  const std::string pty = wait_for_pty(sim_err);
  ASSERT_FALSE(pty.empty()) << slurp(sim_err);
  const Result r =
      run(q(kAhrs) + " run --serial " + q(pty) + " --baud 921600 --calibration " + q(cal) +
          " --duration 5 --record " + q(d + "/rec.log") + " --out " + q(d + "/live.csv"));
  (void)wait_exit(sim);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("gyro null measured"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("not still"), std::string::npos) << r.err;
  const Result p = run(q(kAhrs) + " replay " + q(d + "/rec.log") + " --calibration " + q(cal) +
                       " --out " + q(d + "/replay.csv"));
  EXPECT_EQ(p.code, 0) << p.err;
  const std::string rows = slurp(d + "/live.csv");
  EXPECT_GT(std::count(rows.begin(), rows.end(), '\n'), 1000) << r.err;  // after the null
  EXPECT_TRUE(slurp(d + "/replay.csv") == rows) << "the replay of the record gives other rows";
}

TEST(DataSafety, LiveOutputsReportAWriteErrorAtOnceWithExitCode3) {
  const std::string d = case_dir("live");
  const std::string cal = calibration();
  struct Case {
    std::string prefix, args, says;
  };
  const std::string limit = "trap '' XFSZ; ulimit -f 16; ";
  const std::vector<Case> cases = {
      {"", "record --to /dev/full", "/dev/full: write failed: No space left on device"},
      {limit, "record --to " + q(d + "/rec.log"),
       d + "/rec.log: write failed: File too large (recording stopped after "},
      {"", "run --calibration " + q(cal) + " --out /dev/full", "/dev/full: write failed"},
      {"", "run --calibration " + q(cal) + " --out /dev/null --record /dev/full",
       "/dev/full: write failed"},
  };
  for (const Case& c : cases) {
    const Result r = live(c.prefix, c.args);
    EXPECT_EQ(r.code, 3) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << "\n" << r.err;
  }
  // What the live record holds up to the error stays, cut at a line end at worst.
  const std::string rec = slurp(d + "/rec.log");
  EXPECT_GT(rec.size(), 8000u);
}

/// The rows of the exit-code table in docs/host.md: "command exit" -> its text.
std::map<std::string, std::string> exit_code_table() {
  const std::string doc = slurp(std::string(AHRS_SOURCE_DIR) + "/docs/host.md");
  const std::string from = doc.substr(doc.find("### Exit codes"));
  const std::string table = from.substr(0, from.find("\n\n", from.find("| command |")));
  std::map<std::string, std::string> rows;
  const std::regex row(R"(\| `?([a-z ]+?)`? \| ([0-9-]+) \| ([^\n]*) \|)");
  for (std::sregex_iterator it(table.begin(), table.end(), row), end; it != end; ++it) {
    rows[(*it)[1].str() + " " + (*it)[2].str()] = (*it)[3].str();
  }
  return rows;
}

TEST(DataSafety, EveryRowOfTheExitCodeTableHappens) {
  const std::string d = case_dir("exit-codes");
  const std::string cal = calibration(), log = capture(d);
  spit(d + "/in.csv", imu_csv(400));
  spit(d + "/bad.csv", "t,ax,ay,az,gx,gy,gz\n0,0,0,9.81,0,0,zero\n");
  std::string v2 = slurp(cal);
  v2.replace(v2.find("version = 1"), 11, "version = 2");
  spit(d + "/v2.toml", v2);
  const std::string broad = std::string(AHRS_SOURCE_DIR) + "/../shared/data/broad";
  const std::string est = "estimate --imu-csv " + q(d + "/in.csv");
  const std::string rep = "replay " + q(log) + " --calibration " + q(cal);
  const std::string plot = "plot --imu-csv " + q(d + "/in.csv") + " --out " + q(d + "/p.png");
  struct Case {
    std::string prefix, args;  // prefix: shell text before the program
    bool live = false;         // against the simulated board on a pty
    bool board = false;        // live, a `board` command: the board has a record, no --duration
  };
  // One case per row: "command exit".
  const std::map<std::string, std::vector<Case>> cases = {
      {"every command 0",
       {{"", "version"}, {"", rep + " --out /dev/null"}, {"", est + " --out /dev/null"}}},
      {"every command 105-109",
       {{"", "estimate --imu-csv " + q(d + "/in.csv")}, {"", "replay " + q(log) + " --bogus"}}},
      {"run 1", {{"", "run --serial /dev/nonexistent-ahrs --calibration " + q(cal)}}},
      {"run 2",
       {{"", "run --serial /dev/nonexistent-ahrs"},
        {"", "run --serial /dev/nonexistent-ahrs --calibration " + q(d + "/v2.toml")},
        {"", "run --serial /dev/nonexistent-ahrs --calibration " + q(d + "/bad.csv")},
        {"", "run --serial /dev/nonexistent-ahrs --calibration " + q(cal) + " --http 99999"}}},
      {"run 3", {{"", "run --calibration " + q(cal) + " --out /dev/full", true}}},
      {"record 1", {{"", "record --serial /dev/nonexistent-ahrs --to " + q(d + "/r.log")}}},
      {"record 2", {{"", "record --to " + q(d + "/r.log")}}},
      {"record 3", {{"", "record --to /dev/full", true}}},
      {"replay 1", {{"", "replay /dev/null --calibration " + q(cal) + " --out /dev/null"}}},
      {"replay 2",
       {{"", "replay " + q(log) + " --out /dev/null"},
        {"", rep + " --out " + q(log)},
        {"", rep + " --out /dev/null --http 0"}}},
      {"replay 3", {{"", rep + " --out /dev/full"}}},
      {"estimate 1", {{"", "estimate --imu-csv " + q(d + "/bad.csv") + " --out /dev/null"}}},
      {"estimate 2",
       {{"", est + " --frame up --out /dev/null"}, {"", est + " --out " + q(d + "/in.csv")}}},
      {"estimate 3", {{"", est + " --out /dev/full"}}},
      {"eval 1", {{"", "eval --broad /nonexistent-ahrs"}}},
      {"eval 2", {{"", "eval --broad " + q(broad) + " --filter kalman"}}},
      {"eval 3", {{"", "eval --broad " + q(broad) + " --filter gyro --csv /dev/full"}}},
      {"plot 1", {{"", "plot --imu-csv " + q(d + "/bad.csv") + " --out " + q(d + "/p.png")}}},
      {"plot 2", {{"", plot + " --frame up"}}},
      {"plot 3",
       {{"", plot + " --keep-csv /dev/full/x"},
        {"", "plot --imu-csv " + q(d + "/in.csv") + " --out " + q(d + "/no/such/dir/p.png")}}},
      {"calibrate 1",
       {{"", "calibrate show --cal /nonexistent/cal.toml"},
        {"", "calibrate gyro --serial /dev/nonexistent-ahrs --script /dev/null --base " + q(cal) +
                 " --out " + q(d + "/c.toml")}}},
      {"calibrate 2",
       {{"", "calibrate gyro --out " + q(d + "/c.toml")},
        {"", "calibrate accel --serial /dev/nonexistent-ahrs --base " + q(cal) + " --out " +
                 q(d + "/c.toml") + " < /dev/null"}}},
      {"calibrate 3", {{"", "calibrate record --cal " + q(cal) + " --out /dev/full"}}},
      {"board 1", {{"", "board info --serial /dev/nonexistent-ahrs"}}},
      {"board 2",
       {{"", "board info"},
        {"", "board set --serial /dev/nonexistent-ahrs"},
        {"", "board write-calibration --serial /dev/nonexistent-ahrs --calibration " +
                 q(d + "/v2.toml")}}},
      {"board 3", {{"", "board read-calibration --out /dev/full", true, true}}},
  };
  const auto rows = exit_code_table();
  ASSERT_GT(rows.size(), 20u);
  for (const auto& [row, text] : rows) {
    const auto it = cases.find(row);
    ASSERT_NE(it, cases.end()) << "no case for the row '" << row << "' of docs/host.md";
    const std::string code = row.substr(row.rfind(' ') + 1);
    for (const Case& c : it->second) {
      const Result r =
          c.live ? live(c.prefix, c.args, c.board) : run(c.prefix + q(kAhrs) + " " + c.args);
      if (code.find('-') != std::string::npos) {
        EXPECT_GE(r.code, 105) << c.args << "\n" << r.err;
        EXPECT_LE(r.code, 109) << c.args << "\n" << r.err;
      } else {
        EXPECT_EQ(r.code, std::stoi(code)) << row << ": " << c.args << "\n" << r.err;
      }
      if (r.code != 0 && code.find('-') == std::string::npos) {
        EXPECT_NE(r.err.find("error: "), std::string::npos) << c.args << "\n" << r.err;
      }
    }
  }
  for (const auto& [row, unused] : cases) {
    EXPECT_TRUE(rows.count(row)) << "a case for '" << row << "', which docs/host.md does not have";
  }
}

}  // namespace
