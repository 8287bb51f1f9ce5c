// bxCAN1 (PB8 RX, PB9 TX, AF9): three TX mailboxes fed from a software queue by the mailbox-empty
// interrupt, RX FIFO 0 behind an identifier-list filter that passes only the IDs the board
// listens to, automatic bus-off recovery (MCR.ABOM: the controller rejoins after 128 x 11
// recessive bits), bus-off events counted from the status-change interrupt.
//
//   Can1 can;
//   ahrs::Status s = can.init(clocks, {.bitrate = 1'000'000, .accept_id = 0x106}, &clock);
//   s = can.send(frame);   // kResourceExhausted when mailboxes and queue are full
//
// What init() can and cannot see: kUnavailable when the controller does not acknowledge a mode
// change (no controller, or the bus never reads 11 recessive bits). A missing transceiver or a
// bus with no other node is NOT visible then: the RX pin's pull-up reads recessive, so the
// controller joins. Its first frames go unacknowledged; the controller retransmits, turns error
// passive (state()), and frames pending longer than kTxTimeoutMs are aborted and counted
// (counters().tx_aborted) instead of holding the mailboxes forever. With no acknowledgement at
// all, the queued frames behind them are given up too.
//
// Listen-only (CanConfig::listen_only, bxCAN silent mode, BTR.SILM): the controller receives but
// sends only recessive bits, never a frame, an acknowledgement or an error flag, so the board
// cannot disturb a shared bus. The board chooses it when the clock fell back to the internal
// oscillator (docs/firmware.md); send() then refuses every frame, state() says kListenOnly.
#pragma once

#include <array>
#include <cstddef>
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

struct CanConfig {
  std::uint32_t bitrate = 1'000'000;
  bool listen_only = false;  ///< silent mode: receive, never transmit
  /// The one standard ID the board receives (data frames only); the filter drops all else.
  std::uint16_t accept_id = 0x106;
};

class Can1 final : public hal::CanBus {
 public:
  static constexpr std::uint32_t kModePolls = 200'000;  ///< INAK: 11 recessive bits, or never
  /// A frame still in its mailbox after this long is aborted (at 1 Mbit/s a frame takes about
  /// 0.13 ms; 10 ms is a busy bus or nobody acknowledging).
  static constexpr std::uint32_t kTxTimeoutMs = 10;
  /// Frames queued behind the three mailboxes (a sample set and a whole status fit).
  static constexpr std::size_t kQueueFrames = 8;

  /// Enters initialisation mode, sets the bit timing, mode and filter, and joins the bus.
  /// kUnavailable when the controller does not acknowledge a mode change (see above),
  /// kInvalidArgument for an impossible bit rate.
  Status init(const ClockTree& tree, const CanConfig& config, const hal::Clock* clock);

  /// Status-change interrupt body (bus-off, error passive).
  void on_status_change();
  /// Mailbox-empty interrupt body: accounts for finished requests, refills from the queue.
  void on_tx_interrupt();

  [[nodiscard]] std::uint32_t frames_sent() const { return frames_sent_; }
  [[nodiscard]] std::uint8_t tx_error_count() const;

  /// One frame as the mailbox registers hold it.
  struct MailboxFrame {
    std::uint32_t tir = 0;  ///< identifier word, TXRQ clear
    std::uint32_t tdtr = 0;
    std::uint32_t tdlr = 0;
    std::uint32_t tdhr = 0;
  };

 private:
  Status DoSend(const CanFrame& frame) override;
  Result<CanFrame> DoReceive(std::uint32_t timeout_ms) override;
  [[nodiscard]] CanBusState DoState() const override;
  [[nodiscard]] hal::CanCounters DoCounters() const override;
  /// Empty mailboxes plus free queue slots, so that the app queues a whole set or none of it.
  [[nodiscard]] std::size_t DoTxSpace() const override;
  /// Aborts mailboxes pending longer than kTxTimeoutMs; counts FIFO 0 overruns.
  void service();
  void load_mailboxes();  // caller masks the TX interrupt
  /// Low 32 bits of the microseconds: its differences are exact for 71 minutes, and it needs no
  /// 64-bit division.
  [[nodiscard]] std::uint32_t now_us32() const;

  const hal::Clock* clock_ = nullptr;
  std::array<MailboxFrame, kQueueFrames> queue_{};
  volatile std::uint32_t queue_head_ = 0;       ///< written by DoSend (TX interrupt masked)
  volatile std::uint32_t queue_tail_ = 0;       ///< written by load_mailboxes
  std::array<std::uint32_t, 3> loaded_us32_{};  ///< when each mailbox was requested
  volatile std::uint32_t bus_off_events_ = 0;
  volatile std::uint32_t tx_aborted_ = 0;
  std::uint32_t rx_overruns_ = 0;
  std::uint32_t frames_sent_ = 0;
  bool listen_only_ = false;
  bool ready_ = false;
};

}  // namespace ahrs::hal::stm32f4
