// est_broad_runner: runs the filters over the BROAD trials and prints BROAD's figures.
//   build/<dir>/tests/host/estimator/est_broad_runner [filter...] [key=value...]
// key=value overrides FilterConfig fields (for studying sensitivity; defaults are what counts).
#include <cstdio>
#include <cstring>
#include <string>

#include "broad_data.hpp"

using namespace ahrs::est;

static bool set_param(FilterConfig& c, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) return false;
  const std::string k = kv.substr(0, eq);
  const double v = std::atof(kv.c_str() + eq + 1);
#define P(name)     \
  if (k == #name) { \
    c.name = v;     \
    return true;    \
  }
  P(gyro_noise_radps_rthz);
  P(paper_roll_pitch_std_rad);
  P(paper_yaw_std_rad);
  P(gyro_bias_rw_radps2_rthz);
  P(gyro_bias_init_std_radps);
  P(accel_std_mps2);
  P(mag_heading_std_rad);
  P(accel_reject_mps2);
  P(gate_sigma);
  P(mag_norm_tol);
  P(mag_dip_tol_rad);
  P(mag_reject_timeout_s);
  P(mag_new_time_s);
  P(mag_ref_tau_s);
  P(update_period_s);
  P(rest_gyro_th_radps);
  P(rest_accel_th_mps2);
  P(rest_min_time_s);
  P(rest_bias_std_radps);
  P(accel_lp_tau_s);
  P(gyro_scale_noise);
  P(accel_bias_gain);
  P(rest_rate_th_radps);
  P(mag_init_time_s);
  P(rest_bias_reopen_std_radps);
#undef P
  if (k == "mag_enabled") {
    c.mag_enabled = v != 0;
    return true;
  }
  if (k == "bias_estimation") {
    c.bias_estimation = v != 0;
    return true;
  }
  if (k == "rest_detection") {
    c.rest_detection = v != 0;
    return true;
  }
  return false;
}

int main(int argc, char** argv) {
  std::vector<std::string> filters;
  FilterConfig cfg;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.find('=') != std::string::npos) {
      if (!set_param(cfg, a)) {
        std::fprintf(stderr, "unknown parameter %s\n", a.c_str());
        return 2;
      }
    } else {
      filters.push_back(a);
    }
  }
  if (filters.empty())
    for (auto n : AnyFilter::names()) filters.emplace_back(n);
  std::vector<sim::BroadTrial> trials;
  for (const auto& p : sim::broad_files()) {
    sim::BroadTrial t;
    if (sim::read_broad(p, t)) trials.push_back(std::move(t));
  }
  if (trials.empty()) {
    std::fprintf(stderr, "no BROAD trials in %s\n", sim::broad_dir().string().c_str());
    return 1;
  }
  for (const auto& fn : filters) {
    std::printf("filter %s: RMSE deg total / heading / inclination\n", fn.c_str());
    double mt = 0, mh = 0, mi = 0;
    for (const auto& t : trials) {
      auto f = AnyFilter::make(fn, cfg);
      if (!f) {
        std::fprintf(stderr, "unknown filter %s\n", fn.c_str());
        return 2;
      }
      const auto e = sim::run_broad(*f, t);
      std::printf("  %-44s %7.2f %7.2f %7.2f\n", t.name.c_str(), e.total_deg, e.heading_deg,
                  e.inclination_deg);
      mt += e.total_deg;
      mh += e.heading_deg;
      mi += e.inclination_deg;
    }
    const double n = static_cast<double>(trials.size());
    std::printf("  %-44s %7.3f %7.3f %7.3f\n", "MEAN", mt / n, mh / n, mi / n);
  }
  return 0;
}
