// Motion scenarios for the simulated board: the true attitude, angular rate, specific force and
// magnetic field in the body frame at any time. Conventions: body FRD, navigation NED,
// quaternion scalar-first Hamilton body-to-NED, Euler ZYX (yaw, pitch, roll), yaw in (-180, 180].
//
// Scenarios:
//   still  the board lies level (or at a fixed attitude) for `duration_s`.
//   turn   still lead-in, then a constant-rate turn about the vertical (yaw) through
//          `turn_angle_deg` at `turn_rate_dps`, then still.
//   cart   the paper's experiment (section 3.3, Fig. 6): still lead-in, then a cart pushed once
//          around a round flower bed (radius `radius_m`, cruise speed `speed_mps`, speed ramps of
//          `ramp_s` at both ends) on uneven ground (roll and pitch jitter while moving: a sum of
//          sines with seeded frequencies and phases, RMS `roll_jitter_deg` / `pitch_jitter_deg`),
//          then still. Yaw goes once through the full circle, so it crosses +-180 deg.
//   fast-rotation  still lead-in, then `bursts` rotations about fixed body axes (z, then
//          (1,0,1)/sqrt2, then (0,1,2)/sqrt5, cycling) whose rate rises and falls as sin^2 to
//          `burst_peak_dps` (1500 deg/s) over `burst_s`, each followed by `burst_rest_s` of rest.
//          Its sensor defaults (apply_scenario_defaults): a +-2000 deg/s gyro with a scale error
//          of +0.3 % on its z axis and none on the others.
//   carried-magnet still lead-in, then the sensor turns (yaw +-120 deg over 25 s, roll +-20 deg,
//          pitch +-15 deg) while from `magnet_start_s` after the lead-in, for `magnet_s` (60 s), a
//          magnet fixed to the sensor adds a body-frame field of `magnet_fraction` (35 %) of the
//          earth's: the measured norm changes by up to about +-30 %, its direction by up to 20-30
//          deg as the sensor turns. Then the magnet is gone and the turning goes on 20 s. Its
//          sensor defaults: a gyro without the linear zero drift (the bias walk stays).
//   tapping still lead-in, then slow motion (and rest at both ends) with a tap every
//          `tap_period_s` (also through the rest after it): a 10 ms half-sine impulse of `tap_mps2`
//          along body y and its recoil (the same reversed: no net velocity), with an angular jolt
//          of 30 deg/s about x and its return. Its sensor defaults: a +-6 g accelerometer, a gyro
//          without the linear zero drift.
//   positions  a guided calibration session to follow (`ahrs calibrate accel|mag|gyro --serial`):
//          still lead-in lying level, then the `steps` in order: each a move of `move_s` (a
//          smooth rotation) into a position, then a hold of `hold_s`. A position is one of the
//          six "axis down/up" ones (x-down: the board's x axis points straight down); `sweep`
//          is a tumble of `sweep_s` through all orientations (one turn about x carrying 5.5
//          turns about y, so that the field's direction in the board covers the sphere);
//          `level` lies flat (z down) at the initial heading. Then the last state holds.
// The specific force includes the path's tangential and centripetal accelerations.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ahrs::sim {

using Vec3 = std::array<double, 3>;

enum class ScenarioKind : std::uint8_t {
  kStill,
  kTurn,
  kCart,
  kFastRotation,
  kCarriedMagnet,
  kTapping,
  kPositions
};

/// One step of the positions scenario.
enum class Pose : std::uint8_t { kXDown, kXUp, kYDown, kYUp, kZDown, kZUp, kLevel, kSweep };

/// Parses a space-separated list of "x-down x-up y-down y-up z-down z-up level sweep"; false
/// (with `bad` the first word not understood) on anything else or an empty list.
bool parse_poses(const std::string& text, std::vector<Pose>& out, std::string& bad);

/// Parses "still" / "turn" / "cart" / "fast-rotation" / "carried-magnet" / "tapping" /
/// "positions"; false for anything else.
bool parse_scenario_kind(const char* text, ScenarioKind& out);
const char* to_string(ScenarioKind k);

/// Earth's field at the site, NED: strength, inclination (dip, positive down), declination.
struct FieldConfig {
  double strength_gauss = 0.5;
  double dip_deg = 60.0;
  double declination_deg = 0.0;
};

struct ScenarioConfig {
  ScenarioKind kind = ScenarioKind::kCart;
  double g_mps2 = 9.81;
  FieldConfig field{};
  double heading_deg = 0.0;  ///< initial yaw (all scenarios)

  // still
  double still_duration_s = 60.0;
  double still_roll_deg = 0.0;
  double still_pitch_deg = 0.0;

  // turn and cart
  double lead_in_s = 10.0;   ///< still before the motion (start-up gyro null)
  double lead_out_s = 10.0;  ///< still after it

  // turn
  double turn_rate_dps = 30.0;  ///< positive: yaw increasing (clockwise seen from above)
  double turn_angle_deg = 360.0;

  // cart
  double radius_m = 4.0;
  double speed_mps = 0.5;
  double ramp_s = 2.0;
  double roll_jitter_deg = 1.0;   ///< RMS while moving
  double pitch_jitter_deg = 1.0;  ///< RMS while moving
  std::uint64_t seed = 1;         ///< jitter frequencies and phases

  // fast-rotation
  int bursts = 3;
  double burst_peak_dps = 1500.0;
  double burst_s = 10.0;
  double burst_rest_s = 30.0;

  // carried-magnet
  double magnet_start_s = 30.0;  ///< after the lead-in
  double magnet_s = 60.0;
  double magnet_fraction = 0.35;  ///< body-frame field / earth's field strength

  // tapping
  double tap_period_s = 0.7;
  double tap_mps2 = 20.0;
  double tapping_s = 80.0;  ///< motion (with taps) after the lead-in

  // positions
  std::vector<Pose> poses{Pose::kXDown, Pose::kXUp, Pose::kYDown, Pose::kYUp,
                          Pose::kZDown, Pose::kZUp, Pose::kSweep, Pose::kLevel};
  double hold_s = 4.0;    ///< still in each position
  double move_s = 1.5;    ///< turning into it
  double sweep_s = 40.0;  ///< the tumble of a `sweep` step
};

/// Truth at one instant.
struct Truth {
  double t_s = 0;
  std::array<double, 4> q{1, 0, 0, 0};              ///< body-to-NED, scalar first
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0;  ///< yaw in (-180, 180]
  Vec3 rate_radps{};                                ///< body angular rate (FRD)
  Vec3 specific_force_mps2{};  ///< body specific force (a - g), level at rest (0, 0, -g)
  Vec3 field_gauss{};          ///< body magnetic field
};

class Scenario {
 public:
  explicit Scenario(const ScenarioConfig& config);

  /// Natural length of the scenario in seconds.
  [[nodiscard]] double duration_s() const { return duration_s_; }
  [[nodiscard]] const ScenarioConfig& config() const { return cfg_; }

  /// The truth at time t (s from the start; after the end the final state holds).
  [[nodiscard]] Truth at(double t_s) const;

 private:
  struct Euler {
    double roll, pitch, yaw;     // rad, yaw unwrapped
    double droll, dpitch, dyaw;  // rad/s
  };
  Euler euler(double t) const;
  Euler sweep(double t) const;  // carried-magnet and tapping motions
  Truth fast_rotation_at(double t) const;
  Truth positions_at(double t) const;
  /// The truth of a pure rotation (no acceleration): attitude `q`, body rate `rate`.
  Truth rotation_truth(const std::array<double, 4>& q, const Vec3& rate) const;
  std::array<double, 4> positions_q(double t) const;
  void add_disturbances(double t, Truth& tr) const;
  Vec3 nav_accel(double t) const;  // NED acceleration of the board, m/s^2
  // cart path: arc length s(t), speed, acceleration along the path
  void cart_path(double t, double& s, double& v, double& a) const;
  double motion_weight(double t) const;  // 0 still .. 1 moving (scales the jitter)

  ScenarioConfig cfg_;
  double duration_s_ = 0;
  double motion_s_ = 0;
  std::array<double, 4> roll_f_{}, roll_ph_{}, pitch_f_{}, pitch_ph_{};
};

/// Hamilton product of two scalar-first quaternions.
std::array<double, 4> quat_mul(const std::array<double, 4>& a, const std::array<double, 4>& b);
/// ZYX Euler angles (rad) to the body-to-NED quaternion (scalar first).
std::array<double, 4> quaternion_from_euler(double roll, double pitch, double yaw);
/// Rotates a NED vector into the body frame (C_bn^T v) for the given Euler angles.
Vec3 ned_to_body(double roll, double pitch, double yaw, const Vec3& v);

}  // namespace ahrs::sim
