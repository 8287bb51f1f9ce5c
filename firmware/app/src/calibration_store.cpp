// The calibration record in flash (see the header).
#include "ahrs/fw/calibration_store.hpp"

#include <algorithm>
#include <array>

namespace ahrs::fw {
namespace {

ahrs::CalibrationState state_of(Status s) {
  if (s.ok()) return ahrs::CalibrationState::kValid;
  if (s.code() == StatusCode::kNotFound) return ahrs::CalibrationState::kMissing;
  if (s.code() == StatusCode::kFailedPrecondition) return ahrs::CalibrationState::kBadVersion;
  return ahrs::CalibrationState::kBadCrc;
}

}  // namespace

Status CalibrationStore::load(const hal::FlashPage& page) {
  state_ = ahrs::CalibrationState::kMissing;
  cal_ = ahrs::Calibration{};
  if (page.size_bytes() < ahrs::kRecordSize) return StatusCode::kOutOfRange;
  std::array<std::byte, ahrs::kRecordSize> buf{};
  if (Status s = page.read(0, buf); !s.ok()) return s;
  const Result<ahrs::Calibration> r = ahrs::deserialize(buf);
  state_ = state_of(r.status());
  if (!r.ok()) return r.status();
  cal_ = *r;
  return Status::Ok();
}

Status CalibrationStore::store_bytes(hal::FlashPage& page, std::span<const std::byte> record) {
  if (record.size() != ahrs::kRecordSize) return StatusCode::kInvalidArgument;
  if (const Result<ahrs::Calibration> r = ahrs::deserialize(record); !r.ok()) return r.status();
  if (page.size_bytes() < record.size()) return StatusCode::kOutOfRange;
  if (Status s = page.erase(); !s.ok()) {
    (void)load(page);
    return s;
  }
  if (Status s = page.program(0, record); !s.ok()) {
    (void)load(page);
    return s;
  }
  // Read back: a weak cell or an interrupted write must not pass unnoticed.
  std::array<std::byte, ahrs::kRecordSize> back{};
  if (Status s = page.read(0, back); !s.ok()) return s;
  const bool same = std::equal(record.begin(), record.end(), back.begin());
  const Status loaded = load(page);
  if (!same) return StatusCode::kDataLoss;
  return loaded;
}

Status CalibrationStore::store(hal::FlashPage& page, const ahrs::Calibration& c) {
  if (Status s = c.validate(); !s.ok()) return s;
  std::array<std::byte, ahrs::kRecordSize> buf{};
  const Result<std::size_t> n = ahrs::serialize(c, buf);
  if (!n.ok()) return n.status();
  return store_bytes(page, std::span<const std::byte>(buf.data(), *n));
}

}  // namespace ahrs::fw
