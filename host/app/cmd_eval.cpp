// `ahrs eval --broad DIR [--filter NAME|all]... [--csv OUT] [--jobs N]`: every filter over the
// BROAD trials, BROAD's metric (ahrs/eval/broad_metric.hpp), next to the published figures.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "ahrs/eval/broad.hpp"
#include "ahrs/eval/runner.hpp"
#include "commands.hpp"

namespace ahrs::app {
namespace {

struct EvalOptions {
  std::string broad_dir = "../shared/data/broad";
  std::vector<std::string> filters;
  std::string csv;
  unsigned jobs = 2;
};

/// scores[trial][filter], in the order of the trial paths and of the filters.
using ScoreTable = std::vector<std::vector<eval::TrialScore>>;

[[noreturn]] void fail(int code, const std::string& message) {
  std::fprintf(stderr, "ahrs eval: error: %s\n", message.c_str());
  throw CLI::RuntimeError(code);
}

std::string triple(const eval::RmseDeg& r) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%6.2f /%6.2f /%6.2f", r.total, r.heading, r.inclination);
  return buf;
}

/// The filters to score: the requested ones in order, without repeats; "all" (and none) means
/// every name of eval::filter_names().
std::vector<std::string> chosen_filters(const std::vector<std::string>& requested) {
  const auto all = eval::filter_names();
  std::vector<std::string> out;
  const auto add = [&](std::string_view n) {
    if (std::find(out.begin(), out.end(), n) == out.end()) out.emplace_back(n);
  };
  for (const std::string& f : requested) {
    if (f == "all") {
      for (std::string_view n : all) add(n);
    } else if (std::find(all.begin(), all.end(), f) != all.end()) {
      add(f);
    } else {
      std::string valid = "all";
      for (std::string_view n : all) valid += ", " + std::string(n);
      fail(2, "--filter: unknown filter '" + f + "' (valid: " + valid + ")");
    }
  }
  if (out.empty()) {
    for (std::string_view n : all) add(n);
  }
  return out;
}

/// Loads trial `path` once and scores every filter over it; "" or the error.
std::string score_one_trial(const std::string& path, const std::vector<std::string>& filters,
                            std::vector<eval::TrialScore>& scores, std::size_t& rows) {
  eval::BroadTrial trial;
  std::string err;
  if (!eval::load_broad_trial(path, trial, err).ok()) return err;
  for (const std::string& f : filters) {
    eval::TrialScore s;
    if (!eval::score_trial(trial, f, est::FilterConfig{}, s).ok()) return "filter " + f + " failed";
    scores.push_back(s);
  }
  rows = trial.data.rows.size();
  return {};
}

/// Scores every trial with `jobs` worker threads (each loads a trial once).
ScoreTable score_all(const std::vector<std::string>& paths, const std::vector<std::string>& filters,
                     unsigned jobs) {
  ScoreTable scores(paths.size());
  std::vector<std::string> errors(paths.size());
  std::atomic<std::size_t> next{0};
  std::mutex log_mutex;
  auto worker = [&] {
    for (std::size_t i = next.fetch_add(1); i < paths.size(); i = next.fetch_add(1)) {
      std::size_t rows = 0;
      errors[i] = score_one_trial(paths[i], filters, scores[i], rows);
      if (!errors[i].empty()) continue;
      const std::lock_guard<std::mutex> lock(log_mutex);
      std::fprintf(stderr, "ahrs eval: %s done (%zu rows)\n", scores[i][0].trial.c_str(), rows);
    }
  };
  std::vector<std::thread> threads;
  for (unsigned j = 0; j < std::min<std::size_t>(std::clamp(jobs, 1u, 64u), paths.size()); ++j) {
    threads.emplace_back(worker);
  }
  for (std::thread& t : threads) t.join();
  for (const std::string& e : errors) {
    if (!e.empty()) fail(1, e);
  }
  return scores;
}

/// Plain mean over the trials of each filter's column.
std::vector<eval::RmseDeg> column_means(const ScoreTable& scores, std::size_t n_filters) {
  std::vector<eval::RmseDeg> means;
  for (std::size_t k = 0; k < n_filters; ++k) {
    std::vector<eval::TrialScore> col;
    for (const auto& row : scores) col.push_back(row[k]);
    means.push_back(eval::mean_rmse(col));
  }
  return means;
}

void print_table(const EvalOptions& o, const std::vector<std::string>& filters,
                 const ScoreTable& scores, const std::vector<eval::RmseDeg>& means) {
  std::printf("BROAD evaluation: %zu trials in %s\n", scores.size(), o.broad_dir.c_str());
  std::printf("RMSE in degrees, total / heading / inclination (BROAD metric, sensor-to-ENU)\n\n");
  std::printf("%-44s", "trial");
  for (const std::string& f : filters) std::printf("  %-22s", f.c_str());
  std::printf("\n");
  for (const auto& row : scores) {
    std::printf("%-44s", row[0].trial.c_str());
    for (const eval::TrialScore& s : row) std::printf("  %-22s", triple(s.rmse).c_str());
    std::printf("\n");
  }
  char label[64];
  std::snprintf(label, sizeof label, "mean (%zu trials)", scores.size());
  std::printf("%-44s", label);
  for (const eval::RmseDeg& m : means) std::printf("  %-22s", triple(m).c_str());
  std::printf("\n");
}

void print_notes(const ScoreTable& scores) {
  std::printf("\npublished filters, mean over the same ten trials (BROAD README):\n");
  for (const eval::PublishedResult& p : eval::published_results()) {
    std::printf("  %-42s%s\n", std::string(p.filter).c_str(), triple(p.mean).c_str());
  }
  if (scores.size() != 10) {
    std::printf("note: %zu trials found, the published figures are over ten\n", scores.size());
  }
  std::size_t missing = 0;
  for (const auto& row : scores) {
    for (const auto& s : row) missing += s.missing_est;
  }
  if (missing > 0) {
    std::printf("note: %zu valid ground-truth rows had no estimate (not counted)\n", missing);
  }
  std::printf("\nBROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0\n");
}

void write_csv(const std::string& path, const std::vector<std::string>& filters,
               const ScoreTable& scores, const std::vector<eval::RmseDeg>& means) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) fail(3, path + ": cannot create");
  std::fprintf(f,
               "filter,trial,total_deg,heading_deg,inclination_deg,samples,valid_rows,"
               "missing_estimates\n");
  for (std::size_t k = 0; k < filters.size(); ++k) {
    for (const auto& row : scores) {
      const eval::TrialScore& s = row[k];
      std::fprintf(f, "%s,%s,%.6f,%.6f,%.6f,%zu,%zu,%zu\n", s.filter.c_str(), s.trial.c_str(),
                   s.rmse.total, s.rmse.heading, s.rmse.inclination, s.rmse.samples, s.valid_rows,
                   s.missing_est);
    }
    std::fprintf(f, "%s,mean,%.6f,%.6f,%.6f,%zu,,\n", filters[k].c_str(), means[k].total,
                 means[k].heading, means[k].inclination, means[k].samples);
  }
  for (const eval::PublishedResult& p : eval::published_results()) {
    std::fprintf(f, "%s (published),mean,%.2f,%.2f,%.2f,,,\n", std::string(p.filter).c_str(),
                 p.mean.total, p.mean.heading, p.mean.inclination);
  }
  if (std::fclose(f) != 0) fail(3, path + ": write failed");
}

void run_eval(const EvalOptions& o) {
  const std::vector<std::string> filters = chosen_filters(o.filters);
  std::vector<std::string> paths;
  std::string error;
  if (!eval::list_broad_trials(o.broad_dir, paths, error).ok()) fail(1, error);
  const ScoreTable scores = score_all(paths, filters, o.jobs);
  const std::vector<eval::RmseDeg> means = column_means(scores, filters.size());
  print_table(o, filters, scores, means);
  print_notes(scores);
  if (!o.csv.empty()) write_csv(o.csv, filters, scores, means);
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto opts = std::make_shared<EvalOptions>();
  auto* cmd = app.add_subcommand(
      "eval", "Score filters on the BROAD trials (RMSE total / heading / inclination, degrees)");
  cmd->add_option("--broad", opts->broad_dir,
                  "Directory of BROAD trial files (default ../shared/data/broad, relative to the "
                  "current directory: run from the project root)");
  std::string filter_help = "Filter to score (repeatable): ";
  for (std::string_view n : eval::filter_names()) filter_help += std::string(n) + ", ";
  filter_help += "or all (default all)";
  cmd->add_option("--filter", opts->filters, filter_help);
  cmd->add_option("--csv", opts->csv, "Also write the scores as CSV to this file");
  cmd->add_option("--jobs,-j", opts->jobs, "Trials scored in parallel (default 2)");
  cmd->callback([opts] { run_eval(*opts); });
}

}  // namespace ahrs::app
