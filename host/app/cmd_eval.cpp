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
#include "ahrs/host/output_file.hpp"
#include "commands.hpp"

namespace ahrs::app {
namespace {

struct EvalOptions {
  std::string broad_dir = "../shared/data/broad";
  std::vector<std::string> filters;
  std::string csv;
  unsigned jobs = 2;
};

constexpr Failure fail{"eval"};

std::string triple(const eval::RmseDeg& r) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%6.2f /%6.2f /%6.2f", r.total, r.heading, r.inclination);
  return buf;
}

// The filters to score, each once, in the order given; "all" or none given: every name of
// eval::filter_names() (the offline smoother included).
std::vector<std::string> selected_filters(const std::vector<std::string>& given) {
  constexpr std::string_view kAll[] = {"all"};
  const auto all = eval::filter_names();
  std::vector<std::string> filters;
  auto add = [&](std::string_view f) {
    if (std::find(filters.begin(), filters.end(), f) == filters.end()) filters.emplace_back(f);
  };
  for (const std::string& f : given) {
    require_filter_name(fail, "--filter", f, FilterSet::kWithOffline, kAll);
    if (f != "all") {
      add(f);
      continue;
    }
    for (std::string_view n : all) add(n);
  }
  if (filters.empty()) {
    for (std::string_view n : all) add(n);
  }
  return filters;
}

// scores[trial][filter]: `jobs` workers each load a trial once and run every filter over it.
using ScoreTable = std::vector<std::vector<eval::TrialScore>>;
ScoreTable score_trials(const std::vector<std::string>& paths,
                        const std::vector<std::string>& filters, unsigned jobs) {
  ScoreTable scores(paths.size());
  std::vector<std::string> errors(paths.size());
  std::atomic<std::size_t> next{0};
  std::mutex log_mutex;
  auto worker = [&] {
    for (std::size_t i = next.fetch_add(1); i < paths.size(); i = next.fetch_add(1)) {
      auto trial = eval::load_broad_trial(paths[i]);
      if (!trial) {
        errors[i] = trial.message();
        continue;
      }
      for (const std::string& f : filters) {
        auto s = eval::score_trial(*trial, f, est::FilterConfig{});
        if (!s) {
          errors[i] = "filter " + f + " failed: " + s.message();
          break;
        }
        scores[i].push_back(*s);
      }
      std::lock_guard<std::mutex> lock(log_mutex);
      std::fprintf(stderr, "ahrs eval: %s done (%zu rows)\n", trial->name.c_str(),
                   trial->data.rows.size());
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

// The mean over the trials, one per filter.
std::vector<eval::RmseDeg> filter_means(const ScoreTable& scores, std::size_t n_filters) {
  std::vector<eval::RmseDeg> means;
  for (std::size_t k = 0; k < n_filters; ++k) {
    std::vector<eval::TrialScore> col;
    for (const auto& row : scores) col.push_back(row[k]);
    means.push_back(eval::mean_rmse(col));
  }
  return means;
}

// The table on stdout: a row per trial and the means.
void print_table(const EvalOptions& o, const std::vector<std::string>& filters,
                 const ScoreTable& scores, const std::vector<eval::RmseDeg>& means) {
  std::printf("BROAD evaluation: %zu trials in %s\n", scores.size(), o.broad_dir.c_str());
  std::printf("RMSE in degrees, total / heading / inclination (BROAD metric, sensor-to-ENU)\n\n");
  std::printf("%-44s", "trial");
  for (const std::string& f : filters) std::printf("  %-22s", f.c_str());
  std::printf("\n");
  for (const auto& row : scores) {
    std::printf("%-44s", row.empty() ? "?" : row[0].trial.c_str());
    for (const eval::TrialScore& s : row) std::printf("  %-22s", triple(s.rmse).c_str());
    std::printf("\n");
  }
  char label[64];
  std::snprintf(label, sizeof label, "mean (%zu trials)", scores.size());
  std::printf("%-44s", label);
  for (const eval::RmseDeg& m : means) std::printf("  %-22s", triple(m).c_str());
  std::printf("\n");
}

// The published figures and notes, after the table.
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

/// printf onto the end of `out`.
template <typename... Args>
void appendf(std::string& out, const char* fmt, Args... args) {
  char buf[512];
  const int n = std::snprintf(buf, sizeof buf, fmt, args...);
  if (n > 0) out.append(buf, std::min<std::size_t>(static_cast<std::size_t>(n), sizeof buf - 1));
}

// --csv: a row per filter and trial, a mean row per filter, the published means. Written beside
// the target and renamed into place (host::OutputFile): a failure leaves an old file as it was.
void write_scores_csv(const std::string& path, const std::vector<std::string>& filters,
                      const ScoreTable& scores, const std::vector<eval::RmseDeg>& means) {
  std::string text =
      "filter,trial,total_deg,heading_deg,inclination_deg,samples,valid_rows,"
      "missing_estimates\n";
  for (std::size_t k = 0; k < filters.size(); ++k) {
    for (const auto& row : scores) {
      const eval::TrialScore& s = row[k];
      appendf(text, "%s,%s,%.6f,%.6f,%.6f,%zu,%zu,%zu\n", s.filter.c_str(), s.trial.c_str(),
              s.rmse.total, s.rmse.heading, s.rmse.inclination, s.rmse.samples, s.valid_rows,
              s.missing_est);
    }
    appendf(text, "%s,mean,%.6f,%.6f,%.6f,%zu,,\n", filters[k].c_str(), means[k].total,
            means[k].heading, means[k].inclination, means[k].samples);
  }
  for (const eval::PublishedResult& p : eval::published_results()) {
    appendf(text, "%s (published),mean,%.2f,%.2f,%.2f,,,\n", std::string(p.filter).c_str(),
            p.mean.total, p.mean.heading, p.mean.inclination);
  }
  host::OutputFile f;
  if (auto s = f.open(path, host::WriteMode::kReplace); !s) fail(3, s.error());
  if (auto s = f.write(text); !s) fail(3, s.error());
  if (auto s = f.commit(); !s) fail(3, s.error());
}

void run_eval(const EvalOptions& o) {
  const std::vector<std::string> filters = selected_filters(o.filters);
  auto paths = eval::list_broad_trials(o.broad_dir);
  if (!paths) fail(1, paths.error());
  std::vector<host::FileUse> files = {{"--csv", o.csv, true}};
  for (const auto& p : *paths) files.push_back({"the trial", std::string(p), false});
  if (auto s = host::check_distinct_files(files); !s) fail(2, s.error());
  const ScoreTable scores = score_trials(*paths, filters, o.jobs);
  const std::vector<eval::RmseDeg> means = filter_means(scores, filters.size());
  print_table(o, filters, scores, means);
  print_notes(scores);
  if (!o.csv.empty()) write_scores_csv(o.csv, filters, scores, means);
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
