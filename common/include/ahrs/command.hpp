// The board's command protocol (docs/protocol.md): NMEA-style text sentences, one command per
// line, each answered by one reply. The same sentences travel on the UART and, segmented, on CAN.
// Freestanding: no heap, no exceptions; the board's parser and the host's encoder/decoder.
//
//   command = "$GPCMD," seq "," verb *("," arg) "*" HH CR LF      ; host -> board
//   reply   = "$GPRSP," seq "," verb "," ("OK" *("," field) / "ERR," reason) "*" HH CR LF
//   seq     = 1*5DIGIT (0..65535); a reply to a line whose seq could not be read says "-"
//   HH      = the NMEA checksum (checksum.hpp)
//   A sentence is at most kMaxSentenceLength bytes with its CR LF (NMEA's 82).
//
// Verbs and arguments (the board's replies in command_reply_fields below):
//   INFO                      identify; also (re)starts the sequence window
//   STATUS                    settings and the command counters
//   RATE,<hz>                 10..1000
//   FORM,PAPER|CHECKED        UART frame form
//   UART,ON|OFF   CAN,ON|OFF  sample and status output on that link
//   WBEGIN,<size>,<crc8hex>   start a record write: size == 108, the CRC-32 of all its bytes
//   WDATA,<off>,<hex>,<crc8hex>  1..16 bytes at <off> (in order), the CRC-32 of those bytes
//   WEND                      check the whole record, then erase and program the flash
//   READ,<off>                up to 16 record bytes from the flash at <off>
//   REBOOT                    reply, then reset
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace ahrs {

inline constexpr std::size_t kMaxSentenceLength = 82;  ///< with CR LF, as NMEA-0183
inline constexpr std::size_t kRecordChunkBytes = 16;   ///< data bytes of one WDATA / READ
inline constexpr std::uint32_t kMinCommandRateHz = 10;
inline constexpr std::uint32_t kMaxCommandRateHz = 1000;

enum class CommandVerb : std::uint8_t {
  kInfo,
  kStatus,
  kRate,
  kForm,
  kUart,
  kCan,
  kWriteBegin,
  kWriteData,
  kWriteEnd,
  kRead,
  kReboot,
};
inline constexpr std::size_t kCommandVerbCount = 11;

/// The verb's wire name ("INFO", "WDATA", ...).
const char* to_string(CommandVerb v);

/// Why a command was refused; the wire token is to_string(). The first four are the classes the
/// board counts separately; the rest are counted together as refused.
enum class CommandError : std::uint8_t {
  kNone,
  kMalformed,   ///< "syntax": not a $GPCMD sentence, bad checksum, unknown verb, bad arguments
  kOversized,   ///< "length": longer than kMaxSentenceLength
  kOutOfOrder,  ///< "order": seq behind the window, or a WDATA offset other than the next
  kReplayed,    ///< "replay": the seq of the last accepted command again
  kRange,       ///< "range": an argument outside its range
  kState,       ///< "state": WDATA/WEND without WBEGIN, WEND before all bytes came
  kCrc,         ///< "crc": a chunk's or the whole record's CRC-32 does not match
  kRecord,      ///< "record": the record's own checks failed (magic, version, ranges)
  kFlash,       ///< "flash": erase, program or read of the flash failed
  kNoRecord,    ///< "norecord": READ with no valid record in flash
  kBusy,        ///< "busy": the reply link had no room (CAN); the command was not run
};
const char* to_string(CommandError e);

/// One parsed command. `value`: RATE hz, FORM 1 = paper / 0 = checked, UART/CAN 1 = on,
/// WBEGIN size, WDATA/READ offset. `crc`: WBEGIN's record CRC, WDATA's chunk CRC.
struct Command {
  std::uint16_t seq = 0;
  CommandVerb verb = CommandVerb::kInfo;
  std::uint32_t value = 0;
  std::uint32_t crc = 0;
  std::uint8_t data_len = 0;
  std::array<std::byte, kRecordChunkBytes> data{};
};

struct ParsedCommand {
  CommandError error = CommandError::kNone;
  bool has_seq = false;  ///< seq was readable (the reply can name it)
  bool has_verb = false;
  Command command{};
};

/// Parses one line without its CR LF (e.g. "$GPCMD,7,RATE,200*hh").
ParsedCommand parse_command(std::string_view line);

/// Writes "$GPCMD,...*hh\r\n". Returns the length, 0 when `out` is too small.
std::size_t encode_command(const Command& c, std::span<char> out);

/// Collects bytes into lines (LF-terminated, CR dropped); lines longer than the buffer are
/// reported once as oversized and skipped up to their LF.
class LineAssembler {
 public:
  enum class Event : std::uint8_t { kNone, kLine, kOversized };
  Event push(char c);
  /// The last complete line (valid after kLine until the next push).
  [[nodiscard]] std::string_view line() const { return {buf_.data(), len_}; }

 private:
  std::array<char, kMaxSentenceLength> buf_{};
  std::size_t len_ = 0;
  bool skipping_ = false;
  bool done_ = false;
};

/// The board's sequence check: the first command, and every INFO, (re)start the window; then a
/// seq must be ahead of the last accepted one by 1..32767 (modulo 65536).
class SequenceWindow {
 public:
  /// kNone (accept and remember), kReplayed or kOutOfOrder.
  CommandError check(std::uint16_t seq, CommandVerb verb);

 private:
  std::uint16_t last_ = 0;
  bool started_ = false;
};

/// Builds a reply sentence in a fixed buffer.
///   ReplyWriter w(seq, has_seq, verb_token); w.field_u32(200); std::string_view s = w.finish_ok();
class ReplyWriter {
 public:
  ReplyWriter(std::uint16_t seq, bool has_seq, std::string_view verb);
  void field(std::string_view text);
  void field_u32(std::uint32_t v);
  void field_hex32(std::uint32_t v);                   ///< 8 upper-case hex digits
  void field_bytes(std::span<const std::byte> bytes);  ///< 2 hex digits a byte
  /// The sentence with "OK" and the fields, checksum and CR LF ("" when it overflowed).
  std::string_view finish_ok();
  /// "ERR,<reason>" (fields ignored). Each finish at most once.
  std::string_view finish_error(CommandError e);

 private:
  std::array<char, kMaxSentenceLength> buf_{};
  std::size_t len_ = 0;
  std::size_t head_len_ = 0;  ///< after "$GPRSP,<seq>,<verb>"
  bool overflow_ = false;
};

/// A reply as the host reads it (views into the line given to parse_reply).
struct ReplyView {
  static constexpr std::size_t kMaxFields = 16;
  bool valid = false;  ///< a well-formed $GPRSP with a good checksum
  bool has_seq = false;
  std::uint16_t seq = 0;
  std::string_view verb;
  bool ok = false;
  CommandError error = CommandError::kNone;  ///< when !ok
  std::string_view error_token;              ///< when !ok, as received
  std::array<std::string_view, kMaxFields> fields{};
  std::size_t field_count = 0;
};
ReplyView parse_reply(std::string_view line);

// ---------------------------------------------------------------------------------------------
// On CAN: the same sentences, segmented. Requests on base + 6, responses on base + 7 (the
// board's filter passes only base + 6). Each frame: byte 0 = message counter (high nibble, +1 a
// sentence, modulo 16) and the frame's index in the sentence (low nibble), bytes 1..7 the next
// bytes of the sentence; the last frame may be shorter. The sentence ends with its LF. A sentence
// of 82 bytes takes 12 frames.
inline constexpr std::size_t kCanSegmentBytes = 7;
inline constexpr std::size_t kMaxCanSegments =
    (kMaxSentenceLength + kCanSegmentBytes - 1) / kCanSegmentBytes;

/// One frame of a segmented sentence (id, dlc 1..8, data).
struct CanSegment {
  std::uint8_t dlc = 0;
  std::array<std::uint8_t, 8> data{};
};

/// Splits `sentence` (with its CR LF) into frames; returns the count, 0 when it is longer than
/// kMaxSentenceLength or `out` is too small.
std::size_t segment_sentence(std::string_view sentence, std::uint8_t counter,
                             std::span<CanSegment> out);

/// What one frame did to the sentence being put together.
struct CanPushResult {
  /// kOutOfOrder: a frame with the wrong index or counter (the sentence so far dropped);
  /// kOversized: no LF within kMaxSentenceLength bytes; kMalformed: a frame without data.
  CommandError error = CommandError::kNone;
  bool complete = false;          ///< a sentence is complete: line() has it without CR LF
  bool dropped_previous = false;  ///< a first frame came while a sentence was under way: that
                                  ///< one was dropped (out of order); this frame starts anew
};

/// Puts segmented sentences back together, frame by frame.
class CanSentenceAssembler {
 public:
  CanPushResult push(std::uint8_t dlc, std::span<const std::uint8_t, 8> data);
  [[nodiscard]] std::string_view line() const { return {buf_.data(), len_}; }

 private:
  std::array<char, kMaxSentenceLength> buf_{};
  std::size_t len_ = 0;
  std::uint8_t counter_ = 0;
  std::uint8_t next_index_ = 0;
  bool active_ = false;
};

/// Unsigned decimal (1..10 digits, no sign) within max; false otherwise.
bool parse_decimal(std::string_view s, std::uint32_t max, std::uint32_t& out);
/// Exactly 8 hex digits.
bool parse_hex32(std::string_view s, std::uint32_t& out);
/// 2 hex digits a byte into out; false for an odd count, a bad digit or too many bytes.
bool parse_hex_bytes(std::string_view s, std::span<std::byte> out, std::size_t& n);

}  // namespace ahrs
