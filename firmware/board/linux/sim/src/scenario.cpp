// Motion scenarios (see scenario.hpp).
#include "ahrs/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

namespace ahrs::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

double wrap_deg(double d) {
  double y = std::fmod(d, 360.0);
  if (y <= -180.0) y += 360.0;
  if (y > 180.0) y -= 360.0;
  return y;
}

}  // namespace

bool parse_scenario_kind(const char* text, ScenarioKind& out) {
  if (std::strcmp(text, "still") == 0) {
    out = ScenarioKind::kStill;
  } else if (std::strcmp(text, "turn") == 0) {
    out = ScenarioKind::kTurn;
  } else if (std::strcmp(text, "cart") == 0) {
    out = ScenarioKind::kCart;
  } else {
    return false;
  }
  return true;
}

const char* to_string(ScenarioKind k) {
  switch (k) {
    case ScenarioKind::kStill:
      return "still";
    case ScenarioKind::kTurn:
      return "turn";
    case ScenarioKind::kCart:
      return "cart";
  }
  return "?";
}

std::array<double, 4> quaternion_from_euler(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  std::array<double, 4> q{cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                          cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy};
  if (q[0] < 0) {
    for (double& c : q) c = -c;  // canonical sign: scalar part >= 0
  }
  return q;
}

Vec3 ned_to_body(double roll, double pitch, double yaw, const Vec3& v) {
  const double cr = std::cos(roll), sr = std::sin(roll);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  // C_bn = Rz(yaw) Ry(pitch) Rx(roll) (body -> NED); body = C_bn^T v.
  const double c[3][3] = {
      {cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy},
      {cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy},
      {-sp, sr * cp, cr * cp},
  };
  Vec3 b{};
  for (int i = 0; i < 3; ++i) b[i] = c[0][i] * v[0] + c[1][i] * v[1] + c[2][i] * v[2];
  return b;
}

Scenario::Scenario(const ScenarioConfig& config) : cfg_(config) {
  switch (cfg_.kind) {
    case ScenarioKind::kStill:
      duration_s_ = std::max(0.0, cfg_.still_duration_s);
      break;
    case ScenarioKind::kTurn:
      motion_s_ = cfg_.turn_rate_dps != 0 ? std::fabs(cfg_.turn_angle_deg / cfg_.turn_rate_dps) : 0;
      duration_s_ = cfg_.lead_in_s + motion_s_ + cfg_.lead_out_s;
      break;
    case ScenarioKind::kCart: {
      const double length = 2 * kPi * cfg_.radius_m;
      const double ramp = std::min(cfg_.ramp_s, length / std::max(cfg_.speed_mps, 1e-9));
      cfg_.ramp_s = ramp;
      motion_s_ = length / cfg_.speed_mps + ramp;  // two half-speed ramps plus cruise
      duration_s_ = cfg_.lead_in_s + motion_s_ + cfg_.lead_out_s;
      break;
    }
  }
  // Uneven ground: four sines per axis between 0.3 and 2.5 Hz with seeded phases.
  std::mt19937_64 rng(cfg_.seed);
  std::uniform_real_distribution<double> freq(0.3, 2.5), phase(0, 2 * kPi);
  for (std::size_t i = 0; i < 4; ++i) {
    roll_f_[i] = freq(rng);
    roll_ph_[i] = phase(rng);
    pitch_f_[i] = freq(rng);
    pitch_ph_[i] = phase(rng);
  }
}

void Scenario::cart_path(double t, double& s, double& v, double& a) const {
  const double tm = t - cfg_.lead_in_s;
  const double vc = cfg_.speed_mps, ramp = cfg_.ramp_s;
  const double length = 2 * kPi * cfg_.radius_m;
  const double acc = ramp > 0 ? vc / ramp : 0;
  const double cruise = motion_s_ - 2 * ramp;
  if (tm <= 0) {
    s = v = a = 0;
  } else if (tm < ramp) {
    a = acc;
    v = acc * tm;
    s = 0.5 * acc * tm * tm;
  } else if (tm < ramp + cruise) {
    a = 0;
    v = vc;
    s = 0.5 * vc * ramp + vc * (tm - ramp);
  } else if (tm < motion_s_) {
    const double td = tm - ramp - cruise;
    a = -acc;
    v = vc - acc * td;
    s = 0.5 * vc * ramp + vc * cruise + vc * td - 0.5 * acc * td * td;
  } else {
    s = length;
    v = a = 0;
  }
}

double Scenario::motion_weight(double t) const {
  if (cfg_.kind != ScenarioKind::kCart || cfg_.speed_mps <= 0) return 0;
  double s = 0, v = 0, a = 0;
  cart_path(t, s, v, a);
  return v / cfg_.speed_mps;
}

Scenario::Euler Scenario::euler(double t) const {
  Euler e{0, 0, cfg_.heading_deg * kDeg, 0, 0, 0};
  switch (cfg_.kind) {
    case ScenarioKind::kStill:
      e.roll = cfg_.still_roll_deg * kDeg;
      e.pitch = cfg_.still_pitch_deg * kDeg;
      break;
    case ScenarioKind::kTurn: {
      const double tm = std::clamp(t - cfg_.lead_in_s, 0.0, motion_s_);
      const double sign = cfg_.turn_angle_deg * cfg_.turn_rate_dps >= 0 ? 1.0 : -1.0;
      e.yaw += sign * std::fabs(cfg_.turn_rate_dps) * tm * kDeg;
      const bool turning = t > cfg_.lead_in_s && t < cfg_.lead_in_s + motion_s_;
      e.dyaw = turning ? sign * std::fabs(cfg_.turn_rate_dps) * kDeg : 0;
      break;
    }
    case ScenarioKind::kCart: {
      double s = 0, v = 0, a = 0;
      cart_path(t, s, v, a);
      e.yaw += s / cfg_.radius_m;
      e.dyaw = v / cfg_.radius_m;
      // Jitter scaled by the speed: zero at rest, full while cruising.
      const double w = v / cfg_.speed_mps, dw = a / cfg_.speed_mps;
      const double ar = cfg_.roll_jitter_deg * kDeg / std::sqrt(2.0);
      const double ap = cfg_.pitch_jitter_deg * kDeg / std::sqrt(2.0);
      double r = 0, dr = 0, p = 0, dp = 0;
      for (std::size_t i = 0; i < 4; ++i) {
        const double wr = 2 * kPi * roll_f_[i], wp = 2 * kPi * pitch_f_[i];
        r += ar * std::sin(wr * t + roll_ph_[i]);
        dr += ar * wr * std::cos(wr * t + roll_ph_[i]);
        p += ap * std::sin(wp * t + pitch_ph_[i]);
        dp += ap * wp * std::cos(wp * t + pitch_ph_[i]);
      }
      e.roll = w * r;
      e.droll = dw * r + w * dr;
      e.pitch = w * p;
      e.dpitch = dw * p + w * dp;
      break;
    }
  }
  return e;
}

Vec3 Scenario::nav_accel(double t) const {
  if (cfg_.kind != ScenarioKind::kCart) return {0, 0, 0};
  double s = 0, v = 0, a = 0;
  cart_path(t, s, v, a);
  const double psi = cfg_.heading_deg * kDeg + s / cfg_.radius_m;
  const double c = std::cos(psi), sn = std::sin(psi);
  const double ac = v * v / cfg_.radius_m;  // centripetal, to the right of the heading
  return {a * c - ac * sn, a * sn + ac * c, 0};
}

Truth Scenario::at(double t_s) const {
  const double t = std::clamp(t_s, 0.0, duration_s_);
  const Euler e = euler(t);
  Truth tr;
  tr.t_s = t_s;
  tr.q = quaternion_from_euler(e.roll, e.pitch, e.yaw);
  tr.roll_deg = e.roll / kDeg;
  tr.pitch_deg = e.pitch / kDeg;
  tr.yaw_deg = wrap_deg(e.yaw / kDeg);
  const double sr = std::sin(e.roll), cr = std::cos(e.roll);
  const double sp = std::sin(e.pitch), cp = std::cos(e.pitch);
  tr.rate_radps = {e.droll - e.dyaw * sp, e.dpitch * cr + e.dyaw * cp * sr,
                   -e.dpitch * sr + e.dyaw * cp * cr};
  const Vec3 an = nav_accel(t);
  const Vec3 f_n{an[0], an[1], an[2] - cfg_.g_mps2};
  tr.specific_force_mps2 = ned_to_body(e.roll, e.pitch, e.yaw, f_n);
  const double dip = cfg_.field.dip_deg * kDeg, dec = cfg_.field.declination_deg * kDeg;
  const double b = cfg_.field.strength_gauss;
  const Vec3 b_n{b * std::cos(dip) * std::cos(dec), b * std::cos(dip) * std::sin(dec),
                 b * std::sin(dip)};
  tr.field_gauss = ned_to_body(e.roll, e.pitch, e.yaw, b_n);
  return tr;
}

}  // namespace ahrs::sim
