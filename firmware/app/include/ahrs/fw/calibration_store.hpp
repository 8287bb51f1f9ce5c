// The calibration record in the board's flash page. The record format (magic, version, size,
// CRC-32, the fixed-point parameters) is common/'s: calibration_record.hpp. This class only puts
// it into a FlashPage and reads it back, mapping deserialize()'s result onto the state the board
// reports:
//
//   kNotFound (erased page)            -> CalibrationState::kMissing
//   kFailedPrecondition (other version) -> CalibrationState::kBadVersion
//   anything else (CRC, magic, ranges)  -> CalibrationState::kBadCrc
//
// A board whose record is not kValid streams raw frames all the same and says so in its status.
#pragma once

#include <cstddef>
#include <span>

#include "ahrs/board_status.hpp"
#include "ahrs/calibration.hpp"
#include "ahrs/calibration_record.hpp"
#include "ahrs/hal/flash.hpp"
#include "ahrs/status.hpp"

namespace ahrs::fw {

class CalibrationStore {
 public:
  /// Reads the record from offset 0 of `page` and sets state(). Returns ok when valid,
  /// otherwise deserialize()'s status or the flash error.
  Status load(const hal::FlashPage& page);

  /// Serialises `cal`, erases the page, programs, reads back and reloads. kInvalidArgument /
  /// kOutOfRange when `cal` is not valid (nothing is erased then), kDataLoss when the read-back
  /// differs, flash errors as they come.
  Status store(hal::FlashPage& page, const ahrs::Calibration& cal);

  /// Same with a record already serialised (e.g. produced by `ahrs calibrate` on the host); it
  /// is checked with deserialize() before the page is touched.
  Status store_bytes(hal::FlashPage& page, std::span<const std::byte> record);

  [[nodiscard]] ahrs::CalibrationState state() const { return state_; }
  /// The calibration; meaningful only when state() is kValid.
  [[nodiscard]] const ahrs::Calibration& calibration() const { return cal_; }

 private:
  ahrs::CalibrationState state_ = ahrs::CalibrationState::kMissing;
  ahrs::Calibration cal_{};
};

}  // namespace ahrs::fw
