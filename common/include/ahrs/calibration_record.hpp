// The calibration record in the board's flash: a Calibration (calibration.hpp) with a magic, a
// version, its size and a CRC-32. The firmware reads it at start-up; a board without a valid
// record still streams raw frames. The host can produce the bytes (ahrs calibrate) for
// the board's flash.
//
// Byte layout, version 1, 108 bytes, all integers little-endian (serialize() writes the bytes
// explicitly, so the layout does not depend on the host's endianness or padding):
//
//   offset size  field
//        0    4  magic        0x4C414341 (bytes 'A' 'C' 'A' 'L')
//        4    2  version      1
//        6    2  size         108 (total bytes including the CRC)
//        8    2  flags        bit 0: gyro nulls valid (else measured at start-up); others 0
//       10    2  reserved     0
//       12   36  null_q15[9]      int32, Q16.15 code units (calibration.hpp)
//       48   36  scale_mant[9]    int32, [2^30, 2^31)
//       84    9  scale_shift[9]   uint8, 1..62
//       93    9  mounting[3][3]   int8, row-major, -1/0/+1
//      102    2  reserved     0
//      104    4  crc32        CRC-32/ISO-HDLC (reflected polynomial 0xEDB88320, init and final
//                             XOR 0xFFFFFFFF; crc32("123456789") = 0xCBF43926, checksum.hpp) of
//                             bytes 0 .. size-5
//
// deserialize() checks, in this order, and returns:
//   kDataLoss           fewer bytes than a header (12) or than the record's size field
//   kNotFound           erased flash (magic 0xFFFFFFFF or 0x00000000): no record
//   kDataLoss           wrong magic, size field outside 16..bytes, or CRC mismatch
//   kFailedPrecondition a valid record (CRC ok) of another version
//   kDataLoss           a version-1 record whose size is not 108 or whose reserved bits are set
//   kOutOfRange / kInvalidArgument  parameters outside their ranges (Calibration::validate())
// These map onto the board status' CalibrationState: kNotFound -> kMissing, kDataLoss -> kBadCrc,
// kFailedPrecondition -> kBadVersion.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/calibration.hpp"
#include "ahrs/status.hpp"

namespace ahrs {

inline constexpr std::uint32_t kRecordMagic = 0x4C414341u;  // "ACAL" little-endian
inline constexpr std::uint16_t kRecordVersion = 1;
inline constexpr std::size_t kRecordSize = 108;
inline constexpr std::size_t kRecordHeaderSize = 12;
inline constexpr std::uint16_t kRecordFlagGyroNullValid = 0x0001;

/// The record as a packed plain struct, field for field the byte layout above (host byte order
/// in memory; serialize()/deserialize() convert). No padding, checked below.
struct CalibrationRecord {
  std::uint32_t magic = kRecordMagic;
  std::uint16_t version = kRecordVersion;
  std::uint16_t size = kRecordSize;
  std::uint16_t flags = 0;
  std::uint16_t reserved0 = 0;
  std::int32_t null_q15[kChannelCount] = {};
  std::int32_t scale_mant[kChannelCount] = {};
  std::uint8_t scale_shift[kChannelCount] = {};
  std::int8_t mounting[9] = {};
  std::uint16_t reserved1 = 0;
  std::uint32_t crc32 = 0;
};
static_assert(sizeof(CalibrationRecord) == kRecordSize, "record layout must have no padding");
static_assert(alignof(CalibrationRecord) == 4);
static_assert(offsetof(CalibrationRecord, null_q15) == 12);
static_assert(offsetof(CalibrationRecord, scale_mant) == 48);
static_assert(offsetof(CalibrationRecord, scale_shift) == 84);
static_assert(offsetof(CalibrationRecord, mounting) == 93);
static_assert(offsetof(CalibrationRecord, reserved1) == 102);
static_assert(offsetof(CalibrationRecord, crc32) == 104);

/// The record of a calibration (CRC filled in). The calibration should be valid; serialize()
/// writes whatever it is given so that tests can craft bad records.
CalibrationRecord make_record(const Calibration& cal);

/// Writes the record's kRecordSize bytes (little-endian) with a freshly computed CRC.
/// kResourceExhausted when `out` is shorter than kRecordSize. Returns the bytes written.
Result<std::size_t> serialize(const Calibration& cal, std::span<std::byte> out);

/// Writes the fields of `rec` as they are (including its crc32 field), for tests and tools.
Result<std::size_t> serialize_raw(const CalibrationRecord& rec, std::span<std::byte> out);

/// Reads and checks a record (see the order of checks above).
Result<Calibration> deserialize(std::span<const std::byte> in);

/// The CRC of a record's bytes 0 .. kRecordSize-5 as serialize() computes it.
std::uint32_t record_crc(std::span<const std::byte> record_bytes);

}  // namespace ahrs
