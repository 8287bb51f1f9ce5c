#include "ahrs/hal/stm32f4/gpio.hpp"

#include "ahrs/hal/stm32f4/regs.hpp"

namespace ahrs::hal::stm32f4 {
namespace {

constexpr gpio::Port port_regs(Port p) {
  return gpio::Port{kGpioABase + kGpioStride * static_cast<std::uintptr_t>(p)};
}

void enable_port_clock(Port p) {
  const std::uint32_t bit = 1u << static_cast<unsigned>(p);  // GPIOxEN = bit x (RM0090 7.3.10)
  rcc::kAhb1enr.write(rcc::kAhb1enr.read() | bit);
  (void)rcc::kAhb1enr.read();  // two cycles before the port may be touched
}

void set_field2(Reg<> r, unsigned n, std::uint32_t v) {
  r.modify(3u << (2 * n), (v & 3u) << (2 * n));
}

}  // namespace

void configure(Pin pin, PinMode mode, PinOutput output, PinSpeed speed, PinPull pull) {
  enable_port_clock(pin.port);
  const gpio::Port regs = port_regs(pin.port);
  const unsigned n = pin.number & 15u;
  regs.otyper().modify(1u << n, static_cast<std::uint32_t>(output) << n);
  set_field2(regs.ospeedr(), n, static_cast<std::uint32_t>(speed));
  set_field2(regs.pupdr(), n, static_cast<std::uint32_t>(pull));
  set_field2(regs.moder(), n, static_cast<std::uint32_t>(mode));
}

void configure_alternate(Pin pin, AltFn fn, PinSpeed speed, PinPull pull) {
  enable_port_clock(pin.port);
  const gpio::Port regs = port_regs(pin.port);
  const unsigned n = pin.number & 15u;
  const Reg<> afr = n < 8 ? regs.afrl() : regs.afrh();
  const unsigned shift = 4 * (n % 8);
  afr.modify(0xFu << shift, static_cast<std::uint32_t>(fn) << shift);  // AF before the mode
  configure(pin, PinMode::kAlternate, PinOutput::kPushPull, speed, pull);
}

void configure_output(Pin pin, PinSpeed speed, bool initial_high) {
  enable_port_clock(pin.port);
  write(pin, initial_high);  // ODR first, then the mode
  configure(pin, PinMode::kOutput, PinOutput::kPushPull, speed);
}

void write(Pin pin, bool high) {
  const unsigned n = pin.number & 15u;
  port_regs(pin.port).bsrr().write(high ? (1u << n) : (1u << (n + 16)));
}

bool read(Pin pin) { return (port_regs(pin.port).idr().read() >> (pin.number & 15u)) & 1u; }

}  // namespace ahrs::hal::stm32f4
