// `mekf-smooth`: forward-backward (two-filter) smoother, see mekf_smoother.hpp.
#include "ahrs/est/mekf_smoother.hpp"

#include <cmath>

#include "ahrs/est/frames.hpp"

namespace ahrs::est {

namespace {

std::uint8_t pack_flags(const Flags& f) {
  return static_cast<std::uint8_t>(f.initialised | f.at_rest << 1 | f.mag_disturbed << 2 |
                                   f.accel_rejected << 3 | f.gated << 4 | f.reinitialised << 5 |
                                   f.sample_rejected << 6 | f.mag_used << 7);
}

Flags unpack_flags(std::uint8_t b) {
  Flags f;
  f.initialised = (b & 1) != 0;
  f.at_rest = (b & 2) != 0;
  f.mag_disturbed = (b & 4) != 0;
  f.accel_rejected = (b & 8) != 0;
  f.gated = (b & 16) != 0;
  f.reinitialised = (b & 32) != 0;
  f.sample_rejected = (b & 64) != 0;
  f.mag_used = (b & 128) != 0;
  return f;
}

Eigen::Matrix3d unpack_cov(const float c[6]) {
  Eigen::Matrix3d m;
  m << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
  return m;
}

Eigen::Vector3d vec(const float v[3]) { return {v[0], v[1], v[2]}; }

void put(float out[3], const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(v[i]);
}

}  // namespace

/// The forward pass is the causal mekf itself, with its own parameters. The backward pass is a
/// causal mekf too, with parameters of its own (smooth_*): by default no gyro scale state, since
/// with it, on BROAD, the backward pass is twice as far off as the forward one
/// (docs/evaluation.md); it keeps the rate-proportional noise instead (smooth_gyro_scale_noise) and
/// the rest weight chosen with it.
FilterConfig MekfSmoother::backward_config(FilterConfig cfg) {
  cfg.mag_heading_std_rad = cfg.smooth_mag_heading_std_rad;
  cfg.mag_heading_rest_std_rad = cfg.smooth_mag_heading_rest_std_rad;
  cfg.gyro_scale_noise = cfg.smooth_gyro_scale_noise;
  cfg.gyro_scale_estimation = cfg.smooth_gyro_scale_estimation;
  cfg.gyro_delay_s = -cfg.gyro_delay_s;  // backwards in time the output is predicted the other way
  return cfg;
}

MekfSmoother::MekfSmoother(const FilterConfig& cfg) : cfg_(backward_config(cfg)), forward_(cfg) {}

void MekfSmoother::reset() {
  forward_.reset();
  samples_.clear();
  smoothed_ = false;
}

const Estimate& MekfSmoother::add(const ImuSample& s) {
  const Estimate& e = forward_.update(s);
  Stored st{};
  st.t_s = s.t_s;
  put(st.accel, s.accel_mps2);
  put(st.gyro, s.gyro_radps);
  put(st.mag, s.mag);
  st.mag_valid = s.mag_valid;
  store_result(st, e);
  samples_.push_back(st);
  smoothed_ = false;
  return e;
}

void MekfSmoother::store_result(Stored& st, const Estimate& e) const {
  st.q[0] = e.q_nb.w();
  st.q[1] = e.q_nb.x();
  st.q[2] = e.q_nb.y();
  st.q[3] = e.q_nb.z();
  const Eigen::Matrix3d& c = e.attitude_cov_rad2;
  const double tri[6] = {c(0, 0), c(0, 1), c(0, 2), c(1, 1), c(1, 2), c(2, 2)};
  for (int i = 0; i < 6; ++i) st.att_cov[i] = static_cast<float>(tri[i]);
  put(st.bias, e.gyro_bias_radps);
  put(st.bias_var, e.gyro_bias_cov.diagonal());
  st.flags = pack_flags(e.flags);
}

ImuSample MekfSmoother::reversed(const Stored& at, const Stored& next) {
  // Backwards in time the step from t_next to t_at turns by -w over the interval (t_at, t_next],
  // whose rate the forward pass took from the sample at t_next.
  ImuSample s;
  s.t_s = -at.t_s;
  s.accel_mps2 = vec(at.accel);
  s.gyro_radps = -vec(next.gyro);
  s.mag = vec(at.mag);
  s.mag_valid = at.mag_valid;
  return s;
}

void MekfSmoother::fuse(Stored& st, const Estimate& b) const {
  const Eigen::Quaterniond q_f(st.q[0], st.q[1], st.q[2], st.q[3]);
  const Eigen::Matrix3d p_f = unpack_cov(st.att_cov);
  const Eigen::Matrix3d& p_b = b.attitude_cov_rad2;
  const Eigen::Vector3d e = rotation_vector(b.q_nb * q_f.conjugate());
  const Eigen::Matrix3d k = p_f * (p_f + p_b).inverse();
  const Eigen::Quaterniond q = (quat_exp(k * e) * q_f).normalized();
  const Eigen::Matrix3d p = p_f - k * p_f;
  st.q[0] = q.w();
  st.q[1] = q.x();
  st.q[2] = q.y();
  st.q[3] = q.z();
  const double tri[6] = {p(0, 0), p(0, 1), p(0, 2), p(1, 1), p(1, 2), p(2, 2)};
  for (int i = 0; i < 6; ++i) st.att_cov[i] = static_cast<float>(tri[i]);
  // Bias per axis; the backward filter's bias is that of the negated gyro.
  const Eigen::Vector3d vf = vec(st.bias_var), vb = b.gyro_bias_cov.diagonal();
  const Eigen::Vector3d w = vf.cwiseQuotient(vf + vb);
  put(st.bias, vec(st.bias) + w.cwiseProduct(-b.gyro_bias_radps - vec(st.bias)));
  put(st.bias_var, vf - w.cwiseProduct(vf));
}

void MekfSmoother::smooth() {
  if (smoothed_) return;
  smoothed_ = true;
  const auto accepted = [&](std::size_t i) {
    return (samples_[i].flags & 64) == 0 && (samples_[i].flags & 1) != 0;
  };
  MekfFilter backward(cfg_);
  std::size_t next = samples_.size();  // the accepted sample after i, none yet
  for (std::size_t i = samples_.size(); i-- > 0;) {
    if (!accepted(i)) continue;
    const Estimate& b =
        backward.update(reversed(samples_[i], samples_[next < samples_.size() ? next : i]));
    if (b.flags.initialised && !b.flags.sample_rejected) fuse(samples_[i], b);
    next = i;
  }
  // A rejected sample carries the estimate before it, as in the forward pass.
  for (std::size_t i = 1; i < samples_.size(); ++i) {
    if (accepted(i) || (samples_[i - 1].flags & 1) == 0) continue;
    Stored& st = samples_[i];
    const Stored& prev = samples_[i - 1];
    std::copy(std::begin(prev.q), std::end(prev.q), std::begin(st.q));
    std::copy(std::begin(prev.att_cov), std::end(prev.att_cov), std::begin(st.att_cov));
    std::copy(std::begin(prev.bias), std::end(prev.bias), std::begin(st.bias));
    std::copy(std::begin(prev.bias_var), std::end(prev.bias_var), std::begin(st.bias_var));
  }
}

Estimate MekfSmoother::estimate(std::size_t i) const {
  const Stored& st = samples_.at(i);
  Estimate e;
  e.t_s = st.t_s;
  e.q_nb = Eigen::Quaterniond(st.q[0], st.q[1], st.q[2], st.q[3]);
  e.attitude_cov_rad2 = unpack_cov(st.att_cov);
  e.gyro_bias_radps = vec(st.bias);
  e.gyro_bias_cov = vec(st.bias_var).asDiagonal();
  e.flags = unpack_flags(st.flags);
  return e;
}

}  // namespace ahrs::est
