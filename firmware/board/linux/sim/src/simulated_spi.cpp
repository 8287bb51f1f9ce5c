// The simulated SPI bus: clocks emulated slaves byte by byte.
#include "ahrs/sim/spi_slave.hpp"

namespace ahrs::sim {

void SimulatedSpiBus::attach(std::uint8_t chip, SpiSlave& slave) {
  if (chip >= kMaxChips) return;
  slaves_[chip] = &slave;
  if (chip + 1 > chips_) chips_ = static_cast<std::uint8_t>(chip + 1);
}

Status SimulatedSpiBus::DoTransfer(std::uint8_t chip, std::span<const std::byte> tx,
                                   std::span<std::byte> rx) {
  ++transfers_;
  if (!failure_.ok()) return failure_;
  SpiSlave* s = slaves_[chip];
  if (s != nullptr) s->select();
  for (std::size_t i = 0; i < tx.size(); ++i) {
    const std::uint8_t in = s != nullptr ? s->exchange(static_cast<std::uint8_t>(tx[i])) : 0xFF;
    if (!rx.empty()) rx[i] = static_cast<std::byte>(in);
  }
  if (s != nullptr) s->deselect();
  bytes_ += tx.size();
  return Status::Ok();
}

}  // namespace ahrs::sim
