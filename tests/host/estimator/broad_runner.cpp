// est_broad_runner: runs the filters over the BROAD trials and prints BROAD's figures, per trial
// and per fold of the 2-fold split of the ten development trials (docs/evaluation.md).
//   build/<dir>/tests/host/estimator/est_broad_runner [filter...] [key=value...] [fold=A|B|all]
//   build/<dir>/tests/host/estimator/est_broad_runner cv [filter] key=v1,v2,... [key2=...]
//   ... dump=DIR writes each trial's per-sample estimate, error, flags and bias to
//   DIR/<trial>_<f>.csv (every filter, `mekf-smooth` and `mekf-back` too)
// Besides the filters of AnyFilter and `mekf-smooth`, `mekf-back` is the smoother's backward pass
// alone (the trial reversed in time), for studying the smoother.
// key=value overrides FilterConfig fields (for studying sensitivity; the defaults are what counts).
// `cv` runs the 2-fold protocol for a grid of values: for each fold it picks the grid point with
// the lowest mean total RMSE on that fold and reports the other fold's figures with it, so every
// reported figure comes from trials the choice never saw.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "ahrs/est/filter_params.hpp"
#include "ahrs/est/mekf_filter.hpp"
#include "ahrs/est/mekf_smoother.hpp"
#include "broad_data.hpp"

using namespace ahrs::est;

namespace {

/// Sets the FilterConfig field of file key `k` (ahrs/est/filter_params.hpp: the same names and
/// units as [filter.params]); false for an unknown key.
bool set_param(FilterConfig& c, const std::string& k, double v) {
  for (const FilterParam& p : kFilterParams) {
    if (p.key != k) continue;
    if (p.number != nullptr) {
      c.*p.number = v * p.scale;
    } else {
      c.*p.flag = v != 0;
    }
    return true;
  }
  return false;
}

struct Mean {
  double total = 0, heading = 0, inclination = 0;
  int n = 0;
  void add(const sim::BroadErrors& e) {
    total += e.total_deg;
    heading += e.heading_deg;
    inclination += e.inclination_deg;
    ++n;
  }
  [[nodiscard]] Mean mean() const {
    const double k = n > 0 ? 1.0 / n : 0.0;
    return {total * k, heading * k, inclination * k, n};
  }
};

using Trials = std::vector<sim::BroadTrial>;

/// `mekf-back`: the smoother's backward pass alone (a causal mekf over the trial reversed in
/// time, with the configuration of the smoother's backward pass), for studying the smoother.
constexpr const char* kBackward = "mekf-back";

std::vector<Estimate> backward_estimates(const FilterConfig& cfg, const sim::BroadTrial& t) {
  MekfFilter f(MekfSmoother::backward_config(cfg));
  const std::size_t n = t.samples.size();
  std::vector<Estimate> out(n);
  for (std::size_t k = n; k-- > 0;) {
    ImuSample s = t.samples[k];
    s.t_s = -s.t_s;
    s.gyro_radps = -t.samples[k + 1 < n ? k + 1 : k].gyro_radps;
    out[k] = f.update(s);
  }
  return out;
}

/// Every sample's estimate of `filter` on `t` (empty for an unknown filter).
std::vector<Estimate> estimates(const std::string& filter, const FilterConfig& cfg,
                                const sim::BroadTrial& t) {
  if (filter == kBackward) return backward_estimates(cfg, t);
  std::vector<Estimate> out;
  if (filter == MekfSmoother::kName) {
    MekfSmoother sm(cfg);
    for (const auto& s : t.samples) sm.add(s);
    sm.smooth();
    for (std::size_t i = 0; i < sm.size(); ++i) out.push_back(sm.estimate(i));
    return out;
  }
  auto f = AnyFilter::make(filter, cfg);
  if (!f) return out;
  for (const auto& s : t.samples) out.push_back(f->update(s));
  return out;
}

/// Errors of `filter` with `cfg` on every trial (empty for an unknown filter).
std::vector<sim::BroadErrors> score(const std::string& filter, const FilterConfig& cfg,
                                    const Trials& trials) {
  std::vector<sim::BroadErrors> out;
  for (const auto& t : trials) {
    const std::vector<Estimate> est = estimates(filter, cfg, t);
    if (est.empty()) return {};
    std::vector<Eigen::Quaterniond> enu;
    enu.reserve(est.size());
    for (const Estimate& e : est) enu.push_back(ned_to_enu(e.q_nb));
    out.push_back(sim::broad_errors(enu, t));
  }
  return out;
}

Mean fold_mean(const std::vector<sim::BroadErrors>& e, const Trials& trials, char fold) {
  Mean m;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (fold == 0 || sim::broad_fold(trials[i].name) == fold) m.add(e[i]);
  }
  return m.mean();
}

void print_mean(const char* label, const Mean& m) {
  std::printf("  %-44s %7.3f %7.3f %7.3f\n", label, m.total, m.heading, m.inclination);
}

/// Per-sample output of `filter` on each trial: DIR/<trial>_<filter>.csv with t, the
/// sensor-to-ENU estimate, the error split (deg) and the flags.
void dump(const std::string& dir, const std::string& filter, const FilterConfig& cfg,
          const Trials& trials) {
  for (const auto& t : trials) {
    const std::vector<Estimate> est = estimates(filter, cfg, t);
    if (est.empty()) return;
    const std::string path = dir + "/" + t.name + "_" + filter + ".csv";
    std::FILE* out = std::fopen(path.c_str(), "w");
    if (out == nullptr) return;
    std::fprintf(out,
                 "t,qw,qx,qy,qz,heading_err_deg,incl_err_deg,at_rest,mag_disturbed,mag_used,"
                 "accel_rejected,bz_radps,p_heading_deg,bx_radps,by_radps,yaw_err_deg\n");
    for (std::size_t i = 0; i < t.samples.size(); ++i) {
      const Estimate& e = est[i];
      const Eigen::Quaterniond q = ned_to_enu(e.q_nb);
      double h = NAN, incl = NAN, yaw = NAN;  // yaw: the heading error with its sign (ENU, CCW)
      if (t.gt[i].coeffs().allFinite()) {
        const Eigen::Quaterniond d = q * t.gt[i].normalized().conjugate();
        const double w = std::abs(d.w()), z = std::abs(d.z());
        h = 2.0 * std::atan2(z, w) * 180.0 / kPi;
        yaw = 2.0 * std::atan2(d.w() < 0 ? -d.z() : d.z(), w) * 180.0 / kPi;
        incl = 2.0 * std::acos(std::min(1.0, std::hypot(w, z))) * 180.0 / kPi;
      }
      std::fprintf(out, "%.5f,%.8f,%.8f,%.8f,%.8f,%.4f,%.4f,%d,%d,%d,%d,%.6e,%.4f,%.6e,%.6e,%.4f\n",
                   t.samples[i].t_s, q.w(), q.x(), q.y(), q.z(), h, incl, e.flags.at_rest,
                   e.flags.mag_disturbed, e.flags.mag_used, e.flags.accel_rejected,
                   e.gyro_bias_radps.z(), std::sqrt(e.attitude_cov_rad2(2, 2)) * 180.0 / kPi,
                   e.gyro_bias_radps.x(), e.gyro_bias_radps.y(), yaw);
    }
    std::fclose(out);
  }
}

int run_plain(const std::vector<std::string>& filters, const FilterConfig& cfg,
              const Trials& trials) {
  for (const auto& fn : filters) {
    const auto e = score(fn, cfg, trials);
    if (e.empty()) {
      std::fprintf(stderr, "unknown filter %s\n", fn.c_str());
      return 2;
    }
    std::printf("filter %s: RMSE deg total / heading / inclination\n", fn.c_str());
    for (std::size_t i = 0; i < trials.size(); ++i) {
      std::printf("  %-44s %7.2f %7.2f %7.2f  fold %c\n", trials[i].name.c_str(), e[i].total_deg,
                  e[i].heading_deg, e[i].inclination_deg, sim::broad_fold(trials[i].name));
    }
    print_mean("fold A", fold_mean(e, trials, 'A'));
    print_mean("fold B", fold_mean(e, trials, 'B'));
    print_mean("MEAN", fold_mean(e, trials, 0));
  }
  return 0;
}

struct Axis {
  std::string key;
  std::vector<double> values;
};

/// Every combination of the grid's values, as key=value settings on top of `base`.
void for_each_point(const std::vector<Axis>& grid, FilterConfig base, std::size_t k,
                    std::string label,
                    const std::function<void(const FilterConfig&, const std::string&)>& fn) {
  if (k == grid.size()) {
    fn(base, label);
    return;
  }
  for (double v : grid[k].values) {
    FilterConfig c = base;
    set_param(c, grid[k].key, v);
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%s=%g", label.empty() ? "" : " ", grid[k].key.c_str(), v);
    for_each_point(grid, c, k + 1, label + buf, fn);
  }
}

int run_cv(const std::string& filter, const std::vector<Axis>& grid, const FilterConfig& base,
           const Trials& trials) {
  struct Point {
    std::string label;
    Mean a, b;
  };
  std::vector<Point> points;
  for_each_point(grid, base, 0, "", [&](const FilterConfig& c, const std::string& label) {
    const auto e = score(filter, c, trials);
    if (e.empty()) return;
    points.push_back({label, fold_mean(e, trials, 'A'), fold_mean(e, trials, 'B')});
    std::printf("  %-52s A %6.3f %6.3f %6.3f | B %6.3f %6.3f %6.3f\n", label.c_str(),
                points.back().a.total, points.back().a.heading, points.back().a.inclination,
                points.back().b.total, points.back().b.heading, points.back().b.inclination);
  });
  if (points.empty()) return 2;
  const Point* best_a = &points[0];
  const Point* best_b = &points[0];
  for (const Point& p : points) {
    if (p.a.total < best_a->a.total) best_a = &p;
    if (p.b.total < best_b->b.total) best_b = &p;
  }
  std::printf("chosen on A: %s -> held-out B %6.3f %6.3f %6.3f\n", best_a->label.c_str(),
              best_a->b.total, best_a->b.heading, best_a->b.inclination);
  std::printf("chosen on B: %s -> held-out A %6.3f %6.3f %6.3f\n", best_b->label.c_str(),
              best_b->a.total, best_b->a.heading, best_b->a.inclination);
  std::printf("2-fold held-out mean: %6.3f %6.3f %6.3f\n",
              0.5 * (best_a->b.total + best_b->a.total),
              0.5 * (best_a->b.heading + best_b->a.heading),
              0.5 * (best_a->b.inclination + best_b->a.inclination));
  return 0;
}

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> v;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const std::size_t comma = s.find(',', pos);
    v.push_back(std::atof(s.substr(pos, comma - pos).c_str()));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> filters;
  std::vector<Axis> grid;
  FilterConfig cfg;
  char fold = 0;
  bool cv = false;
  std::string dump_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (a == "cv") {
      cv = true;
    } else if (eq == std::string::npos) {
      filters.push_back(a);
    } else if (a.substr(0, eq) == "dump") {
      dump_dir = a.substr(eq + 1);
    } else if (a.substr(0, eq) == "fold") {
      fold = a[eq + 1] == 'a' || a[eq + 1] == 'A'
                 ? 'A'
                 : (a[eq + 1] == 'b' || a[eq + 1] == 'B' ? 'B' : 0);
    } else {
      const std::string key = a.substr(0, eq);
      const auto values = parse_list(a.substr(eq + 1));
      FilterConfig probe;
      if (!set_param(probe, key, values.front())) {
        std::fprintf(stderr, "unknown parameter %s\n", key.c_str());
        return 2;
      }
      if (values.size() > 1 || cv) {
        grid.push_back({key, values});
      } else {
        set_param(cfg, key, values.front());
      }
    }
  }
  if (filters.empty()) {
    if (cv) filters.emplace_back(AnyFilter::kDefaultName);
    for (auto n : AnyFilter::names())
      if (!cv) filters.emplace_back(n);
  }
  Trials trials;
  for (const auto& p : sim::broad_files()) {
    sim::BroadTrial t;
    if (!sim::read_broad(p, t)) continue;
    if (fold == 0 || sim::broad_fold(t.name) == fold) trials.push_back(std::move(t));
  }
  if (trials.empty()) {
    std::fprintf(stderr, "no BROAD trials in %s\n", sim::broad_dir().string().c_str());
    return 1;
  }
  if (cv) return run_cv(filters.front(), grid, cfg, trials);
  if (!grid.empty()) {
    std::fprintf(stderr, "lists of values need `cv`\n");
    return 2;
  }
  if (!dump_dir.empty()) {
    for (const auto& fn : filters) dump(dump_dir, fn, cfg, trials);
  }
  return run_plain(filters, cfg, trials);
}
