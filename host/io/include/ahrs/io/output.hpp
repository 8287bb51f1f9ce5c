// Outputs of the host program: CSV or JSON lines on a stream or file, UDP datagrams, a callback.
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
#include <string>
#include <string_view>

#include "ahrs/io/attitude.hpp"
#include "ahrs/status.hpp"

namespace ahrs::io {

enum class OutputFormat : std::uint8_t { kCsv, kJsonl };
enum class UdpFormat : std::uint8_t { kBinary, kJsonl };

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

/// CSV or JSON lines to a file or stdout ("-").
class RecordWriter {
 public:
  RecordWriter() = default;
  ~RecordWriter();
  RecordWriter(const RecordWriter&) = delete;
  RecordWriter& operator=(const RecordWriter&) = delete;

  /// `line_buffered`: flush after every record (live runs); false: flush at close (replay).
  Status open(const std::string& path, OutputFormat format, bool line_buffered);
  Status write(const AttitudeRecord& r);
  void close();
  [[nodiscard]] bool is_open() const { return f_ != nullptr; }
  [[nodiscard]] const std::string& error_text() const { return error_; }

 private:
  std::FILE* f_ = nullptr;
  bool owned_ = false;
  bool line_buffered_ = true;
  OutputFormat format_ = OutputFormat::kCsv;
  std::string path_;
  std::string line_;
  std::string error_;
};

/// Parses "HOST:PORT", ":PORT" or "PORT" (host defaults to 127.0.0.1; numeric IPv4 or a name).
/// Returns false with a message in `error`.
bool parse_udp_target(std::string_view text, sockaddr_in& out, std::string& error);

/// Sends one datagram per record. Send errors (no listener: ECONNREFUSED) are counted, not fatal.
class UdpSender {
 public:
  UdpSender() = default;
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  Status open(std::string_view target, UdpFormat format);
  void send(const AttitudeRecord& r);
  void close();
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] std::uint64_t sent() const { return sent_; }
  [[nodiscard]] std::uint64_t errors() const { return errors_; }
  [[nodiscard]] const std::string& error_text() const { return error_; }

 private:
  int fd_ = -1;
  UdpFormat format_ = UdpFormat::kBinary;
  sockaddr_in addr_{};
  std::uint32_t seq_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t errors_ = 0;
  std::string line_;
  std::string error_;
};

/// All outputs of a session. Concrete (no virtual call per record).
struct Outputs {
  RecordWriter* writer = nullptr;
  UdpSender* udp = nullptr;
  std::function<void(const AttitudeRecord&)> callback;  ///< the C++ API (may be empty)
  std::uint64_t write_errors = 0;
  std::string last_error;

  void emit(const AttitudeRecord& r) {
    if (writer != nullptr && !writer->write(r).ok()) {
      ++write_errors;
      last_error = writer->error_text();
    }
    if (udp != nullptr) udp->send(r);
    if (callback) callback(r);
  }
};

}  // namespace ahrs::io
