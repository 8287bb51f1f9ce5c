// The driver against a scripted SPI bus that expects exact byte transactions.
#include <gtest/gtest.h>

#include <array>

#include "ahrs/fw/ads8344.hpp"
#include "ahrs/hal/fake/scripted_spi.hpp"

namespace ahrs {
namespace {

using hal::fake::bytes;
using hal::fake::ScriptedSpi;

// The reply bytes a chip gives for codes c0, c1, ... in a 24-clock burst.
std::vector<std::byte> reply(std::initializer_list<std::uint16_t> codes) {
  std::vector<std::byte> rx(3 * codes.size() + 1, std::byte{0});
  std::size_t i = 0;
  for (std::uint16_t c : codes) {
    rx[3 * i + 1] |= std::byte((c >> 9) & 0x7F);
    rx[3 * i + 2] |= std::byte((c >> 1) & 0xFF);
    rx[3 * i + 3] |= std::byte((c & 1) << 7);
    ++i;
  }
  return rx;
}

TEST(Ads8344Scripted, BurstSendsPipelinedControlBytes) {
  ScriptedSpi spi(2);
  spi.expect(1, bytes({0x87, 0, 0, 0xC7, 0, 0, 0x97, 0, 0, 0}), reply({0x1234, 0xFFFE, 0x0001}));
  fw::Ads8344 adc(spi, 1);
  const std::array<std::uint8_t, 3> ch{0, 1, 2};
  std::array<std::uint16_t, 3> codes{};
  ASSERT_TRUE(adc.read_burst(ch, codes).ok());
  EXPECT_EQ(codes[0], 0x1234);
  EXPECT_EQ(codes[1], 0xFFFE);
  EXPECT_EQ(codes[2], 0x0001);
  EXPECT_TRUE(spi.finalize().ok()) << spi.failure();
}

TEST(Ads8344Scripted, BoardPairIsTwoBurstsOfNineteenAndTenBytes) {
  ScriptedSpi spi(2);
  spi.expect(0, bytes({0x87, 0, 0, 0xC7, 0, 0, 0x97, 0, 0, 0xD7, 0, 0, 0xA7, 0, 0, 0xE7, 0, 0, 0}),
             reply({100, 200, 300, 400, 500, 600}));
  spi.expect(1, bytes({0x87, 0, 0, 0xC7, 0, 0, 0x97, 0, 0, 0}), reply({700, 800, 900}));
  fw::AdcPair pair(spi);
  RawSample s{};
  const fw::AdcReadReport rep = pair.read(s);
  ASSERT_TRUE(rep.status.ok());
  EXPECT_EQ(s, (RawSample{{100, 200, 300, 400, 500, 600, 700, 800, 900}}));
  EXPECT_TRUE(spi.finalize().ok()) << spi.failure();
}

TEST(Ads8344Scripted, BusyBitSetIsDataLoss) {
  ScriptedSpi spi(2);
  auto rx = reply({0x4000});
  rx[1] |= std::byte{0x80};  // BUSY clock read high
  spi.expect(0, bytes({0x87, 0, 0, 0}), rx);
  fw::Ads8344 adc(spi, 0);
  const std::array<std::uint8_t, 1> ch{0};
  std::array<std::uint16_t, 1> code{0xAAAA};
  EXPECT_EQ(adc.read_burst(ch, code), Status(StatusCode::kDataLoss));
  EXPECT_EQ(code[0], 0);
  EXPECT_TRUE(spi.finalize().ok()) << spi.failure();
}

TEST(Ads8344Scripted, TrailingBitsAfterD0MustBeZero) {
  ScriptedSpi spi(2);
  auto rx = reply({0x4000});
  rx[3] |= std::byte{0x01};
  spi.expect(0, bytes({0x87, 0, 0, 0}), rx);
  fw::Ads8344 adc(spi, 0);
  const std::array<std::uint8_t, 1> ch{0};
  std::array<std::uint16_t, 1> code{};
  EXPECT_EQ(adc.read_burst(ch, code), Status(StatusCode::kDataLoss));
}

TEST(Ads8344Scripted, TimeoutOnTheBusIsReturned) {
  ScriptedSpi spi(2);
  spi.expect(0, bytes({0xB7, 0, 0, 0}), reply({1}), StatusCode::kDeadlineExceeded);
  fw::Ads8344 adc(spi, 0);
  const std::array<std::uint8_t, 1> ch{6};
  std::array<std::uint16_t, 1> code{};
  EXPECT_EQ(adc.read_burst(ch, code), Status(StatusCode::kDeadlineExceeded));
  EXPECT_TRUE(spi.finalize().ok()) << spi.failure();
}

TEST(Ads8344Scripted, InternalClockIsTwoSessions) {
  ScriptedSpi spi(2);
  spi.expect(0, bytes({0xF6}), {});                            // CH7, SGL, PD = 10
  spi.expect(0, bytes({0, 0, 0}), bytes({0x7F, 0xFF, 0x80}));  // 0 then D15..D0 = 0xFFFF
  fw::Ads8344 adc(spi, 0);
  const Result<std::uint16_t> r =
      adc.read_one(7, fw::Ads8344Input::kSingleEnded, fw::Ads8344PowerMode::kInternalClock);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, 0xFFFF);
  EXPECT_TRUE(spi.finalize().ok()) << spi.failure();
}

TEST(Ads8344Scripted, BadArgumentsTouchNoBus) {
  ScriptedSpi spi(2);
  fw::Ads8344 adc(spi, 0);
  const std::array<std::uint8_t, 1> bad{8};
  std::array<std::uint16_t, 1> code{};
  EXPECT_EQ(adc.read_burst(bad, code), Status(StatusCode::kInvalidArgument));
  std::array<std::uint16_t, 2> wrong_len{};
  const std::array<std::uint8_t, 1> ok{0};
  EXPECT_EQ(adc.read_burst(ok, wrong_len), Status(StatusCode::kInvalidArgument));
  EXPECT_EQ(spi.transfers(), 0u);
  EXPECT_TRUE(spi.finalize().ok());
}

TEST(ScriptedSpi, FinalizeCatchesWrongAndMissingTransactions) {
  ScriptedSpi spi(2);
  spi.expect(0, bytes({0x87, 0, 0, 0}), reply({1}));
  spi.expect(0, bytes({0xC7, 0, 0, 0}), reply({2}));
  const auto tx = bytes({0x97, 0, 0, 0});
  std::array<std::byte, 4> rx{};
  (void)spi.transfer(0, tx, rx);
  EXPECT_FALSE(spi.finalize().ok());
  EXPECT_NE(spi.failure().find("expected"), std::string::npos);
}

}  // namespace
}  // namespace ahrs
