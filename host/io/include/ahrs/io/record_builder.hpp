// The pipeline's record builder: from a raw sample to the estimator's input, and from the
// estimator's output to the AttitudeRecord that every output writes (attitude.hpp).
//
//   raw codes --calibrate (common/ fixed point + host corrections)--> est::ImuSample + input flags
//   est::Estimate --frame (NED or ENU), w >= 0, Euler ZYX in degrees--> AttitudeRecord fields
#pragma once

#include <cstdint>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/est/types.hpp"
#include "ahrs/io/attitude.hpp"
#include "ahrs/sample.hpp"

namespace ahrs::io {

/// The estimator's input for one sample and the record flags its calibration raised.
struct FilterInput {
  est::ImuSample sample;
  /// kFlagRailed (an ADC code at a rail), kFlagSaturated (a fixed-point value saturated),
  /// kFlagNullNominal (the gyro null was not measured).
  std::uint32_t flags = 0;
};

/// Calibrates `raw` with `calibration` into the estimator's input at time `t_rel_s`. The
/// magnetometer is marked invalid when one of its codes is railed or saturated.
FilterInput filter_input(const cal::HostCalibration& calibration, const RawSample& raw,
                         double t_rel_s);

/// The record flags that the estimator's flags set (kFlagInitialised ... kFlagSampleRejected).
std::uint32_t estimate_flags(const est::Flags& flags);

/// Writes the attitude of `e` into `out` (q, euler_deg, gyro_bias_radps, attitude_std_deg):
/// the quaternion normalised, rotated into `frame`, with w >= 0.
void set_attitude(const est::Estimate& e, NavFrame frame, AttitudeRecord& out);

}  // namespace ahrs::io
