// The driver against the emulator: every channel of both chips, both input modes, the power
// modes, and each injected fault. The emulator is written from the datasheet independently of
// the driver, so a wrong control byte, a wrong channel table or a bit misalignment fails here.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "../board_wiring.hpp"
#include "ahrs/fw/ads8344.hpp"
#include "ahrs/sim/ads8344_emulator.hpp"
#include "ahrs/sim/spi_slave.hpp"

namespace ahrs {
namespace {

using fw::Ads8344;
using fw::Ads8344Input;
using fw::Ads8344PowerMode;
using sim::Ads8344Emulator;
using sim::MisoFault;
using sim::SimulatedSpiBus;

// Distinct voltages on every input of both chips: chip c, channel k.
double volts(int chip, int k) { return 0.3 + 0.55 * k + 0.07 * chip; }

class Ads8344Emulated : public ::testing::Test {
 protected:
  Ads8344Emulated() : chip0_(5.0, 11), chip1_(5.0, 12) {
    bus_.attach(0, chip0_);
    bus_.attach(1, chip1_);
    for (int k = 0; k < 8; ++k) {
      chip0_.set_input(k, volts(0, k));
      chip1_.set_input(k, volts(1, k));
    }
  }
  Ads8344Emulator& emu(int c) { return c == 0 ? chip0_ : chip1_; }

  SimulatedSpiBus bus_;
  Ads8344Emulator chip0_;
  Ads8344Emulator chip1_;
};

TEST(Ads8344Emulator, CodeIsStraightBinaryOfVref) {
  Ads8344Emulator e(5.0);
  EXPECT_EQ(e.code_for(0.0), 0);
  EXPECT_EQ(e.code_for(-1.0), 0);
  EXPECT_EQ(e.code_for(2.5), 32768);
  EXPECT_EQ(e.code_for(5.0), 65535);
  EXPECT_EQ(e.code_for(5.0 / 65536.0 * 1234.5), 1234);
  EXPECT_EQ(e.code_for(std::nan("")), 0);
}

TEST(Ads8344Emulator, ResultIsOneClockLateRelativeToBytes) {
  // Datasheet timing by hand, no driver: control byte for CH0 single-ended external clock
  // (1 000 0 1 11 = 0x87), then clock 9 is BUSY (0), clocks 10-25 carry D15..D0.
  Ads8344Emulator e(5.0);
  e.set_input(0, 5.0 / 65536.0 * (0x8001 + 0.5));  // code 0x8001: D15 and D0 set
  e.select();
  EXPECT_EQ(e.exchange(0x87), 0x00);
  EXPECT_EQ(e.exchange(0x00), 0x40);  // 0 (BUSY) then D15=1 D14..D9=0
  EXPECT_EQ(e.exchange(0x00), 0x00);  // D8..D1
  EXPECT_EQ(e.exchange(0x00), 0x80);  // D0 then zeros
  e.deselect();
  EXPECT_EQ(e.counters().conversions, 1u);
  EXPECT_EQ(e.counters().results_completed, 1u);
  EXPECT_EQ(e.counters().aborted, 0u);
}

TEST(Ads8344Emulator, StartBitWhileConvertingIsIgnoredAndCounted) {
  Ads8344Emulator e(5.0);
  e.set_input(0, 1.0);
  e.set_input(1, 2.0);
  e.select();
  (void)e.exchange(0x87);
  (void)e.exchange(0xC7);  // too early: the chip is still converting CH0
  (void)e.exchange(0x00);
  (void)e.exchange(0x00);
  e.deselect();
  EXPECT_EQ(e.counters().conversions, 1u);
  EXPECT_GT(e.counters().ignored_din_ones, 0u);
}

TEST(Ads8344Emulator, CsHighAbortsConversion) {
  Ads8344Emulator e(5.0);
  e.select();
  (void)e.exchange(0x87);
  (void)e.exchange(0x00);
  e.deselect();
  EXPECT_EQ(e.counters().aborted, 1u);
  EXPECT_EQ(e.counters().results_completed, 0u);
}

TEST(Ads8344Emulator, ReservedPowerModeGivesNoData) {
  Ads8344Emulator e(5.0);
  e.set_input(0, 3.0);
  e.select();
  (void)e.exchange(0x85);  // PD = 01 (reserved)
  EXPECT_EQ(e.exchange(0x00), 0x00);
  EXPECT_EQ(e.exchange(0x00), 0x00);
  EXPECT_EQ(e.exchange(0x00), 0x00);
  e.deselect();
  EXPECT_EQ(e.counters().reserved_mode, 1u);
}

TEST(Ads8344Driver, ControlBytesMatchTheDatasheetTable) {
  // Single-ended, external clock: the well-known sequence for CH0..CH7.
  const std::array<int, 8> expected{0x87, 0xC7, 0x97, 0xD7, 0xA7, 0xE7, 0xB7, 0xF7};
  for (std::uint8_t ch = 0; ch < 8; ++ch) {
    EXPECT_EQ(static_cast<int>(fw::ads8344_control(ch, Ads8344Input::kSingleEnded,
                                                   Ads8344PowerMode::kExternalClock)),
              expected[ch])
        << "channel " << int(ch);
  }
  EXPECT_EQ(static_cast<int>(fw::ads8344_control(0, Ads8344Input::kDifferential,
                                                 Ads8344PowerMode::kPowerDownBetween)),
            0x80);
  EXPECT_EQ(static_cast<int>(fw::ads8344_control(3, Ads8344Input::kDifferential,
                                                 Ads8344PowerMode::kInternalClock)),
            0xD2);  // A2A1A0 = 101: CH3 +, CH2 -
}

TEST_F(Ads8344Emulated, EveryChannelOfBothChipsSingleEnded) {
  for (int c = 0; c < 2; ++c) {
    Ads8344 adc(bus_, static_cast<std::uint8_t>(c));
    for (std::uint8_t k = 0; k < 8; ++k) {
      const Result<std::uint16_t> r =
          adc.read_one(k, Ads8344Input::kSingleEnded, Ads8344PowerMode::kExternalClock);
      ASSERT_TRUE(r.ok()) << r.status().str();
      EXPECT_EQ(*r, emu(c).code_for(volts(c, k))) << "chip " << c << " channel " << int(k);
    }
  }
}

TEST_F(Ads8344Emulated, BurstOfAllEightChannelsInOneSession) {
  for (int c = 0; c < 2; ++c) {
    Ads8344 adc(bus_, static_cast<std::uint8_t>(c));
    const std::array<std::uint8_t, 8> chans{7, 6, 5, 4, 3, 2, 1, 0};  // any order
    std::array<std::uint16_t, 8> codes{};
    ASSERT_TRUE(adc.read_burst(chans, codes).ok());
    for (std::size_t i = 0; i < 8; ++i)
      EXPECT_EQ(codes[i], emu(c).code_for(volts(c, chans[i]))) << "chip " << c << " slot " << i;
    EXPECT_EQ(emu(c).counters().ignored_din_ones, 0u);  // 24 clocks per conversion: never early
    EXPECT_EQ(emu(c).counters().aborted, 0u);
  }
  EXPECT_EQ(bus_.bytes_clocked(), 2u * (3 * 8 + 1));
}

TEST_F(Ads8344Emulated, DifferentialPairsBothPolarities) {
  Ads8344 adc(bus_, 1);
  for (std::uint8_t plus = 0; plus < 8; ++plus) {
    const double diff = volts(1, plus) - volts(1, plus ^ 1);
    const Result<std::uint16_t> r =
        adc.read_one(plus, Ads8344Input::kDifferential, Ads8344PowerMode::kExternalClock);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(*r, chip1_.code_for(diff)) << "+IN channel " << int(plus);
  }
}

TEST_F(Ads8344Emulated, PowerDownBetweenConversionsFirstResultValid) {
  Ads8344 adc(bus_, 0);
  const Result<std::uint16_t> r =
      adc.read_one(4, Ads8344Input::kSingleEnded, Ads8344PowerMode::kPowerDownBetween);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, chip0_.code_for(volts(0, 4)));
  EXPECT_TRUE(chip0_.powered_down());
  EXPECT_EQ(chip0_.counters().power_downs, 1u);
  const Result<std::uint16_t> r2 =
      adc.read_one(5, Ads8344Input::kSingleEnded, Ads8344PowerMode::kExternalClock);
  ASSERT_TRUE(r2.ok());
  EXPECT_FALSE(chip0_.powered_down());
}

TEST_F(Ads8344Emulated, InternalClockModeReadsInTheNextSession) {
  Ads8344 adc(bus_, 1);
  const Result<std::uint16_t> r =
      adc.read_one(6, Ads8344Input::kSingleEnded, Ads8344PowerMode::kInternalClock);
  ASSERT_TRUE(r.ok()) << r.status().str();
  EXPECT_EQ(*r, chip1_.code_for(volts(1, 6)));
  EXPECT_EQ(chip1_.counters().internal_clock, 1u);
}

TEST_F(Ads8344Emulated, ReservedModeRefusedByDriver) {
  Ads8344 adc(bus_, 0);
  EXPECT_EQ(adc.read_one(0, Ads8344Input::kSingleEnded, Ads8344PowerMode::kReserved).status(),
            Status(StatusCode::kInvalidArgument));
  EXPECT_EQ(bus_.transfers(), 0u);
}

TEST_F(Ads8344Emulated, BoardPairReadsTheChannelMap) {
  fw::AdcPair pair(bus_);
  RawSample s{};
  const fw::AdcReadReport rep = pair.read(s);
  ASSERT_TRUE(rep.status.ok());
  EXPECT_EQ(rep.failed_chips, 0);
  EXPECT_EQ(rep.railed_channels, 0);
  // Each channel reads the input the schematic wires to it (board_wiring.hpp, not the map).
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    const test::SchematicPin& pin = test::kSchematicWiring[ch];
    EXPECT_EQ(s.codes[ch], emu(pin.chip).code_for(volts(pin.chip, pin.input))) << "channel " << ch;
  }
  EXPECT_EQ(bus_.bytes_clocked(), fw::AdcPair::kBytesPerSampleSet);
  EXPECT_EQ(fw::AdcPair::kBytesPerSampleSet, 29u);
}

TEST(BoardChannelMap, IsTheSchematicWiring) {
  for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
    EXPECT_EQ(fw::kBoardChannelMap.entries[ch].chip, test::kSchematicWiring[ch].chip)
        << "channel " << ch;
    EXPECT_EQ(fw::kBoardChannelMap.entries[ch].input, test::kSchematicWiring[ch].input)
        << "channel " << ch;
  }
}

TEST_F(Ads8344Emulated, MisoStuckHighIsDataLoss) {
  chip0_.set_miso_fault(MisoFault::kStuckHigh);
  fw::AdcPair pair(bus_);
  RawSample s{};
  const fw::AdcReadReport rep = pair.read(s);
  EXPECT_EQ(rep.status, Status(StatusCode::kDataLoss));
  EXPECT_EQ(rep.failed_chips, 0b01);
  for (std::size_t ch = 0; ch < 6; ++ch) EXPECT_EQ(s.codes[ch], 0) << "no stale or 0xFFFF codes";
  // Chip 1 unaffected.
  EXPECT_EQ(s.codes[6], chip1_.code_for(volts(1, 0)));
}

TEST_F(Ads8344Emulated, MisoStuckLowIsUnavailable) {
  chip1_.set_miso_fault(MisoFault::kStuckLow);
  fw::AdcPair pair(bus_);
  RawSample s{};
  const fw::AdcReadReport rep = pair.read(s);
  EXPECT_EQ(rep.status, Status(StatusCode::kUnavailable));
  EXPECT_EQ(rep.failed_chips, 0b10);
  EXPECT_EQ(s.codes[0], chip0_.code_for(volts(0, 0)));
}

TEST_F(Ads8344Emulated, FloatingMisoIsDetectedEveryTime) {
  chip0_.set_miso_fault(MisoFault::kFloating);
  Ads8344 adc(bus_, 0);
  const std::array<std::uint8_t, 6> chans{0, 1, 2, 3, 4, 5};
  std::array<std::uint16_t, 6> codes{};
  for (int i = 0; i < 200; ++i) {
    const Status s = adc.read_burst(chans, codes);
    EXPECT_FALSE(s.ok()) << "iteration " << i;
  }
}

TEST_F(Ads8344Emulated, DeadAndSaturatedChannelsAreRailedNotFailed) {
  chip0_.set_dead_channel(4);       // gyro Y
  chip1_.set_saturated_channel(2);  // mag Z
  fw::AdcPair pair(bus_);
  RawSample s{};
  const fw::AdcReadReport rep = pair.read(s);
  ASSERT_TRUE(rep.status.ok());
  EXPECT_EQ(s[Channel::kGyroY], 0);
  EXPECT_EQ(s[Channel::kMagZ], 65535);
  EXPECT_EQ(rep.railed_channels, (1u << index(Channel::kGyroY)) | (1u << index(Channel::kMagZ)));
  EXPECT_EQ(s[Channel::kGyroX], chip0_.code_for(volts(0, 3)));
}

TEST_F(Ads8344Emulated, AbsentChipReadsPullUpAndFails) {
  Ads8344Emulator only(5.0);
  SimulatedSpiBus empty;
  empty.attach(1, only);  // two selects, nothing on CS0: MISO pulled up
  Ads8344 adc(empty, 0);
  const std::array<std::uint8_t, 1> ch{0};
  std::array<std::uint16_t, 1> code{};
  EXPECT_EQ(adc.read_burst(ch, code), Status(StatusCode::kDataLoss));
}

TEST_F(Ads8344Emulated, BusErrorPropagates) {
  bus_.inject_failure(StatusCode::kDeadlineExceeded);
  fw::AdcPair pair(bus_);
  RawSample s{};
  const fw::AdcReadReport rep = pair.read(s);
  EXPECT_EQ(rep.status, Status(StatusCode::kDeadlineExceeded));
  EXPECT_EQ(rep.failed_chips, 0b11);
}

}  // namespace
}  // namespace ahrs
