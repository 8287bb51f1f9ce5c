// The attitude filters. Each concrete filter has the same non-virtual interface:
//   const Estimate& update(const ImuSample&);   // one sample; no allocation
//   void reset();                               // back to the uninitialised state
//   const Estimate& estimate() const;  const Counters& counters() const;
// AnyFilter selects one by name at run time (a std::variant: no virtual call per sample).
//
//   auto f = ahrs::est::AnyFilter::make("mekf", ahrs::est::FilterConfig{});
//   if (!f) { /* unknown name: AnyFilter::names() lists the valid ones */ }
//   for (const ImuSample& s : samples) { const Estimate& e = f->update(s); ... }
//
// Sample handling common to all filters:
//  - non-finite t_s, or t_s <= previous t_s: sample ignored, counted (rejected_time), flag
//    sample_rejected.
//  - non-finite accel or gyro: sample rejected, counted (rejected_nonfinite), state unchanged.
//    Non-finite or all-zero magnetometer, or mag_valid false: 6-axis operation for that sample.
//  - the first sample, and any sample after a gap > max_gap_s, (re)initialises the attitude from
//    accelerometer and magnetometer (flag reinitialised); no integration across the gap.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string_view>
#include <variant>

#include "ahrs/est/types.hpp"

namespace ahrs::est {

/// Shared sample bookkeeping (time, validity, gap detection); not a filter on its own.
class SampleGate {
 public:
  enum class Action { kReject, kInitialise, kPropagate };
  /// Classifies a sample and updates counters/flags; `dt_s` receives the step for kPropagate.
  Action classify(const ImuSample& s, Counters& c, Flags& f, double max_gap_s, double& dt_s);
  void reset() { have_time_ = false; }

 private:
  bool have_time_ = false;
  double last_t_s_ = 0.0;
};

/// `gyro`: integration of eq. (9) alone (paper Fig. 6(a) baseline). Initialised from accel+mag
/// at the first sample (and after a long gap) like the others; exact exponential discretisation
/// of eq. (9) over each dt with the rate held constant.
class GyroFilter {
 public:
  explicit GyroFilter(const FilterConfig& cfg = {});
  const Estimate& update(const ImuSample& s);
  void reset();
  [[nodiscard]] const Estimate& estimate() const { return est_; }
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] const FilterConfig& config() const { return cfg_; }

 private:
  FilterConfig cfg_;
  SampleGate gate_;
  Estimate est_;
  Counters counters_;
};

/// `paper`: the quaternion Kalman filter of section 3.2, equations (9)-(17).
///  - state x = q (4), eq. (4);
///  - transition Phi = exp(dt/2 Omega(w)) from eq. (9) (exact for constant rate over dt);
///  - process noise Gamma Q Gamma^T from the gyro noise density: Gamma = dt/2 Xi(q);
///  - measurement z = (phi, theta, psi): roll/pitch from the accelerometer, yaw from the
///    tilt-compensated magnetometer (+ declination); h(q) eq. (17) with arcsin; H eq. (16);
///  - update eqs (12), (13), (15); renormalise q afterwards.
/// Defect fixes: arcsin pitch; roll and yaw innovations wrapped to (-pi, pi]; near pitch +-90 deg
/// (|cos theta| < paper_singular_cos) roll and yaw are not observable from Euler angles, so only
/// the pitch row is used (R for the others made infinite), which keeps the gain bounded.
class PaperFilter {
 public:
  explicit PaperFilter(const FilterConfig& cfg = {});
  const Estimate& update(const ImuSample& s);
  void reset();
  [[nodiscard]] const Estimate& estimate() const { return est_; }
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] const FilterConfig& config() const { return cfg_; }

  /// h(q), eq. (17) (with arcsin): Euler angles (roll, pitch, yaw) of q, q need not be unit.
  static Eigen::Vector3d h(const Eigen::Vector4d& q);
  /// H = dh/dq, eq. (16): analytic 3 x 4 Jacobian of h at q (q = [q0 q1 q2 q3]).
  static Eigen::Matrix<double, 3, 4> jacobian(const Eigen::Vector4d& q);
  /// Omega(w) of eq. (9): q' = 1/2 Omega(w) q.
  static Eigen::Matrix4d omega(const Eigen::Vector3d& w_radps);
  /// Euler measurement (roll, pitch, yaw) from accel (roll, pitch) and the tilt-compensated
  /// magnetometer (yaw, + declination); yaw is 0 when the magnetometer is unusable.
  static Eigen::Vector3d measure_euler(const Eigen::Vector3d& f_b, const Eigen::Vector3d& m_b,
                                       bool use_mag, double declination_rad);
  /// The 4x4 quaternion covariance P.
  [[nodiscard]] const Eigen::Matrix4d& covariance() const { return p_; }

 private:
  void initialise(const ImuSample& s, bool use_mag);
  void publish();
  FilterConfig cfg_;
  SampleGate gate_;
  Estimate est_;
  Counters counters_;
  Eigen::Vector4d x_ = Eigen::Vector4d(1, 0, 0, 0);
  Eigen::Matrix4d p_ = Eigen::Matrix4d::Zero();
};

/// `mekf`, the default filter: a multiplicative (error-state) EKF with a 6-state error
/// (attitude error as a rotation vector in NED, gyro bias in body). Beyond the paper:
///  - gyro bias estimation (rest detection boosts bias learning);
///  - vector measurement of gravity from the accelerometer, with acceleration rejection and a
///    Mahalanobis gate; the accelerometer never changes heading;
///  - heading-only magnetometer update about the vertical axis (never changes inclination), with
///    disturbance rejection by field-norm and dip checks against a learned reference, a rejection
///    timeout and re-acquisition of a new steady field;
///  - Joseph-form covariance update, variance floor, symmetric P;
///  - start-up from averaged accelerometer and magnetometer.
/// See docs/estimator.md for the equations and the parameters.
class MekfFilter {
 public:
  explicit MekfFilter(const FilterConfig& cfg = {});
  const Estimate& update(const ImuSample& s);
  void reset();
  [[nodiscard]] const Estimate& estimate() const { return est_; }
  [[nodiscard]] const Counters& counters() const { return counters_; }
  [[nodiscard]] const FilterConfig& config() const { return cfg_; }

  using Mat6 = Eigen::Matrix<double, 6, 6>;
  /// Full 6x6 error covariance: rows/cols 0-2 attitude (NED rotation vector, rad), 3-5 bias.
  [[nodiscard]] const Mat6& covariance() const { return p_; }

 private:
  void initialise(const ImuSample& s, bool use_mag, bool keep_bias);
  void measurement_update(double dt_window_s);
  void update_accel(const Eigen::Vector3d& f_n_lowpassed);
  void update_mag(const Eigen::Vector3d& m_n_mean, double window_s);
  void update_rest();
  void inject(const Eigen::Matrix<double, 6, 1>& dx);
  void lowpass_accel(const Eigen::Vector3d& f_n, double dt);
  void publish();

  FilterConfig cfg_;
  SampleGate gate_;
  Estimate est_;
  Counters counters_;
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();  // body -> NED
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();         // gyro bias, body, rad/s
  Mat6 p_ = Mat6::Zero();                                  // error covariance
  // Error-state correction accumulated over the sequential updates of one window, injected once.
  Eigen::Matrix<double, 6, 1> dx_ = Eigen::Matrix<double, 6, 1>::Zero();
  // Accumulators over the current update window (reset after each measurement update).
  Eigen::Matrix3d sum_c_dt_ = Eigen::Matrix3d::Zero();  // sum of C_nb dt (bias -> attitude)
  // Second-order Butterworth low-pass of C_nb f_b (direct form II transposed). Output and both
  // states are NED vectors; all three are rotated along with every attitude correction.
  Eigen::Vector3d acc_lp_n_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d lp_z1_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d lp_z2_ = Eigen::Vector3d::Zero();
  double lp_dt_ = -1.0;  // dt the coefficients below were computed for
  double lp_b0_ = 0.0, lp_b1_ = 0.0, lp_b2_ = 0.0, lp_a1_ = 0.0, lp_a2_ = 0.0;
  Eigen::Vector3d sum_m_n_ = Eigen::Vector3d::Zero();  // sum of C_nb m_b
  double sum_w2_dt_ = 0.0;  // sum of |w|^2 dt (gyro scale-factor process noise)
  double window_s_ = 0.0;
  int n_f_ = 0;
  int n_m_ = 0;
  // Rest detection (body frame low-pass of gyro and accelerometer).
  Eigen::Vector3d gyro_lp_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_lp_ = Eigen::Vector3d::Zero();
  double rest_time_s_ = 0.0;
  Eigen::Vector3d rest_anchor_ = Eigen::Vector3d::Zero();  // gyro_lp_ when the rest candidate began
  double time_since_init_s_ = 0.0;
  // Magnetic reference (norm and dip) and disturbance state.
  double mag_ref_norm_ = 0.0;
  double mag_ref_dip_rad_ = 0.0;
  bool mag_ref_valid_ = false;
  double mag_cand_norm_ = 0.0;
  double mag_cand_dip_rad_ = 0.0;
  double mag_cand_time_s_ = 0.0;
  double mag_reject_time_s_ = 0.0;
};

/// A filter chosen by name at run time. Holds the concrete filter by value (std::variant): the
/// per-sample call is a switch, not a virtual call, and allocates nothing.
class AnyFilter {
 public:
  using Variant = std::variant<MekfFilter, PaperFilter, GyroFilter>;

  /// The default filter's name ("mekf").
  static constexpr std::string_view kDefaultName = "mekf";
  /// Valid names: "mekf" (default), "paper", "gyro".
  static std::span<const std::string_view> names();
  /// A filter by name; nullopt for an unknown name.
  static std::optional<AnyFilter> make(std::string_view name, const FilterConfig& cfg = {});

  const Estimate& update(const ImuSample& s) {
    return std::visit([&](auto& f) -> const Estimate& { return f.update(s); }, v_);
  }
  void reset() {
    std::visit([](auto& f) { f.reset(); }, v_);
  }
  [[nodiscard]] const Estimate& estimate() const {
    return std::visit([](const auto& f) -> const Estimate& { return f.estimate(); }, v_);
  }
  [[nodiscard]] const Counters& counters() const {
    return std::visit([](const auto& f) -> const Counters& { return f.counters(); }, v_);
  }
  /// The name this filter was made with.
  [[nodiscard]] std::string_view name() const;
  [[nodiscard]] const Variant& variant() const { return v_; }

 private:
  explicit AnyFilter(Variant v) : v_(std::move(v)) {}
  Variant v_;
};

}  // namespace ahrs::est
