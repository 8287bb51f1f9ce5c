// GPIO pins of the STM32F405 (RM0090 section 8): mode, output type, speed, pull, alternate
// function.
//
//   constexpr ahrs::hal::stm32f4::Pin kLed{ahrs::hal::stm32f4::Port::kC, 13};
//   ahrs::hal::stm32f4::configure_output(kLed);
//   ahrs::hal::stm32f4::write(kLed, true);
#pragma once

#include <cstdint>

namespace ahrs::hal::stm32f4 {

enum class Port : std::uint8_t { kA = 0, kB, kC, kD, kE };

/// One pin: port and number 0..15.
struct Pin {
  Port port = Port::kA;
  std::uint8_t number = 0;
};

enum class PinMode : std::uint8_t { kInput = 0, kOutput = 1, kAlternate = 2, kAnalog = 3 };
enum class PinSpeed : std::uint8_t { kLow = 0, kMedium = 1, kFast = 2, kHigh = 3 };
enum class PinPull : std::uint8_t { kNone = 0, kUp = 1, kDown = 2 };
enum class PinOutput : std::uint8_t { kPushPull = 0, kOpenDrain = 1 };

/// Alternate-function numbers used on this board (datasheet DS8626 table 9).
enum class AltFn : std::uint8_t {
  kSpi1 = 5,    ///< PA5 SCK, PA6 MISO, PA7 MOSI
  kUsart2 = 7,  ///< PA2 TX, PA3 RX
  kCan1 = 9,    ///< PB8 RX, PB9 TX
};

/// Enables the port clock (RCC AHB1ENR) and configures the pin.
void configure(Pin pin, PinMode mode, PinOutput output = PinOutput::kPushPull,
               PinSpeed speed = PinSpeed::kMedium, PinPull pull = PinPull::kNone);
void configure_alternate(Pin pin, AltFn fn, PinSpeed speed = PinSpeed::kHigh,
                         PinPull pull = PinPull::kNone);
/// Push-pull output that starts at `initial_high` (the level is set before the pin drives, so a
/// chip select never glitches low).
void configure_output(Pin pin, PinSpeed speed = PinSpeed::kMedium, bool initial_high = false);

/// Sets or clears an output atomically (BSRR).
void write(Pin pin, bool high);
[[nodiscard]] bool read(Pin pin);

}  // namespace ahrs::hal::stm32f4
