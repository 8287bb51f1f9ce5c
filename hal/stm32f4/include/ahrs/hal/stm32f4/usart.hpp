// USART2 (PA2 TX, PA3 RX, AF7) as a non-blocking byte stream.
//
// Transmit: write() copies what fits into a 1 KiB ring and returns at once. DMA1 stream 6
// (channel 4, the USART2_TX request) moves the ring to the data register, one contiguous chunk at
// a time, the transfer-complete interrupt starting the next: the line never waits for the CPU,
// whatever runs in higher-priority interrupts. Where the DMA controller does not answer (init()
// probes it: QEMU's STM32F405 has none), the TXE interrupt moves the bytes instead, and write()
// also moves them itself while the data register is empty (QEMU sets TXE but never raises it).
//
// Receive: the RXNE interrupt puts each byte into a 128-byte ring; read() takes them. A byte that
// finds the ring full, and a hardware overrun (ORE), count in bytes_lost(). This is the command
// channel's input (the board-control issue); nothing here interprets it.
//
//   Usart2 uart;
//   ahrs::Status s = uart.init(clocks, 115200, &clock);   // 8N1
//   ahrs::Result<std::size_t> n = uart.write(bytes);      // accepts min(size, write_space())
//   ahrs::Result<std::size_t> r = uart.read(buf, 0);      // kDeadlineExceeded: nothing yet
#pragma once

#include <cstddef>
#include <cstdint>

#include "ahrs/hal/byte_stream.hpp"
#include "ahrs/hal/clock.hpp"
#include "ahrs/hal/stm32f4/clock_tree.hpp"

namespace ahrs::hal::stm32f4 {

/// The one USART2 of the chip (its ring buffers are static storage in usart.cpp, zeroed in .bss:
/// a buffer member would make the constant-initialised object, vtable pointer and all, land in
/// .data and cost its size in flash too).
class Usart2 final : public hal::ByteStream {
 public:
  /// TX ring capacity in bytes (power of two). At 115200 baud: ~89 ms of line time, room for a
  /// status sentence and about eight $GPADC frames; at 921600 baud 11 ms (eleven frames).
  static constexpr std::size_t kTxCapacity = 1024;
  /// RX ring capacity (power of two): commands are short lines, taken every main-loop pass.
  static constexpr std::size_t kRxCapacity = 128;

  /// Configures pins, baud rate (8N1, oversampling 16), the TX DMA stream when the controller
  /// answers, and the interrupts. kInvalidArgument when the baud rate cannot be reached within
  /// 2 % from PCLK1. `clock` bounds the waits of read() (null: read() never waits).
  Status init(const ClockTree& tree, std::uint32_t baud, const hal::Clock* clock = nullptr);

  /// USART2 interrupt body (received bytes; transmit when there is no DMA).
  void on_interrupt();
  /// DMA1 stream 6 interrupt body (a chunk went out: start the next).
  void on_dma_interrupt();

  /// True when DMA1 stream 6 carries the transmit side (false: the TXE interrupt does).
  [[nodiscard]] bool tx_dma() const { return tx_dma_; }
  /// Bytes queued but not yet out of the ring (a chunk in flight counts until it is done).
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
  Result<std::size_t> DoRead(std::span<std::byte> out, std::uint32_t timeout_ms) override;
  [[nodiscard]] std::uint32_t DoBytesLost() const override { return rx_lost_; }
  void pump();           // moves bytes while TXE; caller masks the USART interrupt
  void start_chunk();    // starts the DMA on the next contiguous chunk; caller masks interrupts
  void receive_bytes();  // RXNE / ORE: into the RX ring (interrupt)
  bool probe_dma();

  const hal::Clock* clock_ = nullptr;
  volatile std::uint32_t head_ = 0;     ///< written by write() (thread)
  volatile std::uint32_t tail_ = 0;     ///< written by pump() / the DMA interrupt
  volatile std::uint32_t chunk_ = 0;    ///< bytes of the DMA transfer in flight (0: idle)
  volatile std::uint32_t rx_head_ = 0;  ///< written by the interrupt
  volatile std::uint32_t rx_tail_ = 0;  ///< written by read()
  volatile std::uint32_t rx_lost_ = 0;
  std::uint32_t bytes_refused_ = 0;
  bool tx_dma_ = false;
  bool ready_ = false;
};

static_assert(Usart2::brr_for(42'000'000, 115200) == 365);  // 115068 baud, -0.11 %
static_assert(Usart2::brr_for(16'000'000, 115200) == 139);  // 115108 baud, -0.08 %

}  // namespace ahrs::hal::stm32f4
