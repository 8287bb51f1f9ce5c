// The host side of the board's command channel (docs/protocol.md): one command at a time, each
// waiting for its reply, over a byte stream (a serial port or a pty). Everything else that
// arrives meanwhile (the sample frames and status sentences of a board that keeps streaming) is
// handed to `on_other_bytes`, so that a caller that decodes frames loses none of them.
//
//   auto client = ahrs::io::BoardClient::open_serial("/dev/ttyUSB0", 115200);
//   if (!client) return client.error();
//   auto info = client->info();                       // INFO: firmware, build, UID, record
//   auto s = client->set_rate(200);                   // RATE,200
//   auto w = client->write_calibration(cal);          // write, read back, compare
//   auto c = client->read_calibration();              // the board's record
//
// Errors (host::Expected): kDeadlineExceeded "the board did not answer VERB within N ms",
// kFailedPrecondition "the board refused VERB: REASON (what it means)", kDataLoss for a read-back
// that differs, kNotFound for a board without a record, kUnavailable for a link that went away.
// The messages name the device.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "ahrs/board_status.hpp"
#include "ahrs/calibration.hpp"
#include "ahrs/command.hpp"
#include "ahrs/gpadc.hpp"
#include "ahrs/hal/byte_stream.hpp"
#include "ahrs/hal/can.hpp"
#include "ahrs/host/expected.hpp"

namespace ahrs::io {

/// The INFO reply.
struct BoardInfo {
  std::string firmware;  ///< "major.minor"
  std::string build_id;  ///< 8 hex digits
  std::string uid;       ///< 24 hex digits (the STM32's 96-bit UID; the simulator's own)
  CalibrationState record = CalibrationState::kMissing;
};

/// The STATUS reply (the command counters wrap at 16 bits on the wire).
struct BoardSettings {
  std::uint32_t rate_hz = 0;
  FrameForm form = FrameForm::kChecked;
  bool uart_output = true;
  bool can_output = true;
  CalibrationState record = CalibrationState::kMissing;
  std::array<std::uint32_t, 6> counters{};  ///< accepted, malformed, oversized, order, replay,
                                            ///< refused
};

class BoardClient {
 public:
  /// Bytes that arrived and are not a reply (frames, status, banner text).
  using BytesSink = std::function<void(std::span<const std::byte>)>;

  /// Over `link`, which must outlive the client. `name` prefixes error messages (the device).
  BoardClient(hal::ByteStream& link, std::string name);
  /// Over CAN: requests on base + 6, replies from base + 7 (docs/protocol.md, "On CAN").
  BoardClient(hal::CanBus& bus, std::uint16_t base_id, std::string name);
  /// Opens a SocketCAN interface with a filter for the response ID.
  static host::Expected<std::unique_ptr<BoardClient>> open_can(const std::string& interface,
                                                               std::uint16_t base_id);
  /// Opens a serial port (or pty). The first command of a client is preceded by INFO, which
  /// restarts the board's sequence window.
  static host::Expected<std::unique_ptr<BoardClient>> open_serial(const std::string& path,
                                                                  std::uint32_t baud);
  ~BoardClient();
  BoardClient(const BoardClient&) = delete;
  BoardClient& operator=(const BoardClient&) = delete;

  void set_timeout_ms(std::uint32_t ms) { timeout_ms_ = ms; }
  void set_other_bytes(BytesSink sink) { on_other_bytes_ = std::move(sink); }

  host::Expected<BoardInfo> info();
  host::Expected<BoardSettings> status();
  host::Expected<void> set_rate(std::uint32_t rate_hz);
  host::Expected<void> set_form(FrameForm form);
  host::Expected<void> set_uart_output(bool on);
  host::Expected<void> set_can_output(bool on);
  /// WBEGIN, WDATA x7, WEND, then READ x7 and a byte-for-byte comparison.
  host::Expected<void> write_calibration(const Calibration& cal);
  /// The record's bytes (kNotFound: the board has none).
  host::Expected<std::vector<std::byte>> read_record();
  /// read_record() checked and decoded.
  host::Expected<Calibration> read_calibration();
  host::Expected<void> reboot();

  /// One command, one reply: the reply's fields (OK), or the error. `c.seq` is filled in.
  host::Expected<std::vector<std::string>> transact(Command c);

 private:
  explicit BoardClient(std::string name);
  host::Expected<std::string> await_reply(std::uint16_t seq, std::string_view verb);
  /// Splits received bytes: $GPRSP sentences into `replies`, all else to on_other_bytes_.
  void take_bytes(std::span<const std::byte> bytes, std::vector<std::string>& replies);

  host::Expected<void> send_sentence(std::span<const char> sentence);
  /// Waits up to `timeout_ms` for input; appends the replies that came.
  host::Expected<void> receive(std::uint32_t timeout_ms, std::vector<std::string>& replies);

  hal::ByteStream* link_ = nullptr;  ///< serial, or
  hal::CanBus* bus_ = nullptr;       ///< CAN
  std::uint16_t base_id_ = 0x100;
  CanSentenceAssembler can_rx_;
  std::uint8_t can_counter_ = 0;
  std::unique_ptr<hal::ByteStream> owned_;
  std::unique_ptr<hal::CanBus> owned_bus_;
  std::string name_;
  std::uint32_t timeout_ms_ = 1000;
  std::uint16_t seq_;
  BytesSink on_other_bytes_;
  std::string head_;   ///< a sentence start not yet known to be a reply ("$GPR")
  std::string reply_;  ///< the reply being received
  bool in_reply_ = false;
  bool synced_ = false;  ///< an INFO went through: the board's window follows our seq
};

/// What a refusal means, for the user ("range" -> "an argument is outside its range").
std::string_view explain(CommandError e);

}  // namespace ahrs::io
