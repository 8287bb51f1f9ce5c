// The calibration record in flash: missing, valid, bad CRC, bad version, failed writes; raw
// frames stream whatever the state.
#include <gtest/gtest.h>

#include <array>

#include "ahrs/calibration_record.hpp"
#include "ahrs/checksum.hpp"
#include "app_fixture.hpp"

namespace ahrs {
namespace {

using test::FakeBoard;

ahrs::Calibration a_calibration() {
  ahrs::CalibrationInput in;
  in.accel_max = {45875, 45900, 45850};
  in.accel_min = {19661, 19600, 19700};
  in.mag_max = {45000, 45100, 44900};
  in.mag_min = {20000, 20100, 19900};
  in.gyro_sensitivity_nv_per_dps = {12'500'000, 12'500'000, 12'500'000};
  const Result<ahrs::Calibration> c = ahrs::compute_calibration(in);
  EXPECT_TRUE(c.ok());
  return *c;
}

TEST(CalibrationStore, ErasedFlashIsMissing) {
  hal::fake::MemoryFlash flash(256);
  fw::CalibrationStore store;
  EXPECT_EQ(store.load(flash), Status(StatusCode::kNotFound));
  EXPECT_EQ(store.state(), ahrs::CalibrationState::kMissing);
}

TEST(CalibrationStore, StoreThenLoadRoundTrips) {
  hal::fake::MemoryFlash flash(256);
  fw::CalibrationStore store;
  const ahrs::Calibration c = a_calibration();
  ASSERT_TRUE(store.store(flash, c).ok());
  EXPECT_EQ(store.state(), ahrs::CalibrationState::kValid);
  fw::CalibrationStore fresh;
  ASSERT_TRUE(fresh.load(flash).ok());
  EXPECT_EQ(fresh.state(), ahrs::CalibrationState::kValid);
  EXPECT_EQ(fresh.calibration(), c);
  EXPECT_EQ(flash.erases(), 1u);
}

TEST(CalibrationStore, CorruptByteIsBadCrc) {
  hal::fake::MemoryFlash flash(256);
  fw::CalibrationStore store;
  ASSERT_TRUE(store.store(flash, a_calibration()).ok());
  flash.memory()[40] ^= std::byte{0x10};
  EXPECT_EQ(store.load(flash), Status(StatusCode::kDataLoss));
  EXPECT_EQ(store.state(), ahrs::CalibrationState::kBadCrc);
}

TEST(CalibrationStore, OtherVersionWithGoodCrcIsBadVersion) {
  hal::fake::MemoryFlash flash(256);
  fw::CalibrationStore store;
  ASSERT_TRUE(store.store(flash, a_calibration()).ok());
  auto& m = flash.memory();
  m[4] = std::byte{2};  // version 2
  const std::uint32_t crc =
      ahrs::record_crc(std::span<const std::byte>(m.data(), ahrs::kRecordSize));
  for (int i = 0; i < 4; ++i) m[104 + i] = std::byte((crc >> (8 * i)) & 0xFF);
  EXPECT_EQ(store.load(flash), Status(StatusCode::kFailedPrecondition));
  EXPECT_EQ(store.state(), ahrs::CalibrationState::kBadVersion);
}

TEST(CalibrationStore, WeakCellIsCaughtByReadBack) {
  hal::fake::MemoryFlash flash(256);
  flash.flip_after_program(20, 3);
  fw::CalibrationStore store;
  EXPECT_EQ(store.store(flash, a_calibration()), Status(StatusCode::kDataLoss));
  EXPECT_NE(store.state(), ahrs::CalibrationState::kValid);
}

TEST(CalibrationStore, FailedEraseLeavesOldRecord) {
  hal::fake::MemoryFlash flash(256);
  fw::CalibrationStore store;
  ASSERT_TRUE(store.store(flash, a_calibration()).ok());
  flash.fail_erase(StatusCode::kDeadlineExceeded);
  ahrs::Calibration other = a_calibration();
  other.channel[0].null_q15 += 100;
  EXPECT_EQ(store.store(flash, other), Status(StatusCode::kDeadlineExceeded));
  EXPECT_EQ(store.state(), ahrs::CalibrationState::kValid);
  EXPECT_EQ(store.calibration(), a_calibration());
}

TEST(CalibrationStore, InvalidCalibrationTouchesNothing) {
  hal::fake::MemoryFlash flash(256);
  fw::CalibrationStore store;
  ahrs::Calibration bad = a_calibration();
  bad.mounting.matrix[0][0] = 2;
  EXPECT_FALSE(store.store(flash, bad).ok());
  EXPECT_EQ(flash.erases(), 0u);
  std::array<std::byte, 7> short_record{};
  EXPECT_EQ(store.store_bytes(flash, short_record), Status(StatusCode::kInvalidArgument));
}

TEST(AppCalibration, RawFramesStreamWithoutRecordAndStateIsReported) {
  for (int variant = 0; variant < 3; ++variant) {
    FakeBoard b;
    ahrs::CalibrationState expected = ahrs::CalibrationState::kMissing;
    if (variant >= 1) {
      fw::CalibrationStore s;
      ASSERT_TRUE(s.store(b.flash, a_calibration()).ok());
      expected = ahrs::CalibrationState::kValid;
    }
    if (variant == 2) {
      b.flash.memory()[60] ^= std::byte{1};
      expected = ahrs::CalibrationState::kBadCrc;
    }
    fw::App app(b.hal(), fw::AppConfig{});
    ASSERT_TRUE(app.start().ok());
    EXPECT_EQ(app.calibration_state(), expected) << variant;
    b.clock.advance_us(1'005'000, [&] { app.poll(); });
    const test::Decoded d = test::decode(b.uart.written_text());
    EXPECT_EQ(d.frames.size(), 100u) << variant;
    ASSERT_EQ(d.status.size(), 1u);
    EXPECT_EQ(d.status[0].calibration_state, expected) << variant;
  }
}

TEST(AppCalibration, StoreAtRunTimeIsAdopted) {
  FakeBoard b;
  fw::App app(b.hal(), fw::AppConfig{});
  ASSERT_TRUE(app.start().ok());
  EXPECT_EQ(app.calibration_state(), ahrs::CalibrationState::kMissing);
  ASSERT_TRUE(app.store_calibration(a_calibration()).ok());
  EXPECT_EQ(app.calibration_state(), ahrs::CalibrationState::kValid);
  EXPECT_EQ(app.board_status().calibration_state, ahrs::CalibrationState::kValid);
}

}  // namespace
}  // namespace ahrs
