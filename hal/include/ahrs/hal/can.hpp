// Classic CAN 2.0 bus (11-bit or 29-bit IDs, up to 8 data bytes), non-blocking.
//
//   ahrs::hal::CanFrame f{.id = 0x100, .dlc = 8};
//   ahrs::Status s = can.send(f);   // kResourceExhausted: no free mailbox / queue full (drop,
//   count) ahrs::Result<ahrs::hal::CanFrame> r = can.receive(10);  // wait up to 10 ms
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "ahrs/can_layout.hpp"
#include "ahrs/status.hpp"

namespace ahrs::hal {

/// One classic CAN frame.
struct CanFrame {
  std::uint32_t id = 0;   ///< 11-bit (standard) or 29-bit (extended) identifier
  bool extended = false;  ///< 29-bit identifier
  bool remote = false;    ///< remote transmission request (no data)
  std::uint8_t dlc = 0;   ///< data length, 0..8
  std::array<std::byte, 8> data{};
  std::uint64_t timestamp_us = 0;  ///< receive time (monotonic), 0 when unknown; ignored on send

  friend constexpr bool operator==(const CanFrame& a, const CanFrame& b) {
    if (a.id != b.id || a.extended != b.extended || a.remote != b.remote || a.dlc != b.dlc) {
      return false;
    }
    for (std::size_t i = 0; i < a.dlc && i < 8; ++i) {
      if (a.data[i] != b.data[i]) return false;
    }
    return true;
  }
};

/// Largest standard and extended identifiers.
inline constexpr std::uint32_t kCanMaxStandardId = 0x7FF;
inline constexpr std::uint32_t kCanMaxExtendedId = 0x1FFFFFFF;

/// CanBus::tx_space() of a backend that cannot tell.
inline constexpr std::size_t kCanTxSpaceUnknown = static_cast<std::size_t>(-1);

/// Controller state as the error counters define it (ISO 11898-1), or listen-only: the controller
/// receives (and acknowledges nothing) but never transmits; send() then refuses every frame.
enum class CanBusState : std::uint8_t { kErrorActive, kErrorPassive, kBusOff, kListenOnly };

/// Counters a CAN backend keeps since it was opened (wrap at 2^32); zero where it cannot tell.
struct CanCounters {
  std::uint32_t bus_off_events = 0;  ///< entries into bus-off
  std::uint32_t tx_aborted = 0;      ///< frames given up after pending longer than the backend's
                                     ///< bound: nobody acknowledged them (no transceiver, or no
                                     ///< other node on the bus)
  std::uint32_t rx_overruns = 0;     ///< received frames lost because the receive FIFO was full
  friend constexpr bool operator==(const CanCounters&, const CanCounters&) = default;
};

/// A CAN controller or a SocketCAN socket.
class CanBus {
 public:
  virtual ~CanBus() = default;

  /// Queues `frame` for transmission without waiting. kResourceExhausted when the TX mailboxes or
  /// queue are full, kUnavailable when bus-off or the interface is down, kInvalidArgument for a
  /// bad id or dlc > 8.
  Status send(const CanFrame& frame) {
    if (frame.dlc > 8) return StatusCode::kInvalidArgument;
    if (frame.id > (frame.extended ? kCanMaxExtendedId : kCanMaxStandardId)) {
      return StatusCode::kInvalidArgument;
    }
    return DoSend(frame);
  }

  /// Next received frame, waiting at most `timeout_ms` (0: do not wait). kDeadlineExceeded when
  /// none arrived, kUnavailable when the interface has gone.
  Result<CanFrame> receive(std::uint32_t timeout_ms) { return DoReceive(timeout_ms); }

  /// Current controller state.
  [[nodiscard]] CanBusState state() const { return DoState(); }

  /// Error and loss counters of the backend.
  [[nodiscard]] CanCounters counters() const { return DoCounters(); }

  /// Frames that send() would accept now at least (free mailboxes + queue room), so a caller can
  /// send a multi-frame set whole or not at all. kCanTxSpaceUnknown when the backend cannot tell.
  [[nodiscard]] std::size_t tx_space() const { return DoTxSpace(); }

 private:
  virtual Status DoSend(const CanFrame& frame) = 0;
  virtual Result<CanFrame> DoReceive(std::uint32_t timeout_ms) = 0;
  [[nodiscard]] virtual CanBusState DoState() const { return CanBusState::kErrorActive; }
  [[nodiscard]] virtual CanCounters DoCounters() const { return {}; }
  [[nodiscard]] virtual std::size_t DoTxSpace() const { return kCanTxSpaceUnknown; }
};

/// Converts the protocol's frame (SocketCAN-style flag bits in id) to the HAL's.
constexpr CanFrame to_hal(const ahrs::CanFrame& p) {
  CanFrame f;
  f.extended = (p.id & ahrs::kCanEffFlag) != 0;
  f.remote = (p.id & ahrs::kCanRtrFlag) != 0;
  f.id = p.id & (f.extended ? kCanMaxExtendedId : kCanMaxStandardId);
  f.dlc = p.dlc > 8 ? 8 : p.dlc;
  for (std::size_t i = 0; i < 8; ++i) f.data[i] = std::byte{p.data[i]};
  return f;
}

/// Converts the HAL's frame to the protocol's (flags folded into id as SocketCAN does).
constexpr ahrs::CanFrame to_proto(const CanFrame& f) {
  ahrs::CanFrame p;
  p.id = f.id | (f.extended ? ahrs::kCanEffFlag : 0U) | (f.remote ? ahrs::kCanRtrFlag : 0U);
  p.dlc = f.dlc;
  for (std::size_t i = 0; i < 8; ++i) p.data[i] = static_cast<std::uint8_t>(f.data[i]);
  return p;
}

}  // namespace ahrs::hal
