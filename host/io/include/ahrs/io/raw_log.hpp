// Raw logs: the bytes of a serial link exactly as received, with the host's receive time.
//
// FORMAT (text, one read per line, UTF-8/ASCII, "\n" line ends):
//
//   # ahrs-raw-log v1 source=serial:/dev/ttyUSB0 baud=115200
//   1699999999.123456
//   $GPADC,0x7C9B,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002A,N*4E\r\n
//   1699999999.133421
//   $GPADC,0x7C9C,0x9298,0x748C,0x778F,0x298A,0x791B,0x6E48,0x7F50,0x9101,0x002B,N*4F\r\n
//
//  - line 1: "# ahrs-raw-log v1" then free-form key=value notes about the source;
//    further lines starting with '#' are comments;
//  - each data line: the host receive time (CLOCK_REALTIME) in seconds since the Unix epoch with
//    exactly six decimals, one space, then the bytes of one read(2), escaped:
//      bytes 0x21..0x7E other than '\' as themselves; '\' as "\\"; CR as "\r"; LF as "\n";
//      TAB as "\t"; space and every other byte as "\xHH" (two upper-case hex digits).
//    So a line holds no literal space or control character after the separator, editors cannot
//    alter it, and `grep GPADC` works on it.
//  - a chunk longer than kMaxChunkBytes is split over several lines with the same time;
//  - "#link-down S.UUUUUU <text>" marks where the live link was lost (device gone), so that a
//    replay resets the frame decoder at the same point as the live run did.
//
// The reader accepts exactly this; a malformed line (bad time, bad escape, missing separator) is
// counted with its line number and skipped; a final line without "\n" (a log cut short) is parsed
// like any other.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/host/expected.hpp"
#include "ahrs/host/output_file.hpp"

namespace ahrs::io {

inline constexpr std::string_view kRawLogMagic = "# ahrs-raw-log v1";
inline constexpr std::string_view kLinkDownTag = "#link-down ";
/// Longest chunk written on one line (bytes before escaping).
inline constexpr std::size_t kMaxChunkBytes = 4096;

/// Appends the escaped form of `bytes` to `out`.
void escape_bytes(std::span<const char> bytes, std::string& out);

/// Decodes an escaped data field into `out` (cleared first). false on a bad escape or a literal
/// byte that the format does not allow.
bool unescape_bytes(std::string_view field, std::vector<char>& out);

/// Formats microseconds since the epoch as "S.UUUUUU".
void append_time_us(std::int64_t t_us, std::string& out);

/// Parses "S.UUUUUU" (1..6 decimals; fewer are padded) into microseconds. false when malformed.
bool parse_time_us(std::string_view s, std::int64_t& t_us);

/// One parsed data line.
struct RawLogLine {
  std::int64_t t_us = 0;
  std::vector<char> bytes;
};

/// Parses a data line (no "\n"). false when malformed.
bool parse_raw_log_line(std::string_view line, RawLogLine& out);

/// Writes a raw log (line-buffered enough for crash safety: every chunk ends in one fwrite;
/// flush() at will).
class RawLogWriter {
 public:
  RawLogWriter() = default;
  ~RawLogWriter();
  RawLogWriter(const RawLogWriter&) = delete;
  RawLogWriter& operator=(const RawLogWriter&) = delete;

  /// Creates (truncates) `path` and writes the header line with `source_note`. The log is a live
  /// file (host::OutputFile kLive): written in place, fsync'd at most every
  /// host::kLiveSyncInterval_s by flush() and at close(). Errors name the path: kUnavailable
  /// (cannot create), kDataLoss (write failed).
  host::Expected<void> open(const std::string& path, std::string_view source_note);
  /// Appends one received chunk.
  host::Expected<void> write(std::int64_t t_us, std::span<const char> bytes);
  /// Appends a "#link-down" line (newlines in `text` become spaces).
  host::Expected<void> write_link_down(std::int64_t t_us, std::string_view text);
  host::Expected<void> flush();
  /// Flushes, fsyncs and closes; the error says what was lost.
  host::Expected<void> close();
  [[nodiscard]] bool is_open() const { return file_.is_open(); }
  [[nodiscard]] std::uint64_t bytes_logged() const { return bytes_; }

 private:
  host::OutputFile file_;
  std::string line_;
  std::uint64_t bytes_ = 0;
};

}  // namespace ahrs::io
