// The board's calibration record (the fixed-point Calibration of calibration_record.hpp) back as
// a calibration file (schema v1, calibration_file.hpp): what `ahrs board read-calibration`
// writes. The record holds nulls and scales, not the file's max/min codes; this finds the codes
// (and g or the field when the default does not fit) that give exactly the record's parameters,
// and checks that the file computes back to the record, bit for bit.
#pragma once

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/calibration.hpp"
#include "ahrs/host/expected.hpp"

namespace ahrs::cal {

/// A file whose fixed-point form is `fixed`. kInvalidArgument (naming the channel) when no
/// schema-v1 file computes to it (a record not written from such a file).
host::Expected<CalibrationFile> file_from_record(const Calibration& fixed);

}  // namespace ahrs::cal
