// A SPI bus whose asynchronous transfers end when the test says, as DMA transfers end some time
// after they start: start_transfer() takes the request, complete() runs it on the wrapped bus
// and calls the completion, abort() ends it with kDeadlineExceeded. Synchronous transfer()s go
// straight to the wrapped bus.
//
//   DeferredSpi dma(emulated_bus);
//   app.on_tick();        // starts the first burst; nothing is queued yet
//   dma.complete();       // burst 1 done -> burst 2 starts
//   dma.complete();       // burst 2 done -> the sample set is queued
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "ahrs/hal/spi.hpp"

namespace ahrs::hal::fake {

class DeferredSpi final : public SpiBus {
 public:
  explicit DeferredSpi(SpiBus& inner) : inner_(inner) {}

  [[nodiscard]] bool pending() const { return done_ != nullptr; }
  /// Ends the pending transfer (it runs on the wrapped bus now). False when none is pending.
  bool complete();
  [[nodiscard]] std::size_t started() const { return started_; }
  [[nodiscard]] std::size_t aborted() const { return aborted_; }

 private:
  Status DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                    std::span<std::byte> rx) override {
    return inner_.transfer(chip, tx, rx);
  }
  Status DoStartTransfer(std::uint8_t chip, std::span<const std::byte> tx, std::span<std::byte> rx,
                         SpiCompletion& done) override;
  void DoAbort() override;
  [[nodiscard]] std::uint8_t DoChipCount() const override { return inner_.chip_count(); }
  [[nodiscard]] std::uint32_t DoClockHz() const override { return inner_.clock_hz(); }

  SpiBus& inner_;
  SpiCompletion* done_ = nullptr;
  std::uint8_t chip_ = 0;
  std::span<const std::byte> tx_;
  std::span<std::byte> rx_;
  std::size_t started_ = 0;
  std::size_t aborted_ = 0;
};

}  // namespace ahrs::hal::fake
