// USART2 (PA2 TX, PA3 RX, AF7) as a non-blocking byte writer: write() copies what fits into a
// ring buffer and returns at once; the TXE interrupt moves the bytes to the data register.
//
//   Usart2 uart;
//   ahrs::Status s = uart.init(clocks, 115200);   // 8N1
//   ahrs::Result<std::size_t> n = uart.write(bytes);   // accepts min(size, write_space())
//
// write() also moves bytes itself while the data register is empty (with the USART interrupt
// masked for those few instructions), so the queue drains even where the TXE interrupt is not
// modelled (QEMU's STM32F2xx USART sets TXE but never raises it). On the chip this loads one or two
// bytes; the interrupt does the rest.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ahrs/hal/byte_stream.hpp"
#include "ahrs/hal/stm32f4/clock_tree.hpp"

namespace ahrs::hal::stm32f4 {

/// The one USART2 of the chip (its ring buffer is static storage in usart.cpp, zeroed in .bss:
/// a buffer member would make the constant-initialised object, vtable pointer and all, land in
/// .data and cost its size in flash too).
class Usart2 final : public hal::ByteWriter {
 public:
  /// TX ring capacity in bytes (power of two). At 115200 baud: ~89 ms of line time, room for a
  /// status sentence and about eight $GPADC frames.
  static constexpr std::size_t kTxCapacity = 1024;

  /// Configures pins, baud rate (8N1, oversampling 16) and the interrupt. kInvalidArgument when
  /// the baud rate cannot be reached within 2 % from PCLK1.
  Status init(const ClockTree& tree, std::uint32_t baud);

  /// USART2 interrupt body.
  void on_interrupt();

  /// Bytes queued but not yet handed to the hardware.
  [[nodiscard]] std::size_t tx_pending() const;
  /// Bytes refused by write() because the ring was full (diagnostics).
  [[nodiscard]] std::uint32_t bytes_refused() const { return bytes_refused_; }

  /// Waits until the ring is empty and the last stop bit is out, at most `max_polls` polls.
  /// For the boot banner and before a reset; never in the sample path.
  bool drain(std::uint32_t max_polls);

  /// USARTDIV for oversampling by 16: BRR = round(f_pclk / baud) (mantissa.fraction in 1/16).
  static constexpr std::uint32_t brr_for(std::uint32_t pclk_hz, std::uint32_t baud) {
    return (pclk_hz + baud / 2) / baud;
  }

 private:
  Result<std::size_t> DoWrite(std::span<const std::byte> data) override;
  [[nodiscard]] std::size_t DoWriteSpace() const override;
  void pump();  // moves bytes while TXE; caller masks the USART interrupt

  volatile std::uint32_t head_ = 0;  ///< written by write() (thread)
  volatile std::uint32_t tail_ = 0;  ///< written by pump() (interrupt, or thread with irq masked)
  std::uint32_t bytes_refused_ = 0;
  bool ready_ = false;
};

static_assert(Usart2::brr_for(42'000'000, 115200) == 365);  // 115068 baud, -0.11 %
static_assert(Usart2::brr_for(16'000'000, 115200) == 139);  // 115108 baud, -0.08 %

}  // namespace ahrs::hal::stm32f4
