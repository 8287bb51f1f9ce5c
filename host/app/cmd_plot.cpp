// `ahrs plot`: roll, pitch and yaw against time like the paper's Fig. 6, as a PNG. Runs the
// filters over an IMU CSV file (default: gyro-only and the default filter), writes their
// `ahrs estimate` outputs to a temporary directory and draws them with scripts/plot_attitude.py
// (/usr/bin/python3 + matplotlib, Agg backend).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "ahrs/est/filters.hpp"
#include "ahrs/eval/imu_csv.hpp"
#include "ahrs/eval/runner.hpp"
#include "ahrs/host/output_file.hpp"
#include "commands.hpp"

extern char** environ;

namespace ahrs::app {
namespace {

namespace fs = std::filesystem;

struct PlotOptions {
  std::string imu_csv;
  std::vector<std::string> filters;
  std::string truth;
  std::string frame = "ned";
  std::string out;
  std::string title;
  std::string script;
  std::string python = "/usr/bin/python3";
  std::string keep_csv;
};

constexpr Failure fail{"plot"};

/// The plotting script: --script, else $AHRS_PLOT_SCRIPT, else share/ahrs/ next to an installed
/// binary, else scripts/plot_attitude.py in the current directory or above the binary (build
/// trees live under the project root).
std::string find_script(const std::string& given) {
  if (!given.empty()) return given;
  if (const char* env = std::getenv("AHRS_PLOT_SCRIPT"); env != nullptr && *env != '\0') {
    return env;
  }
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share/ahrs/plot_attitude.py");
  candidates.push_back(fs::current_path(ec) / "scripts/plot_attitude.py");
  if (!exe.empty()) {
    fs::path dir = exe.parent_path();
    for (int up = 0; up < 6 && dir.has_parent_path() && dir != dir.parent_path(); ++up) {
      dir = dir.parent_path();
      candidates.push_back(dir / "scripts/plot_attitude.py");
    }
  }
  for (const fs::path& p : candidates) {
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  fail(1, "cannot find scripts/plot_attitude.py (give --script PATH or set AHRS_PLOT_SCRIPT)");
}

int run_process(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0], nullptr, nullptr, args.data(), environ);
  if (rc != 0) fail(1, "cannot run " + argv[0] + ": " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) fail(1, std::string("waitpid: ") + std::strerror(errno));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void run_plot(const PlotOptions& o) {
  eval::NavFrame frame{};
  if (!eval::parse_nav_frame(o.frame, frame))
    fail(2, "--frame: '" + o.frame + "' is not ned or enu");
  std::vector<std::string> filters = o.filters;
  if (filters.empty()) filters = {"gyro", std::string(est::AnyFilter::kDefaultName)};
  for (const std::string& f : filters)
    require_filter_name(fail, "--filter", f, FilterSet::kStreaming);
  const std::string script = find_script(o.script);
  const host::FileUse files[] = {
      {"--imu-csv", o.imu_csv, false}, {"--truth", o.truth, false}, {"--out", o.out, true}};
  if (auto s = host::check_distinct_files(files); !s) fail(2, s.error());

  const auto data = eval::read_imu_csv(o.imu_csv);
  if (!data) fail(1, data.error());

  // Estimates go to --keep-csv DIR, or to a temporary directory removed afterwards.
  fs::path dir;
  bool temporary = false;
  if (!o.keep_csv.empty()) {
    dir = o.keep_csv;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) fail(3, o.keep_csv + ": " + ec.message());
  } else {
    std::string tmpl = (fs::temp_directory_path() / "ahrs-plot-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) fail(3, std::string("mkdtemp: ") + std::strerror(errno));
    dir = tmpl;
    temporary = true;
  }
  std::vector<std::string> argv = {o.python, script, "--out", o.out};
  if (!o.truth.empty()) {
    argv.push_back("--truth");
    argv.push_back(o.truth);
  }
  argv.push_back("--title");
  argv.push_back(o.title.empty() ? fs::path(o.imu_csv).filename().string() + " (" + o.frame + ")"
                                 : o.title);
  for (const std::string& f : filters) {
    eval::FilterRunner runner(*est::AnyFilter::make(f), frame);
    const std::string path = (dir / (f + ".csv")).string();
    eval::AttitudeCsvWriter w;
    if (auto s = w.open(path); !s) fail(3, s.error());
    for (const eval::ImuCsvRow& row : data->rows) {
      if (auto s = w.write(runner.step(row)); !s) fail(3, s.error());
    }
    if (auto s = w.close(); !s) fail(3, s.error());
    argv.push_back(path + "=" + f);
  }
  const int rc = run_process(argv);
  if (temporary) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  if (rc == 3) {  // the script's "--out cannot be written"
    fail(3, o.out +
                ": cannot be written (the plot script said why above); an existing file of "
                "that name stays as it was");
  }
  if (rc != 0) fail(1, "plot script failed (exit " + std::to_string(rc) + ")");
}

}  // namespace

void add_plot_command(CLI::App& app) {
  auto opts = std::make_shared<PlotOptions>();
  auto* cmd = app.add_subcommand(
      "plot",
      "Plot roll/pitch/yaw vs time of filters over an IMU CSV file (like the paper's "
      "Fig. 6) to a PNG");
  cmd->add_option("--imu-csv", opts->imu_csv, "Input IMU CSV file (as for `ahrs estimate`)")
      ->required();
  cmd->add_option("--filter", opts->filters, "Filter to plot (repeatable; default gyro and mekf)");
  cmd->add_option("--truth", opts->truth,
                  "Truth CSV: t plus roll_deg/pitch_deg/yaw_deg or qw,qx,qy,qz (a BROAD trial "
                  "file works, with --frame enu)");
  cmd->add_option("--frame", opts->frame, "ned (default) or enu");
  cmd->add_option("--out", opts->out, "PNG file to write")->required();
  cmd->add_option("--title", opts->title, "Figure title (default: input file name)");
  cmd->add_option("--script", opts->script, "Path of scripts/plot_attitude.py");
  cmd->add_option("--python", opts->python, "Python interpreter (default /usr/bin/python3)");
  cmd->add_option("--keep-csv", opts->keep_csv, "Keep the estimate CSVs in this directory");
  cmd->callback([opts] { run_plot(*opts); });
}

}  // namespace ahrs::app
