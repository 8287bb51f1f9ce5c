// The start-up gyro null (see startup_null.hpp).
#include "ahrs/io/startup_null.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ahrs::io {
namespace {

// Samples averaged into one estimator input: the stillness bounds are for 100 Hz data.
std::uint32_t null_block(double rate_hz) {
  return static_cast<std::uint32_t>(std::max(1.0, std::round(rate_hz / 100.0)));
}

ahrs::GyroNullConfig estimator_config(const StartupNullConfig& c, double rate_hz) {
  ahrs::GyroNullConfig g;
  const double n = std::clamp(std::round(c.still_s * rate_hz / null_block(rate_hz)), 1.0,
                              static_cast<double>(ahrs::GyroNullConfig::kMaxSamples));
  g.samples = static_cast<std::uint32_t>(n);
  g.max_peak_to_peak_codes = c.still_max_p2p_codes;
  g.max_variance_codes2 = c.still_max_variance_codes2;
  return g;
}

}  // namespace

std::string_view to_string(NullState s) {
  switch (s) {
    case NullState::kFromFile:
      return "from calibration file";
    case NullState::kCollecting:
      return "measuring (keep the board still)";
    case NullState::kMeasured:
      return "measured at start-up";
    case NullState::kNominal:
      return "NOMINAL (no still start-up; output flagged)";
  }
  return "unknown";
}

StartupNull::StartupNull(const StartupNullConfig& config, double rate_hz, bool needed)
    : cfg_(config),
      rate_hz_(rate_hz),
      estimator_(estimator_config(config, rate_hz)),
      state_(needed ? NullState::kCollecting : NullState::kFromFile) {}

void StartupNull::set_rate(double rate_hz) {
  rate_hz_ = rate_hz;
  if (state_ != NullState::kCollecting) return;
  estimator_ = ahrs::GyroNullEstimator(estimator_config(cfg_, rate_hz));
  sum_ = {};
  n_ = 0;
}

bool StartupNull::consume(double t_rel_s, const RawSample& raw, cal::HostCalibration& calibration,
                          const Log& log) {
  if (state_ != NullState::kCollecting) return false;
  if (!started_) {
    started_ = true;
    start_s_ = t_rel_s;
    char buf[96];
    std::snprintf(buf, sizeof buf, "measuring the gyro null: keep the board still for %.1f s",
                  cfg_.still_s);
    log(buf);
  }
  ++counters_.null_samples;
  std::array<std::uint16_t, 3> mean{};
  if (!add_to_block(raw, mean)) return true;
  // This sample belonged to the still period; the next one is the first output.
  if (estimate(t_rel_s, mean, calibration, log)) return true;
  if (cfg_.still_timeout_s > 0.0 && t_rel_s - start_s_ >= cfg_.still_timeout_s) {
    state_ = NullState::kNominal;
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "no still start-up within %.1f s: running with the nominal gyro null; every "
                  "record is flagged null_nominal",
                  cfg_.still_timeout_s);
    log(buf);
    return false;
  }
  return true;
}

bool StartupNull::add_to_block(const RawSample& raw, std::array<std::uint16_t, 3>& mean) {
  for (std::size_t i = 0; i < 3; ++i) sum_[i] += raw.codes[3 + i];
  if (++n_ < null_block(rate_hz_)) return false;
  for (std::size_t i = 0; i < 3; ++i) {
    mean[i] = static_cast<std::uint16_t>((sum_[i] + n_ / 2) / n_);
    sum_[i] = 0;
  }
  n_ = 0;
  return true;
}

bool StartupNull::estimate(double t_rel_s, const std::array<std::uint16_t, 3>& mean,
                           cal::HostCalibration& calibration, const Log& log) {
  const auto st = estimator_.add_gyro(mean);
  if (st == ahrs::GyroNullEstimator::State::kDone) {
    auto nq = estimator_.null_q15();
    if (nq && calibration.set_gyro_null(*nq).ok()) {
      state_ = NullState::kMeasured;
      char buf[160];
      std::snprintf(buf, sizeof buf, "gyro null measured: %.2f %.2f %.2f codes", (*nq)[0] / 32768.0,
                    (*nq)[1] / 32768.0, (*nq)[2] / 32768.0);
      log(buf);
      return true;
    }
  } else if (st != ahrs::GyroNullEstimator::State::kCollecting) {
    report_refusal(t_rel_s, st, log);
    estimator_.reset();
  }
  return false;
}

void StartupNull::report_refusal(double t_rel_s, ahrs::GyroNullEstimator::State st,
                                 const Log& log) {
  // The first refusal, then at most one report per second of board time.
  const bool report = counters_.null_attempts_failed == 0 || t_rel_s - reported_s_ >= 1.0;
  ++counters_.null_attempts_failed;
  if (!report) return;
  const auto s = estimator_.stats();
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "start-up not still (%s: gyro spread %u/%u/%u codes): gyro null refused, "
                "retrying",
                ahrs::to_string(st), static_cast<unsigned>(s.max_code[0] - s.min_code[0]),
                static_cast<unsigned>(s.max_code[1] - s.min_code[1]),
                static_cast<unsigned>(s.max_code[2] - s.min_code[2]));
  reported_s_ = t_rel_s;
  log(buf);
}

}  // namespace ahrs::io
