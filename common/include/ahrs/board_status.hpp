// Board status: the health counters the firmware reports periodically, and its text sentence.
//
// The board sends a status message about once per second on every output link: over UART as the
// text sentence below (always in checked form), over CAN as three status frames (can_layout.hpp).
// The host's GpadcDecoder (gpadc.hpp) recognises the sentence on the same stream as the $GPADC
// frames and returns it as a Message of kind kStatus.
//
// Grammar (ABNF-ish; all numbers unsigned decimal without sign or leading '+', at most 10 digits,
// each in its field's range, otherwise the sentence is rejected):
//
//   status    = "$GPSTS," body "*" HH CR LF
//   body      = uptime_s "," samples "," uart_frames_dropped "," spi_faults "," fw_version ","
//               watchdog_resets "," sample_rate_hz "," cal_state "," clock_fallback ","
//               sample_gap "," can_state "," can_sets_dropped "," can_tx_aborted ","
//               can_bus_off "," can_rx_overruns "," uart_rx_bytes "," uart_rx_overruns
//   uptime_s, samples, uart_frames_dropped, spi_faults = DEC32      ; 0..4294967295
//   fw_version      = DEC8 "." DEC8                                 ; major.minor, 0..255 each
//   watchdog_resets = DEC16                                         ; 0..65535
//   sample_rate_hz  = DEC16
//   cal_state       = "0" / "1" / "2" / "3"                         ; CalibrationState below
//   clock_fallback  = "0" / "1"
//   sample_gap      = "0" / "1"
//   can_state       = "0" / "1" / "2" / "3" / "4"                   ; CanState below
//   can_sets_dropped = DEC32
//   can_tx_aborted  = DEC16
//   can_bus_off, can_rx_overruns = DEC8                             ; 0..255
//   uart_rx_bytes, uart_rx_overruns = DEC32
//   HH              = 2 hex digits: XOR of the bytes between '$' and '*' (checksum.hpp)
//
// 17 fields; at their widest the body is 124 bytes (the decoder takes up to 128, gpadc.hpp).
//
// Worked example (one hour up at 100 Hz, firmware 1.2, valid calibration, crystal fine, CAN on
// the bus and sending, 12 command bytes received on the UART):
//
//   BoardStatus{.uptime_s = 3600, .samples = 360000, .firmware_version = 0x0102,
//               .sample_rate_hz = 100, .calibration_state = CalibrationState::kValid,
//               .can_state = CanState::kErrorActive, .uart_rx_bytes = 12}
//   -> "$GPSTS,3600,360000,0,0,1.2,0,100,1,0,0,1,0,0,0,0,12,0*70\r\n"
//
// The XOR of "GPSTS,3600,360000,0,0,1.2,0,100,1,0,0,1,0,0,0,0,12,0" is 0x70.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace ahrs {

/// State of the calibration record in the board's flash (firmware/app reads it at start-up).
enum class CalibrationState : std::uint8_t {
  kMissing = 0,     ///< no record: the board streams raw codes only
  kValid = 1,       ///< record present, CRC and version good
  kBadCrc = 2,      ///< record present but its CRC does not match
  kBadVersion = 3,  ///< record of an unknown layout version
};
inline constexpr std::uint8_t kCalibrationStateCount = 4;

constexpr const char* to_string(CalibrationState s) {
  switch (s) {
    case CalibrationState::kMissing:
      return "missing";
    case CalibrationState::kValid:
      return "valid";
    case CalibrationState::kBadCrc:
      return "bad_crc";
    case CalibrationState::kBadVersion:
      return "bad_version";
  }
  return "unknown";
}

/// The board's CAN controller as the status reports it.
enum class CanState : std::uint8_t {
  kOff = 0,           ///< no CAN: not configured, or no controller and bus answered at start-up
  kErrorActive = 1,   ///< on the bus, sending
  kErrorPassive = 2,  ///< on the bus with many errors (TEC or REC >= 128), e.g. no other node
                      ///< acknowledges: no transceiver, or alone on the bus
  kBusOff = 3,        ///< off the bus after too many errors, rejoining (128 x 11 recessive bits)
  kListenOnly = 4,    ///< silent: receives, never transmits (the clock fell back to the internal
                      ///< oscillator, whose tolerance CAN bit timing cannot take; firmware.md)
};
inline constexpr std::uint8_t kCanStateCount = 5;

constexpr const char* to_string(CanState s) {
  switch (s) {
    case CanState::kOff:
      return "off";
    case CanState::kErrorActive:
      return "active";
    case CanState::kErrorPassive:
      return "passive";
    case CanState::kBusOff:
      return "bus-off";
    case CanState::kListenOnly:
      return "listen-only";
  }
  return "unknown";
}

/// The board's health report. All counters count from power-up and wrap at their width.
struct BoardStatus {
  std::uint32_t uptime_s = 0;             ///< seconds since reset
  std::uint32_t samples = 0;              ///< sample sets taken since reset (modulo 2^32)
  std::uint32_t uart_frames_dropped = 0;  ///< UART sample frames dropped: TX queue full or link
                                          ///< gone (sampling never blocks)
  std::uint32_t spi_faults = 0;           ///< ADC bursts that failed (timeout, bad reply)
  std::uint16_t firmware_version = 0;     ///< major << 8 | minor
  std::uint16_t watchdog_resets = 0;      ///< resets caused by the watchdog (kept across resets)
  std::uint16_t sample_rate_hz = 0;       ///< configured sampling rate; dt = 1 / rate
  CalibrationState calibration_state = CalibrationState::kMissing;
  bool clock_fallback = false;  ///< the crystal failed; running on the internal RC oscillator
  /// The board skipped sample ticks since the last status it sent (a flash erase stalls the
  /// chip): the counter of the next frame jumps by the ticks skipped. Set until a status
  /// carrying it went out, so the host can count the gap as the board's own.
  bool sample_gap = false;
  CanState can_state = CanState::kOff;
  std::uint32_t can_sets_dropped = 0;  ///< sample sets not (completely) sent on CAN: no free
                                       ///< mailbox, or the controller refused a frame
  std::uint16_t can_tx_aborted = 0;    ///< frames given up after pending too long (no ACK)
  std::uint8_t can_bus_off = 0;        ///< entries into bus-off
  std::uint8_t can_rx_overruns = 0;    ///< received frames lost: receive FIFO full
  std::uint32_t uart_rx_bytes = 0;     ///< bytes received on the UART (the command channel)
  std::uint32_t uart_rx_overruns = 0;  ///< received bytes lost: receive queue full or hardware
                                       ///< overrun

  friend constexpr bool operator==(const BoardStatus&, const BoardStatus&) = default;
};

constexpr std::uint16_t make_firmware_version(std::uint8_t major, std::uint8_t minor) {
  return static_cast<std::uint16_t>((major << 8) | minor);
}

/// Longest status sentence, CR LF included ("$GPSTS," + all fields at their widest + "*hh\r\n").
inline constexpr std::size_t kMaxStatusLength = 1 + 124 + 5;

/// Writes the status sentence (CR LF included, no NUL) into `out`.
/// Returns the number of bytes written, or 0 when `out` is too small (nothing is written then).
/// kMaxStatusLength bytes are always enough.
std::size_t encode_status(const BoardStatus& status, std::span<char> out);

/// Parses the fields of a status sentence body: the bytes after "$GPSTS," up to, not including,
/// the '*'. The checksum is the caller's business (GpadcDecoder checks it first).
/// Returns nullopt for a wrong field count, a non-digit or a value out of its field's range.
std::optional<BoardStatus> parse_status_fields(std::span<const char> fields);

}  // namespace ahrs
