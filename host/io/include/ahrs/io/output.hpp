// Outputs of the host program: CSV or JSON lines on a stream or file, UDP datagrams, a callback.
//
// Each output format is one struct below (CsvFormat, JsonlFormat, BinaryFormat) with its name,
// its header and how it writes a record; OutputFormat (--out, output.format) and UdpFormat
// (--udp, output.udp_format) list the formats each output takes. Everything else (the names the
// command line and the configuration file accept, the help, the docs) is derived from those two
// lists. To add a format: write its struct here (code in output.cpp) and add it to the list(s).
//
// CSV (header line first, then one row per AttitudeRecord; numbers locale independent):
//   t,t_host,counter,qw,qx,qy,qz,roll,pitch,yaw,bias_x,bias_y,bias_z,att_std,lost,flags,form
//   t, t_host: seconds since the epoch, 6 decimals; q: 9 decimals; angles deg, 6 decimals;
//   bias rad/s, 9 decimals; att_std deg; lost, flags (AttitudeFlag bits) integers;
//   form: paper | checked | can.
// JSON lines (one object per line, same fields):
//   {"t":..,"t_host":..,"counter":..,"q":[w,x,y,z],"rpy_deg":[r,p,y],"bias_radps":[x,y,z],
//    "att_std_deg":..,"lost":..,"flags":..,"form":"checked"}
// UDP (one datagram per record, to 127.0.0.1 unless another host is given):
//   binary (default): kUdpDatagramBytes bytes, little-endian, layout in UdpDatagram below;
//   jsonl: the JSON line above (with its "\n").
#pragma once

#include <netinet/in.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "ahrs/host/expected.hpp"
#include "ahrs/host/output_file.hpp"
#include "ahrs/io/attitude.hpp"

namespace ahrs::io {

/// The CSV header line (with "\n").
std::string_view csv_header();
/// Appends one CSV row (with "\n").
void append_csv(const AttitudeRecord& r, std::string& out);
/// Appends one JSON line (with "\n").
void append_jsonl(const AttitudeRecord& r, std::string& out);

/// Binary UDP datagram, version 1 (all little-endian, IEEE-754 doubles):
///   off size field
///     0    4 magic "AHR1"
///     4    4 flags u32 (AttitudeFlag)
///     8    8 counter u64
///    16    8 t_s f64
///    24   32 qw qx qy qz f64
///    56   24 roll pitch yaw deg f64
///    80   24 bias x y z rad/s f64
///   104    4 lost u32
///   108    4 sequence u32 (datagram number, from 0, wraps)
inline constexpr std::size_t kUdpDatagramBytes = 112;
/// Encodes `r` into `out` (kUdpDatagramBytes bytes).
void encode_udp_datagram(const AttitudeRecord& r, std::uint32_t sequence,
                         std::array<unsigned char, kUdpDatagramBytes>& out);

// ---- The formats. Each: kName; header(), written once before the first record of a stream;
// append(record, sequence, out), one record (a line, or a whole datagram). `sequence` counts the
// records of the output from 0.

struct CsvFormat {
  static constexpr std::string_view kName = "csv";
  static std::string_view header() { return csv_header(); }
  static void append(const AttitudeRecord& r, std::uint32_t /*sequence*/, std::string& out) {
    append_csv(r, out);
  }
  friend bool operator==(CsvFormat, CsvFormat) { return true; }
};

struct JsonlFormat {
  static constexpr std::string_view kName = "jsonl";
  static std::string_view header() { return {}; }
  static void append(const AttitudeRecord& r, std::uint32_t /*sequence*/, std::string& out) {
    append_jsonl(r, out);
  }
  friend bool operator==(JsonlFormat, JsonlFormat) { return true; }
};

struct BinaryFormat {
  static constexpr std::string_view kName = "binary";
  static std::string_view header() { return {}; }
  static void append(const AttitudeRecord& r, std::uint32_t sequence, std::string& out);
  friend bool operator==(BinaryFormat, BinaryFormat) { return true; }
};

/// Formats of the record stream (file or stdout); the first is the default.
using OutputFormat = std::variant<CsvFormat, JsonlFormat>;
/// Formats of the UDP datagrams; the first is the default.
using UdpFormat = std::variant<BinaryFormat, JsonlFormat>;

/// The names of a format list, in order ({"csv", "jsonl"} for OutputFormat).
template <typename Formats>
std::vector<std::string_view> format_names() {
  return []<std::size_t... I>(std::index_sequence<I...>) {
    return std::vector<std::string_view>{std::variant_alternative_t<I, Formats>::kName...};
  }
  (std::make_index_sequence<std::variant_size_v<Formats>>{});
}

/// The format of a list with this name, if there is one.
template <typename Formats>
std::optional<Formats> format_by_name(std::string_view name) {
  std::optional<Formats> out;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((std::variant_alternative_t<I, Formats>::kName == name
          ? (void)out.emplace(std::in_place_index<I>)
          : (void)0),
     ...);
  }
  (std::make_index_sequence<std::variant_size_v<Formats>>{});
  return out;
}

/// The name of the format a list holds.
template <typename Formats>
std::string_view format_name(const Formats& f) {
  return std::visit([](auto x) { return decltype(x)::kName; }, f);
}

/// CSV or JSON lines to a file or stdout ("-").
class RecordWriter {
 public:
  RecordWriter() = default;
  ~RecordWriter();
  RecordWriter(const RecordWriter&) = delete;
  RecordWriter& operator=(const RecordWriter&) = delete;

  /// `line_buffered`: flush after every record (live runs); false: flush at close (replay).
  /// `mode`: kLive writes the file in place (fsync'd at host::kLiveSyncInterval_s); kReplace
  /// writes beside it and close() renames it into place (host::OutputFile).
  /// Errors name the path: kUnavailable (cannot create), kDataLoss (the header not written).
  host::Expected<void> open(const std::string& path, OutputFormat format, bool line_buffered,
                            host::WriteMode mode = host::WriteMode::kLive);
  /// kDataLoss when the record could not be written (the message names the path).
  host::Expected<void> write(const AttitudeRecord& r);
  /// Flushes and closes (kReplace: renames into place); the error says what was lost.
  host::Expected<void> close();
  /// Closes without committing (kReplace: an existing file of that name stays as it was).
  void abandon() { file_.abandon(); }
  [[nodiscard]] bool is_open() const { return file_.is_open(); }

 private:
  host::OutputFile file_;
  bool line_buffered_ = true;
  OutputFormat format_{};
  std::uint32_t sequence_ = 0;
  std::string path_;
  std::string line_;
};

/// Where UDP datagrams go: an IPv4 or IPv6 socket address.
struct UdpTarget {
  sockaddr_storage addr{};
  socklen_t len = 0;
  [[nodiscard]] int family() const { return addr.ss_family; }
  [[nodiscard]] std::uint16_t port() const;  ///< host byte order
};

/// Parses "HOST:PORT", "[IPV6]:PORT", ":PORT" or "PORT" (host defaults to 127.0.0.1; numeric
/// IPv4, numeric IPv6 in brackets, or a name).
host::Expected<UdpTarget> parse_udp_target(std::string_view text);

/// Sends one datagram per record. Send errors (no listener: ECONNREFUSED) are counted, not fatal.
class UdpSender {
 public:
  UdpSender() = default;
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  /// Errors: a bad target (kInvalidArgument), no socket (kUnavailable).
  host::Expected<void> open(std::string_view target, UdpFormat format);
  void send(const AttitudeRecord& r);
  void close();
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] std::uint64_t sent() const { return sent_; }
  [[nodiscard]] std::uint64_t errors() const { return errors_; }

 private:
  int fd_ = -1;
  UdpFormat format_{};
  UdpTarget addr_{};
  std::uint32_t seq_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t errors_ = 0;
  std::string line_;
};

/// All outputs of a session. Concrete (no virtual call per record).
struct Outputs {
  RecordWriter* writer = nullptr;
  UdpSender* udp = nullptr;
  std::function<void(const AttitudeRecord&)> callback;  ///< the C++ API (may be empty)
  std::uint64_t write_errors = 0;  ///< records not written (the writer stops at the first error)
  std::string first_error;         ///< what the first failed write said
  std::uint64_t emitted = 0;       ///< records emitted
  double first_t_s = 0.0;          ///< board time of the first and the last record
  double last_t_s = 0.0;

  void emit(const AttitudeRecord& r) {
    if (emitted++ == 0) first_t_s = r.t_s;
    last_t_s = r.t_s;
    if (writer != nullptr) {
      if (write_errors > 0) {
        ++write_errors;
      } else if (auto s = writer->write(r); !s) {
        ++write_errors;
        first_error = s.message();
      }
    }
    if (udp != nullptr) udp->send(r);
    if (callback) callback(r);
  }
};

}  // namespace ahrs::io
