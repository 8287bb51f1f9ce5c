// HostCalibration: the fixed-point step of common/ plus the optional double corrections.
#include <string>

#include "ahrs/cal/calibration_file.hpp"

namespace ahrs::cal {

using host::Error;
using host::Expected;

Expected<HostCalibration> HostCalibration::from_file(const CalibrationFile& file,
                                                     std::string_view source_name) {
  auto in = to_input(file, source_name);
  if (!in) return in.error();
  auto fixed = compute_calibration(*in);
  if (!fixed) {
    return Error{std::string(source_name) +
                 ": the calibration does not fit the fixed-point format (" + fixed.status().str() +
                 ")"};
  }
  HostCalibration h;
  h.fixed_ = *fixed;
  h.accel_correction_ = file.accel_correction;
  h.mag_correction_ = file.mag_correction;
  return h;
}

Expected<HostCalibration> HostCalibration::load(const std::filesystem::path& path) {
  auto f = load_calibration_file(path);
  if (!f) return f.error();
  return from_file(*f, path.string());
}

Status HostCalibration::set_gyro_null(const std::array<std::int32_t, 3>& null_q15) {
  return ahrs::set_gyro_null(fixed_, null_q15);
}

PhysicalSample HostCalibration::apply(const RawSample& raw, CalibratedSample* fixed_out) const {
  const CalibratedSample s = calibrate(fixed_, raw);
  if (fixed_out != nullptr) *fixed_out = s;
  PhysicalSample p = to_physical(s);
  if (accel_correction_) p.accel_mps2 = accel_correction_->apply(p.accel_mps2);
  if (mag_correction_) p.mag_gauss = mag_correction_->apply(p.mag_gauss);
  return p;
}

}  // namespace ahrs::cal
