// SPI bus master with chip selects (Pigweed pw_spi style: public non-virtual methods call private
// Do* virtuals; buffers are std::span<std::byte>).
//
//   ahrs::hal::SpiBus& bus = ...;             // the board picks SPI mode, clock and CS pins
//   std::array<std::byte, 3> tx{...}, rx{};
//   ahrs::Status s = bus.transfer(0, tx, rx);  // CS 0 low for all 24 clocks, then high
//
// Asynchronous transfers (a DMA backend: the CPU is free while the bytes move):
//   struct Reader : ahrs::hal::SpiCompletion { void on_spi_done(ahrs::Status s) override; };
//   s = bus.start_transfer(0, tx, rx, reader);  // returns at once; reader.on_spi_done() later
// A backend without DMA completes inside start_transfer() (the default), so code written for
// the asynchronous form runs unchanged on every backend.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/status.hpp"

namespace ahrs::hal {

/// Told when an asynchronous transfer ends (interrupt context on the target: keep it short).
class SpiCompletion {
 public:
  virtual void on_spi_done(Status status) = 0;

 protected:
  ~SpiCompletion() = default;
};

/// One SPI master with `chip_count()` chip-select lines. Mode, bit order (MSB first) and clock
/// are fixed by the backend at construction (the board knows its wiring).
class SpiBus {
 public:
  virtual ~SpiBus() = default;

  /// Full-duplex transfer: asserts chip select `chip`, clocks out `tx` while clocking in the same
  /// number of bytes into `rx`, then releases the chip select. `rx` must be empty (write only) or
  /// as long as `tx`. Bounded in time: a backend that waits on a hardware flag gives up with
  /// kDeadlineExceeded. kInvalidArgument for a bad chip index or size mismatch.
  Status transfer(std::uint8_t chip, std::span<const std::byte> tx, std::span<std::byte> rx) {
    if (chip >= chip_count()) return StatusCode::kInvalidArgument;
    if (!rx.empty() && rx.size() != tx.size()) return StatusCode::kInvalidArgument;
    return DoTransfer(chip, tx, rx);
  }

  /// Starts the same transfer and returns at once; `done.on_spi_done()` is called exactly once
  /// when it has ended, with what transfer() would have returned (on a backend without DMA,
  /// before start_transfer() returns). `tx` and `rx` must stay valid until then. Returns ok when
  /// the transfer was started; otherwise nothing was started and `done` is not called:
  /// kResourceExhausted while an earlier transfer is still running, argument errors as
  /// transfer().
  Status start_transfer(std::uint8_t chip, std::span<const std::byte> tx, std::span<std::byte> rx,
                        SpiCompletion& done) {
    if (chip >= chip_count()) return StatusCode::kInvalidArgument;
    if (!rx.empty() && rx.size() != tx.size()) return StatusCode::kInvalidArgument;
    return DoStartTransfer(chip, tx, rx, done);
  }

  /// Gives up a transfer still running (it has taken longer than its caller allows): its
  /// completion is called with kDeadlineExceeded. Nothing happens when none is running.
  void abort() { DoAbort(); }

  /// Number of chip-select lines on this bus.
  [[nodiscard]] std::uint8_t chip_count() const { return DoChipCount(); }

  /// SCLK frequency the backend runs at, in Hz (for timing budgets and the emulator).
  [[nodiscard]] std::uint32_t clock_hz() const { return DoClockHz(); }

 private:
  virtual Status DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                            std::span<std::byte> rx) = 0;
  virtual Status DoStartTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                                 std::span<std::byte> rx, SpiCompletion& done) {
    done.on_spi_done(DoTransfer(chip, tx, rx));
    return Status::Ok();
  }
  virtual void DoAbort() {}
  [[nodiscard]] virtual std::uint8_t DoChipCount() const = 0;
  [[nodiscard]] virtual std::uint32_t DoClockHz() const = 0;
};

}  // namespace ahrs::hal
