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

namespace {
struct KindName {
  ScenarioKind kind;
  const char* name;
};
constexpr KindName kKindNames[] = {
    {ScenarioKind::kStill, "still"},
    {ScenarioKind::kTurn, "turn"},
    {ScenarioKind::kCart, "cart"},
    {ScenarioKind::kFastRotation, "fast-rotation"},
    {ScenarioKind::kCarriedMagnet, "carried-magnet"},
    {ScenarioKind::kTapping, "tapping"},
    {ScenarioKind::kPositions, "positions"},
};

struct PoseName {
  Pose pose;
  const char* name;
};
constexpr PoseName kPoseNames[] = {
    {Pose::kXDown, "x-down"}, {Pose::kXUp, "x-up"},     {Pose::kYDown, "y-down"},
    {Pose::kYUp, "y-up"},     {Pose::kZDown, "z-down"}, {Pose::kZUp, "z-up"},
    {Pose::kLevel, "level"},  {Pose::kSweep, "sweep"},
};
}  // namespace

bool parse_scenario_kind(const char* text, ScenarioKind& out) {
  for (const KindName& k : kKindNames) {
    if (std::strcmp(text, k.name) == 0) {
      out = k.kind;
      return true;
    }
  }
  return false;
}

bool parse_poses(const std::string& text, std::vector<Pose>& out, std::string& bad) {
  std::vector<Pose> poses;
  std::size_t i = 0;
  while (i < text.size()) {
    if (text[i] == ' ' || text[i] == ',') {
      ++i;
      continue;
    }
    const std::size_t end = text.find_first_of(" ,", i);
    const std::string word = text.substr(i, end == std::string::npos ? end : end - i);
    i = end == std::string::npos ? text.size() : end;
    const auto* p = std::find_if(std::begin(kPoseNames), std::end(kPoseNames),
                                 [&](const PoseName& n) { return word == n.name; });
    if (p == std::end(kPoseNames)) {
      bad = word;
      return false;
    }
    poses.push_back(p->pose);
  }
  if (poses.empty()) {
    bad = "(empty)";
    return false;
  }
  out = std::move(poses);
  return true;
}

const char* to_string(ScenarioKind k) {
  for (const KindName& n : kKindNames) {
    if (n.kind == k) return n.name;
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
    case ScenarioKind::kFastRotation:
      motion_s_ = std::max(0, cfg_.bursts) * (cfg_.burst_s + cfg_.burst_rest_s);
      duration_s_ = cfg_.lead_in_s + motion_s_;
      break;
    case ScenarioKind::kCarriedMagnet:
      motion_s_ = cfg_.magnet_start_s + cfg_.magnet_s + 20.0;
      duration_s_ = cfg_.lead_in_s + motion_s_ + cfg_.lead_out_s;
      break;
    case ScenarioKind::kTapping:
      motion_s_ = cfg_.tapping_s;
      duration_s_ = cfg_.lead_in_s + motion_s_ + cfg_.lead_out_s;
      break;
    case ScenarioKind::kPositions:
      for (const Pose p : cfg_.poses)
        motion_s_ += p == Pose::kSweep ? cfg_.sweep_s : cfg_.move_s + cfg_.hold_s;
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

Scenario::Euler Scenario::sweep(double t) const {
  // Roll, pitch and yaw oscillations under an envelope that rises from 0 (with zero rate) over
  // the first 5 s of the motion and falls over its last 5 s.
  const bool magnet = cfg_.kind == ScenarioKind::kCarriedMagnet;
  const double ay = (magnet ? 120.0 : 30.0) * kDeg, ar = (magnet ? 20.0 : 5.0) * kDeg,
               ap = (magnet ? 15.0 : 8.0) * kDeg;
  const double wy = 2 * kPi / (magnet ? 25.0 : 21.0), wr = 2 * kPi / (magnet ? 9.0 : 6.3),
               wp = 2 * kPi / (magnet ? 13.0 : 10.5);
  const double tm = std::clamp(t - cfg_.lead_in_s, 0.0, motion_s_);
  const double edge = std::min({tm, motion_s_ - tm, 5.0});
  const double env = std::pow(std::sin(kPi * edge / 10.0), 2);
  const double denv = (edge < 5.0 ? (tm < motion_s_ - tm ? 1.0 : -1.0) : 0.0) * kPi / 10.0 *
                      std::sin(2.0 * kPi * edge / 10.0);
  Euler e{};
  e.yaw = cfg_.heading_deg * kDeg + env * ay * std::sin(wy * tm);
  e.dyaw = denv * ay * std::sin(wy * tm) + env * ay * wy * std::cos(wy * tm);
  e.roll = env * ar * std::sin(wr * tm);
  e.droll = denv * ar * std::sin(wr * tm) + env * ar * wr * std::cos(wr * tm);
  e.pitch = env * ap * std::sin(wp * tm + 0.5);
  e.dpitch = denv * ap * std::sin(wp * tm + 0.5) + env * ap * wp * std::cos(wp * tm + 0.5);
  return e;
}

Scenario::Euler Scenario::euler(double t) const {
  Euler e{0, 0, cfg_.heading_deg * kDeg, 0, 0, 0};
  switch (cfg_.kind) {
    case ScenarioKind::kCarriedMagnet:
    case ScenarioKind::kTapping:
      return sweep(t);
    case ScenarioKind::kFastRotation:  // fast_rotation_at()
    case ScenarioKind::kPositions:     // positions_at()
      break;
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

using Quat = std::array<double, 4>;

Quat quat_mul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

namespace {

Quat quat_axis_angle(const Vec3& axis, double angle) {
  const double s = std::sin(angle / 2);
  return {std::cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s};
}

/// NED vector into the body frame of the body-to-NED q: v_b = q* v q.
Vec3 rotate_to_body(const Quat& q, const Vec3& v) {
  const Quat qc{q[0], -q[1], -q[2], -q[3]};
  const Quat r = quat_mul(quat_mul(qc, {0, v[0], v[1], v[2]}), q);
  return {r[1], r[2], r[3]};
}

Vec3 field_ned(const FieldConfig& f) {
  const double dip = f.dip_deg * kDeg, dec = f.declination_deg * kDeg;
  return {f.strength_gauss * std::cos(dip) * std::cos(dec),
          f.strength_gauss * std::cos(dip) * std::sin(dec), f.strength_gauss * std::sin(dip)};
}

/// The fast-rotation scenario's burst axes, cycling.
constexpr double kR2 = 0.70710678118654752, kR5 = 0.44721359549995794;
constexpr Vec3 kBurstAxes[] = {{0, 0, 1}, {kR2, 0, kR2}, {0, kR5, 2 * kR5}};
}  // namespace

Truth Scenario::fast_rotation_at(double t) const {
  // Each burst turns by the integral of peak sin^2(pi s / burst_s) about its axis.
  const double peak = cfg_.burst_peak_dps * kDeg, burst_s = cfg_.burst_s;
  Quat q = quaternion_from_euler(0.0, 0.0, cfg_.heading_deg * kDeg);
  Vec3 rate{};
  for (int i = 0; i < std::max(0, cfg_.bursts); ++i) {
    const Vec3& axis = kBurstAxes[i % 3];
    const double tau =
        std::clamp(t - cfg_.lead_in_s - i * (burst_s + cfg_.burst_rest_s), 0.0, burst_s);
    const double angle = peak * (tau / 2 - burst_s / (4 * kPi) * std::sin(2 * kPi * tau / burst_s));
    q = quat_mul(q, quat_axis_angle(axis, angle));
    if (tau > 0 && tau < burst_s) {
      const double w = peak * std::pow(std::sin(kPi * tau / burst_s), 2);
      rate = {axis[0] * w, axis[1] * w, axis[2] * w};
    }
  }
  return rotation_truth(q, rate);
}

Truth Scenario::rotation_truth(const Quat& q_in, const Vec3& rate) const {
  Quat q = q_in;
  if (q[0] < 0) {
    for (double& c : q) c = -c;
  }
  Truth tr;
  tr.q = q;
  tr.roll_deg =
      std::atan2(2 * (q[2] * q[3] + q[0] * q[1]), 1 - 2 * (q[1] * q[1] + q[2] * q[2])) / kDeg;
  tr.pitch_deg = -std::asin(std::clamp(2 * (q[1] * q[3] - q[0] * q[2]), -1.0, 1.0)) / kDeg;
  tr.yaw_deg = wrap_deg(
      std::atan2(2 * (q[1] * q[2] + q[0] * q[3]), 1 - 2 * (q[2] * q[2] + q[3] * q[3])) / kDeg);
  tr.rate_radps = rate;
  tr.specific_force_mps2 = rotate_to_body(q, {0, 0, -cfg_.g_mps2});
  tr.field_gauss = rotate_to_body(q, field_ned(cfg_.field));
  return tr;
}

namespace {

/// The attitude of a calibration position at heading `yaw` (rad): C_bn = Rz(yaw) R_pose.
Quat pose_q(Pose p, double yaw) {
  const Quat h = quat_axis_angle({0, 0, 1}, yaw);
  switch (p) {
    case Pose::kXDown:  // pitch -90 deg: x along +down
      return quat_mul(h, quat_axis_angle({0, 1, 0}, -kPi / 2));
    case Pose::kXUp:
      return quat_mul(h, quat_axis_angle({0, 1, 0}, kPi / 2));
    case Pose::kYDown:  // roll +90 deg: y along +down
      return quat_mul(h, quat_axis_angle({1, 0, 0}, kPi / 2));
    case Pose::kYUp:
      return quat_mul(h, quat_axis_angle({1, 0, 0}, -kPi / 2));
    case Pose::kZUp:
      return quat_mul(h, quat_axis_angle({1, 0, 0}, kPi));
    case Pose::kZDown:
    case Pose::kLevel:
    case Pose::kSweep:
      break;
  }
  return h;
}

Quat slerp(const Quat& a, Quat b, double u) {
  double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (d < 0) {
    for (double& c : b) c = -c;
    d = -d;
  }
  const double th = std::acos(std::min(1.0, d));
  if (th < 1e-9) return a;
  const double wa = std::sin((1 - u) * th) / std::sin(th), wb = std::sin(u * th) / std::sin(th);
  return {wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2],
          wa * a[3] + wb * b[3]};
}

/// The tumble of a sweep step after the fraction u (0..1) of it, relative to its start.
Quat tumble(double u) {
  // One turn about x carrying 5.5 turns about y: the field's direction in the board passes
  // through all 48 coverage cells (coverage.hpp) at a dip of 60 deg.
  return quat_mul(quat_axis_angle({1, 0, 0}, 2 * kPi * u),
                  quat_axis_angle({0, 1, 0}, 2 * kPi * 5.5 * u));
}

}  // namespace

Quat Scenario::positions_q(double t) const {
  const double yaw = cfg_.heading_deg * kDeg;
  Quat q = pose_q(Pose::kLevel, yaw);
  double t0 = cfg_.lead_in_s;
  for (const Pose p : cfg_.poses) {
    if (p == Pose::kSweep) {
      if (t < t0 + cfg_.sweep_s) return quat_mul(q, tumble(std::max(0.0, t - t0) / cfg_.sweep_s));
      q = quat_mul(q, tumble(1.0));
      t0 += cfg_.sweep_s;
      continue;
    }
    const Quat target = pose_q(p, yaw);
    if (t < t0 + cfg_.move_s) {
      const double u = std::clamp((t - t0) / cfg_.move_s, 0.0, 1.0);
      return slerp(q, target, u * u * (3 - 2 * u));  // smoothstep: no rate step at the ends
    }
    q = target;
    t0 += cfg_.move_s + cfg_.hold_s;
    if (t < t0) return q;
  }
  return q;
}

Truth Scenario::positions_at(double t) const {
  // The body rate from the attitude: q(t-h)* q(t+h) = [cos, sin * axis], rate = 2 vec / 2h.
  constexpr double h = 1e-4;
  const Quat a = positions_q(t - h), b = positions_q(t + h);
  Quat d = quat_mul({a[0], -a[1], -a[2], -a[3]}, b);
  if (d[0] < 0) {
    for (double& c : d) c = -c;
  }
  return rotation_truth(positions_q(t), {d[1] / h, d[2] / h, d[3] / h});
}

void Scenario::add_disturbances(double t, Truth& tr) const {
  const double tm = t - cfg_.lead_in_s;
  if (cfg_.kind == ScenarioKind::kCarriedMagnet && tm >= cfg_.magnet_start_s &&
      tm < cfg_.magnet_start_s + cfg_.magnet_s) {
    // A magnet fixed to the sensor: a constant body-frame field.
    const double m = cfg_.magnet_fraction * cfg_.field.strength_gauss;
    constexpr Vec3 kDir{0.6860, -0.5717, 0.4574};  // unit
    for (int i = 0; i < 3; ++i) tr.field_gauss[i] += m * kDir[i];
  }
  if (cfg_.kind == ScenarioKind::kTapping && tm >= 0.0) {  // in the motion and the rest after it
    const double p = std::fmod(t, cfg_.tap_period_s);
    // 10 ms: the impulse, then 10 ms of the recoil that stops the sensor again (no net velocity:
    // a tapped sensor stays where it is), and a jolt of +30 deg/s then -30 deg/s (no net turn).
    if (p < 0.02) tr.specific_force_mps2[1] += cfg_.tap_mps2 * std::sin(kPi * p / 0.01);
    if (p < 0.01) tr.rate_radps[0] += (p < 0.005 ? 30.0 : -30.0) * kDeg;
  }
}

Truth Scenario::at(double t_s) const {
  const double t = std::clamp(t_s, 0.0, duration_s_);
  if (cfg_.kind == ScenarioKind::kFastRotation || cfg_.kind == ScenarioKind::kPositions) {
    Truth tr = cfg_.kind == ScenarioKind::kPositions ? positions_at(t) : fast_rotation_at(t);
    tr.t_s = t_s;
    return tr;
  }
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
  add_disturbances(t, tr);
  return tr;
}

}  // namespace ahrs::sim
