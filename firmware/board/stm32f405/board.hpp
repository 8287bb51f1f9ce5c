// The STM32F405 sensor board: the register-level backends (hal/stm32f4) as one object that brings
// them up in order and hands them to the firmware app, as modm's Board::initialize() does.
//
//   Board board(kSettings);            // static storage (main.cpp)
//   board.initialize();                // reset cause, clocks, SysTick, USART2, banner, SPI1, ...
//   static App app(board.app_hal(), board.app_config());
//   board.report_start(app, app.start());   // the last banner lines; resets on a failed start
//   for (;;) { app.poll(); board.idle(); }
//
// Boot messages are NMEA text sentences (text_sentence.hpp), e.g.
//   $GPTXT,01,01,02,ahrs-fw 0.3 stm32f405 reset=pin*hh
//   $GPTXT,01,01,02,clock=hse-pll fallback=0 sysclk=168000000 fault=none*hh
//   $GPTXT,01,01,02,tick=tim2 rate=100*hh
//   $GPTXT,01,01,02,spi_hz=1312500 spi=dma can=1mbit uart=115200 tx=dma*hh
//   $GPTXT,01,01,02,cal=valid start=ok*hh
// severity 01 (warning) for a fall-back (can=listen-only on the internal oscillator), 00 (error)
// for a fault record or a failed start, and,
// should TIM2 be replaced by SysTick while running (see timers.hpp):
//   $GPTXT,01,01,01,tick=systick fallback=tim2-rate tim2_ticks=0 expected=10*hh
#pragma once

#include <cstdint>

#include "ahrs/fw/app.hpp"
#include "ahrs/fw/text_sentence.hpp"
#include "ahrs/hal/stm32f4/can.hpp"
#include "ahrs/hal/stm32f4/clock_tree.hpp"
#include "ahrs/hal/stm32f4/flash_sector.hpp"
#include "ahrs/hal/stm32f4/spi_master.hpp"
#include "ahrs/hal/stm32f4/timers.hpp"
#include "ahrs/hal/stm32f4/usart.hpp"
#include "ahrs/hal/stm32f4/watchdog.hpp"
#include "ahrs/status.hpp"

namespace ahrs::board {

namespace hw = ahrs::hal::stm32f4;

/// The image's build-time settings (CMake cache variables, firmware/board/stm32f405).
struct BoardSettings {
  std::uint32_t baud = 115200;
  std::uint32_t sample_rate_hz = 100;
  fw::UartForm uart_form = fw::UartForm::kChecked;
  bool can = true;  ///< join CAN1 when a controller and bus answer
  hw::ClockConfig clock{};
};

class Board {
 public:
  explicit Board(const BoardSettings& settings);

  /// Brings the board up and prints the first banner lines. Never fails and never hangs: a part
  /// that does not come up is reported and left out of app_hal().
  void initialize();

  /// The backends for the app (uart and can null when they did not come up).
  [[nodiscard]] fw::AppHal app_hal();
  [[nodiscard]] fw::AppConfig app_config() const;

  /// The last banner lines (tick source, rates, CAN, calibration, the start result). After a
  /// failed start the board resets once the banner is out: nothing would run.
  void report_start(const fw::App& app, Status started);

  /// Main-loop duties beside the app: reports a tick fall-back that happened while running, then
  /// sleeps until the next interrupt.
  void idle();
  /// Drains the UART (the last reply) and resets the chip.
  [[noreturn]] void reboot();

  /// Test images: `bus` takes SPI1's place as the ADC bus of the app (QEMU board variant).
  void use_adc_bus(hal::SpiBus& bus) { adc_bus_ = &bus; }

  [[nodiscard]] hw::SysTickClock& clock() { return clock_; }
  [[nodiscard]] hw::FlashSector& flash() { return flash_; }
  [[nodiscard]] hw::Usart2& uart() { return uart_; }

 private:
  void send(fw::TextSeverity severity);
  [[nodiscard]] const char* can_text() const;
  void report_reset_and_clock();
  void report_fault_record();

  BoardSettings settings_;
  hw::ResetCause cause_{};
  hw::ClockTree clocks_{};
  hw::SysTickClock clock_;
  hw::Usart2 uart_;
  hw::Spi1Master spi_;
  hw::Tim2SampleTimer timer_;
  hw::Iwdg watchdog_;
  hw::FlashSector flash_;
  hw::Can1 can_;
  fw::TextLine line_;
  hal::SpiBus* adc_bus_ = nullptr;  ///< replaces spi_ for the app when set
  std::uint32_t baud_ = 0;  ///< the UART's rate (below the setting when the clock cannot make it)
  bool uart_ok_ = false;
  bool spi_ok_ = false;
  bool can_ok_ = false;
  bool tick_fallback_reported_ = false;
};

}  // namespace ahrs::board
