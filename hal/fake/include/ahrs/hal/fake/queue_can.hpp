// A CAN controller with a TX queue of fixed capacity (frames leave when the test drains them)
// and an RX queue the test fills. Fault injection: bus-off.
#pragma once

#include <cstddef>
#include <deque>
#include <vector>

#include "ahrs/hal/can.hpp"

namespace ahrs::hal::fake {

class QueueCan final : public CanBus {
 public:
  explicit QueueCan(std::size_t tx_capacity = 3) : capacity_(tx_capacity) {}

  /// Removes and returns up to `n` frames from the TX queue (what the bus transmitted).
  std::vector<CanFrame> drain(std::size_t n = SIZE_MAX);
  /// Every frame ever accepted by send(), in order.
  [[nodiscard]] const std::vector<CanFrame>& sent() const { return all_; }
  [[nodiscard]] std::size_t queued() const { return tx_.size(); }
  void set_capacity(std::size_t c) { capacity_ = c; }
  void set_state(CanBusState s) { state_ = s; }
  void push_rx(const CanFrame& f) { rx_.push_back(f); }
  void set_counters(const CanCounters& c) { counters_ = c; }
  [[nodiscard]] std::size_t rx_pending() const { return rx_.size(); }

 private:
  Status DoSend(const CanFrame& frame) override;
  Result<CanFrame> DoReceive(std::uint32_t timeout_ms) override;
  [[nodiscard]] CanBusState DoState() const override { return state_; }
  [[nodiscard]] CanCounters DoCounters() const override { return counters_; }
  [[nodiscard]] std::size_t DoTxSpace() const override {
    if (state_ == CanBusState::kBusOff || state_ == CanBusState::kListenOnly) return 0;
    return tx_.size() >= capacity_ ? 0 : capacity_ - tx_.size();
  }

  std::size_t capacity_;
  std::deque<CanFrame> tx_;
  std::vector<CanFrame> all_;
  std::deque<CanFrame> rx_;
  CanBusState state_ = CanBusState::kErrorActive;
  CanCounters counters_{};
};

}  // namespace ahrs::hal::fake
