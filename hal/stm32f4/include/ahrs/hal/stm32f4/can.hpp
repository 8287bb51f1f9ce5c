// bxCAN1 (PB8 RX, PB9 TX, AF9) at 1 Mbit/s: three TX mailboxes, RX FIFO 0 with an accept-all
// filter, automatic bus-off recovery (MCR.ABOM: the controller rejoins after 128 x 11 recessive
// bits), and bus-off events counted from the status-change interrupt.
//
//   Can1 can;
//   ahrs::Status s = can.init(clocks, 1'000'000, &clock);  // kUnavailable: controller absent
//   s = can.send(frame);   // kResourceExhausted when all three mailboxes are busy
#pragma once

#include <cstdint>

#include "ahrs/hal/can.hpp"
#include "ahrs/hal/clock.hpp"
#include "ahrs/hal/stm32f4/clock_tree.hpp"

namespace ahrs::hal::stm32f4 {

/// Bit timing: t_q = brp / f_pclk1, bit = (1 + ts1 + ts2) t_q.
struct CanTiming {
  std::uint32_t brp = 0;  ///< 1..1024
  std::uint32_t ts1 = 0;  ///< 1..16 (propagation + phase 1)
  std::uint32_t ts2 = 0;  ///< 1..8
  std::uint32_t sjw = 1;  ///< 1..4
  [[nodiscard]] constexpr bool valid() const { return brp != 0; }
};

/// Finds the timing closest to an 87.5 % sample point (CiA 301) with 8..25 t_q per bit.
constexpr CanTiming can_timing_for(std::uint32_t pclk_hz, std::uint32_t bitrate) {
  CanTiming best{};
  std::uint32_t best_err = ~0u;
  for (std::uint32_t tq = 25; tq >= 8; --tq) {
    if (pclk_hz % (bitrate * tq) != 0) continue;
    const std::uint32_t brp = pclk_hz / (bitrate * tq);
    if (brp == 0 || brp > 1024) continue;
    // Sample point after 1 + ts1 quanta; ts2 >= 2 keeps room for the information processing time.
    std::uint32_t ts2 = (tq + 4) / 8;  // ~12.5 %
    if (ts2 < 2) ts2 = 2;
    if (ts2 > 8) ts2 = 8;
    const std::uint32_t ts1 = tq - 1 - ts2;
    if (ts1 < 1 || ts1 > 16) continue;
    const std::uint32_t sp_permille = 1000 * (1 + ts1) / tq;
    const std::uint32_t err = sp_permille > 875 ? sp_permille - 875 : 875 - sp_permille;
    if (err < best_err) {
      best_err = err;
      best = CanTiming{brp, ts1, ts2, ts2 < 4 ? ts2 : 4};
    }
  }
  return best;
}

// 42 MHz: 3 x 14 t_q, sample point 12/14 = 85.7 %. 16 MHz (HSI): 1 x 16 t_q, 14/16 = 87.5 %.
static_assert(can_timing_for(42'000'000, 1'000'000).brp == 3);
static_assert(can_timing_for(42'000'000, 1'000'000).ts1 == 11);
static_assert(can_timing_for(16'000'000, 1'000'000).brp == 1);

class Can1 final : public hal::CanBus {
 public:
  static constexpr std::uint32_t kModePolls = 200'000;  ///< INAK: 11 recessive bits, or never

  /// Enters initialisation mode, sets the bit timing and filter, and joins the bus.
  /// kUnavailable when the controller does not acknowledge a mode change (absent, or no
  /// transceiver: the bus never reads recessive), kInvalidArgument for an impossible bit rate.
  Status init(const ClockTree& tree, std::uint32_t bitrate, const hal::Clock* clock);

  /// Status-change interrupt body (bus-off, error passive).
  void on_status_change();

  [[nodiscard]] std::uint32_t bus_off_events() const { return bus_off_events_; }
  [[nodiscard]] std::uint32_t frames_sent() const { return frames_sent_; }
  [[nodiscard]] std::uint32_t rx_overruns() const { return rx_overruns_; }
  [[nodiscard]] std::uint8_t tx_error_count() const;

 private:
  Status DoSend(const CanFrame& frame) override;
  Result<CanFrame> DoReceive(std::uint32_t timeout_ms) override;
  [[nodiscard]] CanBusState DoState() const override;
  /// Empty transmit mailboxes (0..3), so that the app queues a whole sample set or none of it.
  [[nodiscard]] std::size_t DoTxSpace() const override;

  const hal::Clock* clock_ = nullptr;
  volatile std::uint32_t bus_off_events_ = 0;
  std::uint32_t frames_sent_ = 0;
  std::uint32_t rx_overruns_ = 0;
  bool ready_ = false;
};

}  // namespace ahrs::hal::stm32f4
