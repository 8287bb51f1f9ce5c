#include "ahrs/hal/fake/queue_can.hpp"

#include <algorithm>

namespace ahrs::hal::fake {

std::vector<CanFrame> QueueCan::drain(std::size_t n) {
  std::vector<CanFrame> out;
  while (n-- > 0 && !tx_.empty()) {
    out.push_back(tx_.front());
    tx_.pop_front();
  }
  return out;
}

Status QueueCan::DoSend(const CanFrame& frame) {
  // Bus-off: off the bus; listen-only: a silent controller never starts a transmission.
  if (state_ == CanBusState::kBusOff || state_ == CanBusState::kListenOnly) {
    return StatusCode::kUnavailable;
  }
  if (tx_.size() >= capacity_) return StatusCode::kResourceExhausted;
  tx_.push_back(frame);
  all_.push_back(frame);
  return Status::Ok();
}

Result<CanFrame> QueueCan::DoReceive(std::uint32_t /*timeout_ms*/) {
  if (rx_.empty()) return StatusCode::kDeadlineExceeded;
  CanFrame f = rx_.front();
  rx_.pop_front();
  return f;
}

}  // namespace ahrs::hal::fake
