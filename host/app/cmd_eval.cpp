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

#include "ahrs/est/filters.hpp"
#include "ahrs/eval/broad.hpp"
#include "commands.hpp"

namespace ahrs::app {
namespace {

struct EvalOptions {
  std::string broad_dir = "../shared/data/broad";
  std::vector<std::string> filters;
  std::string csv;
  unsigned jobs = 2;
};

[[noreturn]] void fail(int code, const std::string& message) {
  std::fprintf(stderr, "ahrs eval: error: %s\n", message.c_str());
  throw CLI::RuntimeError(code);
}

std::string triple(const eval::RmseDeg& r) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%6.2f /%6.2f /%6.2f", r.total, r.heading, r.inclination);
  return buf;
}

void run_eval(const EvalOptions& o) {
  // Filters: default all, in the order default, paper, gyro.
  std::vector<std::string> filters;
  const auto all = est::AnyFilter::names();
  for (const std::string& f : o.filters) {
    if (f == "all") {
      for (std::string_view n : all) filters.emplace_back(n);
      continue;
    }
    if (std::find(all.begin(), all.end(), f) == all.end()) {
      std::string valid = "all";
      for (std::string_view n : all) valid += ", " + std::string(n);
      fail(2, "--filter: unknown filter '" + f + "' (valid: " + valid + ")");
    }
    filters.push_back(f);
  }
  if (filters.empty()) {
    for (std::string_view n : all) filters.emplace_back(n);
  }
  // Duplicates would only repeat work.
  std::vector<std::string> unique;
  for (const std::string& f : filters) {
    if (std::find(unique.begin(), unique.end(), f) == unique.end()) unique.push_back(f);
  }
  filters = unique;

  std::vector<std::string> paths;
  std::string error;
  if (!eval::list_broad_trials(o.broad_dir, paths, error).ok()) fail(1, error);

  // scores[trial][filter]; each worker loads a trial once and runs every filter over it.
  std::vector<std::vector<eval::TrialScore>> scores(paths.size());
  std::vector<std::string> errors(paths.size());
  std::atomic<std::size_t> next{0};
  std::mutex log_mutex;
  auto worker = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= paths.size()) return;
      eval::BroadTrial trial;
      std::string err;
      if (!eval::load_broad_trial(paths[i], trial, err).ok()) {
        errors[i] = err;
        continue;
      }
      for (const std::string& f : filters) {
        eval::TrialScore s;
        if (!eval::score_trial(trial, f, est::FilterConfig{}, s).ok()) {
          errors[i] = "filter " + f + " failed";
          break;
        }
        scores[i].push_back(s);
      }
      std::lock_guard<std::mutex> lock(log_mutex);
      std::fprintf(stderr, "ahrs eval: %s done (%zu rows)\n", trial.name.c_str(),
                   trial.data.rows.size());
    }
  };
  const unsigned jobs = std::clamp(o.jobs, 1u, 64u);
  std::vector<std::thread> threads;
  for (unsigned j = 0; j < std::min<std::size_t>(jobs, paths.size()); ++j)
    threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  for (const std::string& e : errors) {
    if (!e.empty()) fail(1, e);
  }

  std::printf("BROAD evaluation: %zu trials in %s\n", paths.size(), o.broad_dir.c_str());
  std::printf("RMSE in degrees, total / heading / inclination (BROAD metric, sensor-to-ENU)\n\n");
  std::printf("%-44s", "trial");
  for (const std::string& f : filters) std::printf("  %-22s", f.c_str());
  std::printf("\n");
  for (std::size_t i = 0; i < paths.size(); ++i) {
    std::printf("%-44s", scores[i].empty() ? "?" : scores[i][0].trial.c_str());
    for (const eval::TrialScore& s : scores[i]) std::printf("  %-22s", triple(s.rmse).c_str());
    std::printf("\n");
  }
  std::vector<eval::RmseDeg> means;
  for (std::size_t k = 0; k < filters.size(); ++k) {
    std::vector<eval::TrialScore> col;
    for (const auto& row : scores) col.push_back(row[k]);
    means.push_back(eval::mean_rmse(col));
  }
  char label[64];
  std::snprintf(label, sizeof label, "mean (%zu trials)", paths.size());
  std::printf("%-44s", label);
  for (const eval::RmseDeg& m : means) std::printf("  %-22s", triple(m).c_str());
  std::printf("\n\npublished filters, mean over the same ten trials (BROAD README):\n");
  for (const eval::PublishedResult& p : eval::published_results()) {
    std::printf("  %-42s%s\n", std::string(p.filter).c_str(), triple(p.mean).c_str());
  }
  if (paths.size() != 10) {
    std::printf("note: %zu trials found, the published figures are over ten\n", paths.size());
  }
  std::size_t missing = 0;
  for (const auto& row : scores) {
    for (const auto& s : row) missing += s.missing_est;
  }
  if (missing > 0) {
    std::printf("note: %zu valid ground-truth rows had no estimate (not counted)\n", missing);
  }
  std::printf("\nBROAD: Laidig, Caruso, Cereatti, Seel, Data 6(7):72, 2021, CC BY 4.0\n");

  if (!o.csv.empty()) {
    std::FILE* f = std::fopen(o.csv.c_str(), "w");
    if (f == nullptr) fail(3, o.csv + ": cannot create");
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
    if (std::fclose(f) != 0) fail(3, o.csv + ": write failed");
  }
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto opts = std::make_shared<EvalOptions>();
  auto* cmd = app.add_subcommand(
      "eval", "Score filters on the BROAD trials (RMSE total / heading / inclination, degrees)");
  cmd->add_option("--broad", opts->broad_dir,
                  "Directory of BROAD trial files (default ../shared/data/broad, relative to the "
                  "current directory: run from the project root)");
  cmd->add_option("--filter", opts->filters,
                  "Filter to score (repeatable): mekf, paper, gyro or all (default all)");
  cmd->add_option("--csv", opts->csv, "Also write the scores as CSV to this file");
  cmd->add_option("--jobs,-j", opts->jobs, "Trials scored in parallel (default 2)");
  cmd->callback([opts] { run_eval(*opts); });
}

}  // namespace ahrs::app
