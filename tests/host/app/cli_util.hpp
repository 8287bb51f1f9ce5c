// Helpers of the `ahrs` command-line tests: a directory per test process, files in and out, a
// command line run through the shell with its exit code and output, and the simulated board on a
// pty. AHRS_BIN and BOARD_SIM are the programs under test (compile definitions).
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace ahrs_cli_test {

inline const std::string kAhrs = AHRS_BIN;
inline const std::string kSim = BOARD_SIM;

inline std::string dir() {
  static const std::string d = [] {
    // One directory per process: CTest runs the tests of a binary as parallel processes, and
    // they must not share cmd.out / cmd.err.
    std::string p =
        std::string(::testing::TempDir()) + "/ahrs-cli-test-" + std::to_string(::getpid());
    std::string cmd = "mkdir -p '" + p + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    return p;
  }();
  return d;
}

inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

inline void spit(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

struct Result {
  int code = -1;
  std::string out;
  std::string err;
};

/// Runs a shell command line; stdout and stderr captured in files.
inline Result run(const std::string& args) {
  const std::string out = dir() + "/cmd.out", err = dir() + "/cmd.err";
  const std::string cmd = args + " >'" + out + "' 2>'" + err + "' </dev/null";
  const int st = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

/// The simulated board's nominal calibration file (written once per process).
inline std::string calibration() {
  const std::string p = dir() + "/board.toml";
  static bool done = false;
  if (!done) {
    EXPECT_EQ(run("'" + kSim + "' --write-calibration '" + p + "'").code, 0);
    done = true;
  }
  return p;
}

/// Starts a process with stderr to a file (stdout to /dev/null); returns its pid.
inline pid_t spawn(const std::vector<std::string>& argv, const std::string& err_path) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

inline int wait_exit(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/// The pty the simulated board (started with --out pty, stderr to `sim_err`) announces; "" if
/// it does not within 4 s.
inline std::string wait_for_pty(const std::string& sim_err) {
  for (int i = 0; i < 200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::string e = slurp(sim_err);
    const auto at = e.find("pty: ");
    if (at != std::string::npos && e.find('\n', at) != std::string::npos) {
      return e.substr(at + 5, e.find('\n', at) - at - 5);
    }
  }
  return "";
}

}  // namespace ahrs_cli_test
