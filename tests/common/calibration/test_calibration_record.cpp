// The flash calibration record: layout, round trip, every corruption detected, version checks.
#include "ahrs/calibration_record.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <vector>

#include "ahrs/checksum.hpp"

namespace ahrs {
namespace {

using Bytes = std::array<std::byte, kRecordSize>;

Calibration sample_calibration(bool gyro_null_valid, int variant = 0) {
  CalibrationInput in;
  in.accel_max = {40000, static_cast<std::uint16_t>(40500 + variant), 39800};
  in.accel_min = {24000, 24300, 25000};
  in.mag_max = {36000, 36500, 65535};
  in.mag_min = {30000, 29800, 65534};
  in.gyro_sensitivity_nv_per_dps = {670'000, 12'500'000, 1};
  if (gyro_null_valid) in.gyro_null_q15 = std::array<std::int32_t, 3>{0, kNullMaxQ15, 12345678};
  in.mounting.matrix = {{{0, 1, 0}, {-1, 0, 0}, {0, 0, 1}}};
  auto cal = compute_calibration(in);
  EXPECT_TRUE(cal.ok());
  return *cal;
}

Bytes serialized(const Calibration& cal) {
  Bytes b{};
  auto n = serialize(cal, b);
  EXPECT_TRUE(n.ok());
  EXPECT_EQ(*n, kRecordSize);
  return b;
}

std::uint32_t le32(const Bytes& b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | static_cast<std::uint32_t>(b[at + 1]) << 8 |
         static_cast<std::uint32_t>(b[at + 2]) << 16 | static_cast<std::uint32_t>(b[at + 3]) << 24;
}

void put_le32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::byte>(v >> (8 * i));
}

TEST(CalibrationRecord, RoundTrip) {
  for (bool valid : {false, true}) {
    for (int variant = 0; variant < 20; ++variant) {
      const Calibration cal = sample_calibration(valid, variant);
      const Bytes b = serialized(cal);
      auto back = deserialize(b);
      ASSERT_TRUE(back.ok()) << back.status().str();
      EXPECT_EQ(*back, cal);
      EXPECT_EQ(back->gyro_null_valid, valid);
    }
  }
}

TEST(CalibrationRecord, ByteLayoutLittleEndian) {
  const Calibration cal = sample_calibration(true);
  const Bytes b = serialized(cal);
  EXPECT_EQ(static_cast<char>(b[0]), 'A');
  EXPECT_EQ(static_cast<char>(b[1]), 'C');
  EXPECT_EQ(static_cast<char>(b[2]), 'A');
  EXPECT_EQ(static_cast<char>(b[3]), 'L');
  EXPECT_EQ(static_cast<int>(b[4]), 1);
  EXPECT_EQ(static_cast<int>(b[5]), 0);
  EXPECT_EQ(static_cast<int>(b[6]), 108);
  EXPECT_EQ(static_cast<int>(b[7]), 0);
  EXPECT_EQ(static_cast<int>(b[8]), 1);  // gyro null valid
  for (std::size_t i = 0; i < kChannelCount; ++i) {
    EXPECT_EQ(le32(b, 12 + 4 * i), static_cast<std::uint32_t>(cal.channel[i].null_q15));
    EXPECT_EQ(le32(b, 48 + 4 * i), static_cast<std::uint32_t>(cal.channel[i].scale_mant));
    EXPECT_EQ(static_cast<int>(b[84 + i]), cal.channel[i].scale_shift);
  }
  EXPECT_EQ(static_cast<std::int8_t>(b[93 + 1]), 1);   // mounting[0][1]
  EXPECT_EQ(static_cast<std::int8_t>(b[93 + 3]), -1);  // mounting[1][0]
  // CRC-32/ISO-HDLC over bytes 0..103, stored little-endian: the CRC of the whole record is then
  // the algorithm's fixed residue 0x2144DF1C (an independent check of the polynomial, init and
  // final XOR).
  EXPECT_EQ(le32(b, 104), crc32(std::span<const std::byte>(b).first(104)));
  EXPECT_EQ(crc32(std::span<const std::byte>(b)), 0x2144DF1Cu);
  EXPECT_EQ(make_record(cal).crc32, le32(b, 104));
}

TEST(CalibrationRecord, EveryByteCorruptionDetected) {
  const Bytes good = serialized(sample_calibration(true));
  for (std::size_t i = 0; i < kRecordSize; ++i) {
    for (unsigned x : {0x01u, 0x80u, 0xFFu, 0x5Au}) {
      Bytes b = good;
      b[i] ^= static_cast<std::byte>(x);
      auto r = deserialize(b);
      ASSERT_FALSE(r.ok()) << "byte " << i << " xor " << x;
      EXPECT_EQ(r.status().code(), StatusCode::kDataLoss) << "byte " << i << " xor " << x;
    }
  }
}

TEST(CalibrationRecord, VersionMismatchWithValidCrc) {
  Bytes b = serialized(sample_calibration(false));
  b[4] = std::byte{2};
  put_le32(b, 104, record_crc(b));
  EXPECT_EQ(deserialize(b).status().code(), StatusCode::kFailedPrecondition);
  b[4] = std::byte{0};
  put_le32(b, 104, record_crc(b));
  EXPECT_EQ(deserialize(b).status().code(), StatusCode::kFailedPrecondition);
  // A (future) record of another size and version: its CRC sits at its own end.
  std::vector<std::byte> longer(140, std::byte{0});
  std::memcpy(longer.data(), b.data(), 8);
  longer[4] = std::byte{3};
  longer[6] = std::byte{140};
  const std::uint32_t crc = crc32(std::span<const std::byte>(longer).first(136));
  for (int i = 0; i < 4; ++i) longer[136 + i] = static_cast<std::byte>(crc >> (8 * i));
  EXPECT_EQ(deserialize(longer).status().code(), StatusCode::kFailedPrecondition);
}

TEST(CalibrationRecord, ErasedTruncatedAndShortBuffers) {
  Bytes erased;
  erased.fill(std::byte{0xFF});
  EXPECT_EQ(deserialize(erased).status().code(), StatusCode::kNotFound);
  Bytes zeros{};
  EXPECT_EQ(deserialize(zeros).status().code(), StatusCode::kNotFound);
  const Bytes good = serialized(sample_calibration(true));
  for (std::size_t n = 0; n < kRecordSize; ++n) {
    EXPECT_EQ(deserialize(std::span<const std::byte>(good).first(n)).status().code(),
              StatusCode::kDataLoss)
        << n;
  }
  // Trailing bytes (a larger flash page) are fine.
  std::vector<std::byte> page(2048, std::byte{0xFF});
  std::memcpy(page.data(), good.data(), kRecordSize);
  EXPECT_TRUE(deserialize(page).ok());
  std::array<std::byte, kRecordSize - 1> small{};
  EXPECT_EQ(serialize(sample_calibration(true), small).status().code(),
            StatusCode::kResourceExhausted);
}

TEST(CalibrationRecord, BadParametersWithValidCrcRejected) {
  const Calibration cal = sample_calibration(true);
  {
    CalibrationRecord rec = make_record(cal);
    rec.scale_shift[4] = 63;
    Bytes b{};
    ASSERT_TRUE(serialize_raw(rec, b).ok());
    put_le32(b, 104, record_crc(b));
    EXPECT_EQ(deserialize(b).status().code(), StatusCode::kOutOfRange);
  }
  {
    CalibrationRecord rec = make_record(cal);
    rec.null_q15[0] = -5;
    Bytes b{};
    ASSERT_TRUE(serialize_raw(rec, b).ok());
    put_le32(b, 104, record_crc(b));
    EXPECT_EQ(deserialize(b).status().code(), StatusCode::kOutOfRange);
  }
  {
    CalibrationRecord rec = make_record(cal);
    rec.mounting[0] = 1;  // row 0 now has two non-zeros
    Bytes b{};
    ASSERT_TRUE(serialize_raw(rec, b).ok());
    put_le32(b, 104, record_crc(b));
    EXPECT_EQ(deserialize(b).status().code(), StatusCode::kInvalidArgument);
  }
  {
    CalibrationRecord rec = make_record(cal);
    rec.flags = 0x8001;  // unknown flag bit
    Bytes b{};
    ASSERT_TRUE(serialize_raw(rec, b).ok());
    put_le32(b, 104, record_crc(b));
    EXPECT_EQ(deserialize(b).status().code(), StatusCode::kDataLoss);
  }
  {
    CalibrationRecord rec = make_record(cal);  // raw serialisation keeps a stale CRC
    rec.scale_mant[2] += 1;
    Bytes b{};
    ASSERT_TRUE(serialize_raw(rec, b).ok());
    EXPECT_EQ(deserialize(b).status().code(), StatusCode::kDataLoss);
  }
}

}  // namespace
}  // namespace ahrs
