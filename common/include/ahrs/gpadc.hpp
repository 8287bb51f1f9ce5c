// The $GPADC text protocol: the paper's frame, our checked form, and a streaming decoder.
//
// PAPER FORM (paper section 2.2), byte for byte, emitted by the firmware in paper mode:
//
//   $GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,N
//
//   nine fields, accelerometer X Y Z, gyro X Y Z, magnetometer X Y Z (ahrs::Channel order),
//   each a 16-bit ADC code written "0x" + 4 upper-case hex digits; the field "N" ends the frame.
//   Nothing follows the N: no checksum, no counter, no line ending. The decoder therefore treats
//   the 'N' itself as the end of a paper frame and returns the frame on that byte, without
//   waiting for more input; CR and LF bytes outside a sentence are ignored, so a paper frame
//   followed by CR LF (or LF) is accepted as well.
//
// CHECKED FORM (ours, the default): NMEA-0183 style, a tenth field with the sample counter, the
// checksum and CR LF:
//
//   $GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4E\r\n
//
//   counter: the board's sample counter modulo 65536, written like a code; it increments by one
//            per sample set, so the host sees lost samples and derives dt from the board's clock
//            (dt = delta counter / sample rate, sample rate from the status sentence). The same
//            counter is on CAN (can_layout.hpp). The host unwraps it.
//   *4E:     "*" + the XOR of every byte between '$' and '*' (here of
//            "GPADC,0x7C9B,...,0x9101,0x002A,N" = 0x4E) as two hex digits, then CR LF.
//   Second worked example: all codes 0x8000, counter 0xFFFF:
//   $GPADC,0x8000,0x8000,0x8000,0x8000,0x8000,0x8000,0x8000,0x8000,0x8000,0xFFFF,N*3B\r\n
//
// GRAMMAR accepted by GpadcDecoder (the encoder writes the canonical subset: 4 upper-case
// digits per value, upper-case checksum):
//
//   stream   = *( paper / checked / status / other / CR / LF / garbage )
//   paper    = "$GPADC" 9( "," value ) ",N"
//   checked  = "$GPADC" 9( "," value ) "," value ",N*" HH CR LF        ; 10th value: counter
//   status   = "$GPSTS," ... "*" HH CR LF                               ; board_status.hpp
//   value    = "0x" 1*HEXDIG                   ; value <= 0xFFFF; HEXDIG = 0-9 A-F a-f
//   HH       = 2HEXDIG                          ; XOR of the bytes between '$' and '*'
//   other    = "$" any other sentence id (e.g. $GPGGA): counted, skipped up to the next '$' or LF
//   garbage  = bytes outside a sentence other than '$', CR, LF: skipped and counted (the rest of
//              a rejected sentence, up to its LF or the next '$', is skipped uncounted)
//
//   The body ('$' excluded, '*' excluded) is at most kMaxBodyLength bytes. A '$' always starts a
//   new sentence; a sentence in progress is then counted as truncated. For a checked frame the
//   checksum is verified before the fields, so a corrupted byte counts as a bad checksum.
//   For a $GPADC sentence the first ",N" ends the field list: 9 values make a paper frame,
//   10 values a checked frame that must go on with "*" HH CR LF; any other count is rejected.
//
// Both forms may arrive on one stream, mixed freely with status sentences.
//
// The decoder never allocates: a fixed buffer inside the object; each byte is copied once and
// each sentence parsed once when it ends (bounded by kMaxBodyLength).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>

#include "ahrs/board_status.hpp"
#include "ahrs/sample.hpp"

namespace ahrs {

/// The two $GPADC frame forms.
enum class FrameForm : std::uint8_t {
  kPaper,    ///< the paper's frame: 9 codes, "N", nothing else
  kChecked,  ///< ours: 9 codes, counter, "N", "*hh", CR LF
};

/// Length of a paper frame (it has no line ending).
inline constexpr std::size_t kPaperFrameLength = 71;
/// Length of a checked frame, CR LF included.
inline constexpr std::size_t kCheckedFrameLength = 83;
/// Longest frame the encoder writes (bytes, CR LF included). An `out` buffer of this size always
/// suffices for encode_frame.
inline constexpr std::size_t kMaxFrameLength = kCheckedFrameLength;
/// Longest sentence body the decoder accepts: the bytes after '$' up to '*' (or up to the end
/// of a paper frame). Longer sentences are rejected as too long. Leaves room for leading zeros.
inline constexpr std::size_t kMaxBodyLength = 128;

/// Writes one frame of `sample` in `form` into `out`. `counter` is used by the checked form
/// only. Returns the number of bytes written, or 0 when `out` is too small (nothing written).
std::size_t encode_frame(const ahrs::RawSample& sample, FrameForm form, std::uint16_t counter,
                         std::span<char> out);

/// Unwraps the 16-bit sample counter (text and CAN) into a 64-bit sample index. Each new counter
/// is taken as the nearest index to the previous one: a step of -32768..+32767 (modulo 65536).
/// So lost samples show as steps > 1, and repeated or reordered frames as steps <= 0. More than
/// 32767 samples lost in a row cannot be told apart from a step back; at 1 kHz that is a gap of
/// 32 s, which the host should catch by arrival time.
class CounterUnwrapper {
 public:
  /// The index of `counter`; the first call returns `counter` itself.
  constexpr std::int64_t unwrap(std::uint16_t counter) {
    if (!started_) {
      started_ = true;
      last_ = counter;
      return last_;
    }
    const auto step = static_cast<std::int16_t>(static_cast<std::uint16_t>(counter - last_));
    last_ += step;
    return last_;
  }
  constexpr void reset() { started_ = false; }

 private:
  std::int64_t last_ = 0;
  bool started_ = false;
};

/// One accepted $GPADC frame.
struct DecodedFrame {
  ahrs::RawSample sample{};
  FrameForm form = FrameForm::kPaper;
  bool has_counter = false;   ///< true for the checked form
  std::uint16_t counter = 0;  ///< valid when has_counter (board sample counter modulo 65536)

  friend constexpr bool operator==(const DecodedFrame&, const DecodedFrame&) = default;
};

enum class MessageKind : std::uint8_t { kFrame, kStatus };

/// What the decoder returns: a sample frame or a board status (only the member named by `kind`
/// is meaningful).
struct Message {
  MessageKind kind = MessageKind::kFrame;
  DecodedFrame frame{};  ///< when kind == kFrame
  BoardStatus status{};  ///< when kind == kStatus
};

/// Why the decoder rejected input; one counter each. Every sentence the decoder starts (every '$'
/// it sees) ends as exactly one accepted message or exactly one rejection, so
///   sentences_started == accepted_total() + rejected_total() + (in_sentence() ? 1 : 0)
/// (until reset() drops a sentence in progress uncounted).
struct DecoderCounters {
  // accepted
  std::uint64_t accepted_paper = 0;    ///< paper frames returned
  std::uint64_t accepted_checked = 0;  ///< checked frames returned
  std::uint64_t accepted_status = 0;   ///< status sentences returned
  // rejected sentences
  std::uint64_t bad_field_count = 0;     ///< $GPADC with other than 9 or 10 values before ",N"
  std::uint64_t missing_hex_prefix = 0;  ///< a value not starting with "0x"
  std::uint64_t non_hex_digit = 0;       ///< a value with a non-hex digit or no digits
  std::uint64_t value_out_of_range = 0;  ///< a value over 0xFFFF
  std::uint64_t bad_checksum = 0;        ///< "*hh" mismatch or hh not two hex digits
  std::uint64_t missing_checksum = 0;    ///< checked frame: ",N" not followed by '*'
  std::uint64_t missing_terminator = 0;  ///< $GPADC ended ('*', CR or LF) before ",N"
  std::uint64_t missing_line_end = 0;    ///< "*hh" not followed by CR LF
  std::uint64_t too_long = 0;            ///< body over kMaxBodyLength bytes
  std::uint64_t truncated = 0;           ///< a '$' arrived inside a sentence
  std::uint64_t unknown_sentence = 0;    ///< sentence id other than GPADC/GPSTS (skipped)
  std::uint64_t bad_status_field = 0;    ///< $GPSTS with a bad field (count, digit, range)
  // bookkeeping
  std::uint64_t sentences_started = 0;  ///< '$' bytes seen
  std::uint64_t garbage_bytes = 0;      ///< bytes between sentences other than CR/LF (skipped);
                                        ///< the rest of a rejected sentence, up to its LF or
                                        ///< the next '$', is skipped without counting
  std::uint64_t bytes = 0;              ///< every byte pushed

  constexpr std::uint64_t accepted_total() const {
    return accepted_paper + accepted_checked + accepted_status;
  }
  constexpr std::uint64_t rejected_total() const {
    return bad_field_count + missing_hex_prefix + non_hex_digit + value_out_of_range +
           bad_checksum + missing_checksum + missing_terminator + missing_line_end + too_long +
           truncated + unknown_sentence + bad_status_field;
  }
  friend constexpr bool operator==(const DecoderCounters&, const DecoderCounters&) = default;
};

/// Streaming decoder for $GPADC (both forms) and $GPSTS sentences, one byte at a time.
///
///   GpadcDecoder dec;
///   dec.feed(bytes_just_read, [&](const Message& m) {
///     if (m.kind == MessageKind::kFrame) use(m.frame); else report(m.status);
///   });
///   dec.counters().bad_checksum ...
class GpadcDecoder {
 public:
  /// Pushes one byte; returns a message when this byte completes one.
  std::optional<Message> push(char c) {
    // Inline fast path for the common case, an ordinary byte inside a sentence body.
    if (state_ == State::kBody && len_ < 1 + kMaxBodyLength && c != '$' && c != '*' && c != '\r' &&
        c != '\n' && c != 'N') {
      buf_[len_++] = c;
      sum_ ^= static_cast<std::uint8_t>(c);
      ++counters_.bytes;
      return std::nullopt;
    }
    std::span<const char> one(&c, 1);
    if (poll(one, scratch_)) {
      return scratch_;
    }
    return std::nullopt;
  }

  /// Consumes bytes from the front of `in` until a message completes (returns true, `out` holds
  /// it, `in` starts after the last byte of it) or `in` is exhausted (returns false, `in` empty).
  /// This is the fast path; push() and feed() are built on it.
  bool poll(std::span<const char>& in, Message& out);

  /// Feeds all of `in`, calling `on_message(const Message&)` for each completed message.
  template <class F>
  void feed(std::span<const char> in, F&& on_message) {
    while (poll(in, scratch_)) {
      on_message(std::as_const(scratch_));
    }
  }

  /// True while a sentence has been started and not yet accepted or rejected.
  bool in_sentence() const { return state_ != State::kIdle && state_ != State::kSkip; }

  /// The bytes of the last accepted message from its '$' to its last byte (CR LF included for
  /// checked frames and status). Valid until the next push/poll/feed call.
  std::span<const char> last_sentence() const { return {buf_, last_len_}; }

  const DecoderCounters& counters() const { return counters_; }
  void reset_counters() { counters_ = DecoderCounters{}; }

  /// Drops any sentence in progress (not counted) and returns to the idle state.
  void reset();

 private:
  enum class State : std::uint8_t {
    kIdle,  // outside a sentence
    kSkip,  // after a rejection: skipping to the next '$' or LF
    kId,    // after '$': the sentence id up to the first ','
    kBody,  // collecting the body up to '*', ",N" ($GPADC) or CR/LF
    kStar,  // checked $GPADC: after ",N", expecting '*'
    kSum1,  // after '*': first checksum digit
    kSum2,  // second checksum digit
    kCr,    // expecting CR
    kLf,    // expecting LF
  };
  enum class Kind : std::uint8_t { kUnknown, kGpadc, kGpsts };

  // Bytes a body may hold in buf_ ('$' included).
  static constexpr std::size_t kBodyCapacity = 1 + kMaxBodyLength;

  // poll() in parts: one handler per state; each consumes one byte, true when it completed a
  // message into `out`.
  bool on_byte(char c, Message& out);
  void on_idle(char c);
  void on_skip(char c);
  void on_id(char c);
  /// kBody: copies the ordinary bytes from `p` on; returns the first byte not copied (a special
  /// byte, a byte that does not fit, or `end`).
  const char* copy_body_run(const char* p, const char* end);
  bool on_body_stop(char c, Message& out);  // the byte that ended a body run
  void on_star(char c);
  void on_checksum_digit(char c);
  bool on_line_end(char c, Message& out);

  void start_sentence();
  bool finish_body_gpadc(Message& out);  // at ",N": paper frame done (true) or wait for '*'
  bool finish_line(Message& out);        // at the final LF: parse the fields
  std::size_t scan_values();  // parses buf_[7, n_pos_) into values_; returns the value count
  void reject(std::uint64_t DecoderCounters::*which);

  State state_ = State::kIdle;
  Kind kind_ = Kind::kUnknown;
  std::uint8_t sum_ = 0;      // running XOR over the body
  std::uint8_t sum_rx_ = 0;   // received checksum
  std::size_t len_ = 0;       // bytes in buf_ ('$' included)
  std::size_t last_len_ = 0;  // length of the last accepted sentence in buf_
  std::size_t n_pos_ = 0;     // buf_ index of the 'N' of ",N" ($GPADC)
  std::size_t body_end_ = 0;  // buf_ index of the '*'
  std::array<std::uint16_t, ahrs::kChannelCount + 1> values_{};  // codes, counter
  std::uint64_t DecoderCounters::*value_error_ = nullptr;        // first bad value, if any
  char buf_[1 + kMaxBodyLength + 5]{};                           // '$' + body + "*hh\r\n"
  DecoderCounters counters_{};
  Message scratch_{};
};

}  // namespace ahrs
