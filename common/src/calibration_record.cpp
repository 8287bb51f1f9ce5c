// The calibration record in flash (layout in calibration_record.hpp).
#include "ahrs/calibration_record.hpp"

#include "ahrs/checksum.hpp"

namespace ahrs {
namespace {

class Writer {
 public:
  explicit Writer(std::span<std::byte> out) : out_(out) {}
  void u8(std::uint8_t v) { out_[pos_++] = static_cast<std::byte>(v); }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    u16(static_cast<std::uint16_t>(v));
    u16(static_cast<std::uint16_t>(v >> 16));
  }
  [[nodiscard]] std::size_t pos() const { return pos_; }

 private:
  std::span<std::byte> out_;
  std::size_t pos_ = 0;
};

class Reader {
 public:
  explicit Reader(std::span<const std::byte> in) : in_(in) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(in_[pos_++]); }
  std::uint16_t u16() {
    const std::uint16_t lo = u8();
    return static_cast<std::uint16_t>(lo | (static_cast<std::uint16_t>(u8()) << 8));
  }
  std::uint32_t u32() {
    const std::uint32_t lo = u16();
    return lo | (static_cast<std::uint32_t>(u16()) << 16);
  }

 private:
  std::span<const std::byte> in_;
  std::size_t pos_ = 0;
};

void write_fields(const CalibrationRecord& rec, Writer& w) {
  w.u32(rec.magic);
  w.u16(rec.version);
  w.u16(rec.size);
  w.u16(rec.flags);
  w.u16(rec.reserved0);
  for (std::int32_t v : rec.null_q15) w.u32(static_cast<std::uint32_t>(v));
  for (std::int32_t v : rec.scale_mant) w.u32(static_cast<std::uint32_t>(v));
  for (std::uint8_t v : rec.scale_shift) w.u8(v);
  for (std::int8_t v : rec.mounting) w.u8(static_cast<std::uint8_t>(v));
  w.u16(rec.reserved1);
}

}  // namespace

std::uint32_t record_crc(std::span<const std::byte> record_bytes) {
  return crc32(record_bytes.first(kRecordSize - 4));
}

CalibrationRecord make_record(const Calibration& cal) {
  CalibrationRecord rec;
  rec.flags = cal.gyro_null_valid ? kRecordFlagGyroNullValid : 0;
  for (std::size_t i = 0; i < kChannelCount; ++i) {
    rec.null_q15[i] = cal.channel[i].null_q15;
    rec.scale_mant[i] = cal.channel[i].scale_mant;
    rec.scale_shift[i] = cal.channel[i].scale_shift;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) rec.mounting[3 * i + j] = cal.mounting.matrix[i][j];
  }
  std::array<std::byte, kRecordSize> bytes{};
  Writer w{bytes};
  write_fields(rec, w);
  rec.crc32 = record_crc(bytes);
  return rec;
}

Result<std::size_t> serialize_raw(const CalibrationRecord& rec, std::span<std::byte> out) {
  if (out.size() < kRecordSize) return StatusCode::kResourceExhausted;
  Writer w{out};
  write_fields(rec, w);
  w.u32(rec.crc32);
  return w.pos();
}

Result<std::size_t> serialize(const Calibration& cal, std::span<std::byte> out) {
  return serialize_raw(make_record(cal), out);
}

Result<Calibration> deserialize(std::span<const std::byte> in) {
  if (in.size() < kRecordHeaderSize) return StatusCode::kDataLoss;
  Reader header{in};
  const std::uint32_t magic = header.u32();
  const std::uint16_t version = header.u16();
  const std::uint16_t size = header.u16();
  if (magic == 0xFFFFFFFFu || magic == 0) return StatusCode::kNotFound;
  if (magic != kRecordMagic) return StatusCode::kDataLoss;
  if (size < kRecordHeaderSize + 4 || size > in.size()) return StatusCode::kDataLoss;
  const std::span<const std::byte> body = in.first(size);
  Reader crc_reader{body.subspan(size - 4)};
  if (crc32(body.first(size - 4u)) != crc_reader.u32()) return StatusCode::kDataLoss;
  if (version != kRecordVersion) return StatusCode::kFailedPrecondition;
  if (size != kRecordSize) return StatusCode::kDataLoss;

  Reader r{body};
  CalibrationRecord rec;
  rec.magic = r.u32();
  rec.version = r.u16();
  rec.size = r.u16();
  rec.flags = r.u16();
  rec.reserved0 = r.u16();
  for (std::int32_t& v : rec.null_q15) v = static_cast<std::int32_t>(r.u32());
  for (std::int32_t& v : rec.scale_mant) v = static_cast<std::int32_t>(r.u32());
  for (std::uint8_t& v : rec.scale_shift) v = r.u8();
  for (std::int8_t& v : rec.mounting) v = static_cast<std::int8_t>(r.u8());
  rec.reserved1 = r.u16();
  if ((rec.flags & ~kRecordFlagGyroNullValid) != 0 || rec.reserved0 != 0 || rec.reserved1 != 0) {
    return StatusCode::kDataLoss;
  }

  Calibration cal;
  for (std::size_t i = 0; i < kChannelCount; ++i) {
    cal.channel[i].null_q15 = rec.null_q15[i];
    cal.channel[i].scale_mant = rec.scale_mant[i];
    cal.channel[i].scale_shift = rec.scale_shift[i];
  }
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) cal.mounting.matrix[i][j] = rec.mounting[3 * i + j];
  }
  cal.gyro_null_valid = (rec.flags & kRecordFlagGyroNullValid) != 0;
  if (Status s = cal.validate(); !s.ok()) return s;
  return cal;
}

}  // namespace ahrs
