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
// The specific force includes the path's tangential and centripetal accelerations.
#pragma once

#include <array>
#include <cstdint>

namespace ahrs::sim {

using Vec3 = std::array<double, 3>;

enum class ScenarioKind : std::uint8_t { kStill, kTurn, kCart };

/// Parses "still" / "turn" / "cart"; false for anything else.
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
  Vec3 nav_accel(double t) const;  // NED acceleration of the board, m/s^2
  // cart path: arc length s(t), speed, acceleration along the path
  void cart_path(double t, double& s, double& v, double& a) const;
  double motion_weight(double t) const;  // 0 still .. 1 moving (scales the jitter)

  ScenarioConfig cfg_;
  double duration_s_ = 0;
  double motion_s_ = 0;
  std::array<double, 4> roll_f_{}, roll_ph_{}, pitch_f_{}, pitch_ph_{};
};

/// ZYX Euler angles (rad) to the body-to-NED quaternion (scalar first).
std::array<double, 4> quaternion_from_euler(double roll, double pitch, double yaw);
/// Rotates a NED vector into the body frame (C_bn^T v) for the given Euler angles.
Vec3 ned_to_body(double roll, double pitch, double yaw, const Vec3& v);

}  // namespace ahrs::sim
