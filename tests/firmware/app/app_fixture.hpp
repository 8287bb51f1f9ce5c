// A board on fakes: the app, two emulated ADS8344 with sensor-like inputs, fake time, memory
// UART, queue CAN and RAM flash.
#pragma once

#include <string>
#include <vector>

#include "../board_wiring.hpp"
#include "../decoded_text.hpp"
#include "ahrs/fw/app.hpp"
#include "ahrs/gpadc.hpp"
#include "ahrs/hal/fake/fake_time.hpp"
#include "ahrs/hal/fake/memory_flash.hpp"
#include "ahrs/hal/fake/memory_uart.hpp"
#include "ahrs/hal/fake/queue_can.hpp"
#include "ahrs/sim/ads8344_emulator.hpp"
#include "ahrs/sim/spi_slave.hpp"

namespace ahrs::test {

/// Input voltage of sample channel ch (distinct per channel, near 2.5 V).
inline double channel_volts(std::size_t ch) { return 2.0 + 0.1 * static_cast<double>(ch); }

struct FakeBoard {
  hal::fake::FakeClock clock;
  hal::fake::FakeTimer timer{clock};
  hal::fake::FakeWatchdog watchdog{clock};
  hal::fake::MemoryFlash flash{16384};
  hal::fake::MemoryUart uart{1 << 22};
  hal::fake::QueueCan can{1 << 20};
  sim::SimulatedSpiBus spi;
  sim::Ads8344Emulator adc0{5.0, 1};
  sim::Ads8344Emulator adc1{5.0, 2};

  FakeBoard() {
    spi.attach(0, adc0);
    spi.attach(1, adc1);
    // Inputs wired as the schematic says, not as the firmware's map says (board_wiring.hpp).
    for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
      const SchematicPin& pin = kSchematicWiring[ch];
      (pin.chip == 0 ? adc0 : adc1).set_input(pin.input, channel_volts(ch));
    }
  }
  fw::AppHal hal(bool with_uart = true, bool with_can = false) {
    return fw::AppHal{
        spi, clock, timer, watchdog, flash, with_uart ? &uart : nullptr, with_can ? &can : nullptr};
  }
  /// The code the app should report for sample channel ch.
  std::uint16_t expected_code(std::size_t ch) const { return adc0.code_for(channel_volts(ch)); }
};

}  // namespace ahrs::test
