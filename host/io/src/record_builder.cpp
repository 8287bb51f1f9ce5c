// The pipeline's record builder (see record_builder.hpp).
#include "ahrs/io/record_builder.hpp"

#include <algorithm>
#include <cmath>

#include "ahrs/est/frames.hpp"

namespace ahrs::io {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr std::uint16_t kMagChannels = 0x1C0;  // channels 6..8 of RawSample

}  // namespace

FilterInput filter_input(const cal::HostCalibration& calibration, const RawSample& raw,
                         double t_rel_s) {
  ahrs::CalibratedSample cs;
  const ahrs::PhysicalSample ps = calibration.apply(raw, &cs);
  FilterInput in;
  est::ImuSample& s = in.sample;
  s.t_s = t_rel_s;
  s.accel_mps2 = Eigen::Vector3d(ps.accel_mps2[0], ps.accel_mps2[1], ps.accel_mps2[2]);
  s.gyro_radps = Eigen::Vector3d(ps.gyro_radps[0], ps.gyro_radps[1], ps.gyro_radps[2]);
  s.mag = Eigen::Vector3d(ps.mag_gauss[0], ps.mag_gauss[1], ps.mag_gauss[2]);
  s.mag_valid = (cs.railed_mask & kMagChannels) == 0 && (cs.saturated_mask & kMagChannels) == 0;
  if (cs.railed_mask != 0) in.flags |= kFlagRailed;
  if (cs.saturated_mask != 0) in.flags |= kFlagSaturated;
  if (cs.gyro_null_nominal) in.flags |= kFlagNullNominal;
  return in;
}

std::uint32_t estimate_flags(const est::Flags& f) {
  std::uint32_t flags = 0;
  if (f.initialised) flags |= kFlagInitialised;
  if (f.at_rest) flags |= kFlagAtRest;
  if (f.mag_disturbed) flags |= kFlagMagDisturbed;
  if (f.accel_rejected) flags |= kFlagAccelRejected;
  if (f.gated) flags |= kFlagGated;
  if (f.reinitialised) flags |= kFlagReinitialised;
  if (f.mag_used) flags |= kFlagMagUsed;
  if (f.sample_rejected) flags |= kFlagSampleRejected;
  return flags;
}

void set_attitude(const est::Estimate& e, NavFrame frame, AttitudeRecord& out) {
  Eigen::Quaterniond q = e.q_nb.normalized();
  if (frame == NavFrame::kEnu) q = est::ned_to_enu(q);
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d eul = est::euler_zyx(q);
  out.q = {q.w(), q.x(), q.y(), q.z()};
  out.euler_deg = {eul.x() * kRadToDeg, eul.y() * kRadToDeg, eul.z() * kRadToDeg};
  out.gyro_bias_radps = {e.gyro_bias_radps.x(), e.gyro_bias_radps.y(), e.gyro_bias_radps.z()};
  out.attitude_std_deg = std::sqrt(std::max(0.0, e.attitude_cov_rad2.trace())) * kRadToDeg;
}

}  // namespace ahrs::io
