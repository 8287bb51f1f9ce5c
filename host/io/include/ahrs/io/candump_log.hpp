// CAN logs in the can-utils `candump -l` format, so that `canplayer -I FILE` replays them and
// `candump -l` captures are read here.
//
//   (1699999999.123456) vcan0 100#2A009B7C98928C74
//   (1699999999.123481) vcan0 101#2A008F778A291B79
//   (1699999999.123502) vcan0 20000080#0000000000000000      <- an error frame (CAN_ERR_FLAG)
//
//  - "(" seconds "." six-digit microseconds ")" of the receive time (CLOCK_REALTIME), a space,
//    the interface name, a space, the frame;
//  - frame: a standard ID as three upper-case hex digits, an extended ID as eight (bit 31 of
//    SocketCAN's can_id, CAN_EFF_FLAG, is implied by the length), an error frame as eight digits
//    with CAN_ERR_FLAG (0x20000000) set; '#'; then 0..8 data bytes as two hex digits each, or
//    "R" (optionally followed by a DLC digit) for a remote frame;
//  - CAN FD lines ("##") are recognised and skipped (counted): our board sends classic CAN only.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "ahrs/hal/can.hpp"

namespace ahrs::io {

inline constexpr std::uint32_t kCanErrFlag = 0x20000000u;

/// One candump log line.
struct CandumpRecord {
  std::int64_t t_us = 0;     ///< receive time, microseconds since the epoch
  std::string interface;     ///< e.g. "vcan0"
  hal::CanFrame frame;       ///< data or remote frame (for an error frame: id = class bits)
  bool error_frame = false;  ///< CAN_ERR_FLAG was set
};

enum class CandumpParse { kOk, kFd, kMalformed };

/// Parses one line (no "\n"). kFd for a CAN FD frame (skipped by callers).
CandumpParse parse_candump_line(std::string_view line, CandumpRecord& out);

/// Appends the log line for a frame (with "\n").
void format_candump_line(std::int64_t t_us, std::string_view interface, const hal::CanFrame& frame,
                         bool error_frame, std::string& out);

}  // namespace ahrs::io
