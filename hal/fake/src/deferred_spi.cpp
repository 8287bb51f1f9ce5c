#include "ahrs/hal/fake/deferred_spi.hpp"

namespace ahrs::hal::fake {

Status DeferredSpi::DoStartTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                                    std::span<std::byte> rx, SpiCompletion& done) {
  if (done_ != nullptr) return StatusCode::kResourceExhausted;
  chip_ = chip;
  tx_ = tx;
  rx_ = rx;
  done_ = &done;
  ++started_;
  return Status::Ok();
}

bool DeferredSpi::complete() {
  if (done_ == nullptr) return false;
  SpiCompletion* done = done_;
  done_ = nullptr;  // the completion may start the next transfer
  done->on_spi_done(inner_.transfer(chip_, tx_, rx_));
  return true;
}

void DeferredSpi::DoAbort() {
  if (done_ == nullptr) return;
  SpiCompletion* done = done_;
  done_ = nullptr;
  ++aborted_;
  done->on_spi_done(StatusCode::kDeadlineExceeded);
}

}  // namespace ahrs::hal::fake
