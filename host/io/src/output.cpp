// CSV / JSON lines / UDP outputs (see output.hpp).
#include "ahrs/io/output.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>

namespace ahrs::io {
namespace {

void put_fixed(double v, int decimals, std::string& out) {
  if (!std::isfinite(v)) {
    out += "nan";
    return;
  }
  if (v == 0.0) v = 0.0;  // no "-0.000"
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  // "-0.000000" for tiny negatives: print as positive zero for stable diffs.
  std::string_view s(buf, static_cast<std::size_t>(r.ptr - buf));
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string_view::npos) s.remove_prefix(1);
  out.append(s);
}

void put_uint(std::uint64_t v, std::string& out) {
  char buf[24];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void put_le(unsigned char* p, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}
void put_f64(unsigned char* p, double v) {
  std::uint64_t u = 0;
  std::memcpy(&u, &v, sizeof u);
  put_le(p, u, 8);
}

}  // namespace

std::string_view csv_header() {
  return "t,t_host,counter,qw,qx,qy,qz,roll,pitch,yaw,bias_x,bias_y,bias_z,att_std,lost,flags,"
         "form\n";
}

void append_csv(const AttitudeRecord& r, std::string& out) {
  put_fixed(r.t_s, 6, out);
  out.push_back(',');
  put_fixed(r.t_host_s, 6, out);
  out.push_back(',');
  put_uint(r.counter, out);
  for (double v : r.q) {
    out.push_back(',');
    put_fixed(v, 9, out);
  }
  for (double v : r.euler_deg) {
    out.push_back(',');
    put_fixed(v, 6, out);
  }
  for (double v : r.gyro_bias_radps) {
    out.push_back(',');
    put_fixed(v, 9, out);
  }
  out.push_back(',');
  put_fixed(r.attitude_std_deg, 6, out);
  out.push_back(',');
  put_uint(r.lost, out);
  out.push_back(',');
  put_uint(r.flags, out);
  out.push_back(',');
  out.append(to_string(r.form));
  out.push_back('\n');
}

void append_jsonl(const AttitudeRecord& r, std::string& out) {
  out += "{\"t\":";
  put_fixed(r.t_s, 6, out);
  out += ",\"t_host\":";
  put_fixed(r.t_host_s, 6, out);
  out += ",\"counter\":";
  put_uint(r.counter, out);
  out += ",\"q\":[";
  for (std::size_t i = 0; i < 4; ++i) {
    if (i) out.push_back(',');
    put_fixed(r.q[i], 9, out);
  }
  out += "],\"rpy_deg\":[";
  for (std::size_t i = 0; i < 3; ++i) {
    if (i) out.push_back(',');
    put_fixed(r.euler_deg[i], 6, out);
  }
  out += "],\"bias_radps\":[";
  for (std::size_t i = 0; i < 3; ++i) {
    if (i) out.push_back(',');
    put_fixed(r.gyro_bias_radps[i], 9, out);
  }
  out += "],\"att_std_deg\":";
  put_fixed(r.attitude_std_deg, 6, out);
  out += ",\"lost\":";
  put_uint(r.lost, out);
  out += ",\"flags\":";
  put_uint(r.flags, out);
  out += ",\"form\":\"";
  out.append(to_string(r.form));
  out += "\"}\n";
}

void encode_udp_datagram(const AttitudeRecord& r, std::uint32_t sequence,
                         std::array<unsigned char, kUdpDatagramBytes>& out) {
  unsigned char* p = out.data();
  p[0] = 'A';
  p[1] = 'H';
  p[2] = 'R';
  p[3] = '1';
  put_le(p + 4, r.flags, 4);
  put_le(p + 8, r.counter, 8);
  put_f64(p + 16, r.t_s);
  for (std::size_t i = 0; i < 4; ++i) put_f64(p + 24 + 8 * i, r.q[i]);
  for (std::size_t i = 0; i < 3; ++i) put_f64(p + 56 + 8 * i, r.euler_deg[i]);
  for (std::size_t i = 0; i < 3; ++i) put_f64(p + 80 + 8 * i, r.gyro_bias_radps[i]);
  put_le(p + 104, r.lost, 4);
  put_le(p + 108, sequence, 4);
}

void BinaryFormat::append(const AttitudeRecord& r, std::uint32_t sequence, std::string& out) {
  std::array<unsigned char, kUdpDatagramBytes> d{};
  encode_udp_datagram(r, sequence, d);
  out.append(reinterpret_cast<const char*>(d.data()), d.size());
}

// ---------------------------------------------------------------------------------------------

RecordWriter::~RecordWriter() = default;  // abandons: only close() commits

host::Expected<void> RecordWriter::open(const std::string& path, OutputFormat format,
                                        bool line_buffered, host::WriteMode mode) {
  abandon();
  format_ = format;
  line_buffered_ = line_buffered;
  sequence_ = 0;
  if (auto s = file_.open(path, mode); !s) return s;
  const std::string_view h = std::visit([](auto f) { return f.header(); }, format_);
  if (h.empty()) return {};
  if (auto s = file_.write(h); !s) return s;
  return line_buffered_ ? file_.flush() : host::Expected<void>{};
}

host::Expected<void> RecordWriter::write(const AttitudeRecord& r) {
  line_.clear();
  std::visit([&](auto f) { f.append(r, sequence_, line_); }, format_);
  ++sequence_;
  if (auto s = file_.write(line_); !s) return s;
  return line_buffered_ ? file_.flush() : host::Expected<void>{};
}

host::Expected<void> RecordWriter::close() { return file_.commit(); }

// ---------------------------------------------------------------------------------------------

std::uint16_t UdpTarget::port() const {
  if (family() == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6*>(&addr)->sin6_port);
  return ntohs(reinterpret_cast<const sockaddr_in*>(&addr)->sin_port);
}

host::Expected<UdpTarget> parse_udp_target(std::string_view text) {
  std::string host = "127.0.0.1";
  std::string_view port_text = text;
  const auto bad = [&] {
    return host::Error{"bad UDP target '" + std::string(text) +
                       "' (expected HOST:PORT, [IPV6]:PORT or PORT; PORT 1..65535)"};
  };
  if (!text.empty() && text.front() == '[') {  // [::1]:5005
    const std::size_t close = text.find("]:");
    if (close == std::string_view::npos || close < 2) return bad();
    host.assign(text.substr(1, close - 1));
    port_text = text.substr(close + 2);
  } else if (const std::size_t colon = text.rfind(':'); colon != std::string_view::npos) {
    if (colon > 0) host.assign(text.substr(0, colon));
    port_text = text.substr(colon + 1);
  }
  unsigned port = 0;
  auto r = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_text.empty() || r.ec != std::errc{} || r.ptr != port_text.data() + port_text.size() ||
      port == 0 || port > 65535) {
    return bad();
  }
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res);
  if (rc != 0 || res == nullptr) {
    return host::Error{StatusCode::kNotFound,
                       "cannot resolve UDP host '" + host + "': " + ::gai_strerror(rc)};
  }
  UdpTarget out;
  std::memcpy(&out.addr, res->ai_addr, res->ai_addrlen);
  out.len = static_cast<socklen_t>(res->ai_addrlen);
  ::freeaddrinfo(res);
  return out;
}

UdpSender::~UdpSender() { close(); }

host::Expected<void> UdpSender::open(std::string_view target, UdpFormat format) {
  close();
  format_ = format;
  auto addr = parse_udp_target(target);
  if (!addr) return addr.error();
  addr_ = *addr;
  fd_ = ::socket(addr_.family(), SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    return host::Error{StatusCode::kUnavailable,
                       std::string("cannot create a UDP socket: ") + std::strerror(errno)};
  }
  return {};
}

void UdpSender::send(const AttitudeRecord& r) {
  if (fd_ < 0) return;
  line_.clear();
  std::visit([&](auto f) { f.append(r, seq_, line_); }, format_);
  const ssize_t n = ::sendto(fd_, line_.data(), line_.size(), 0,
                             reinterpret_cast<const sockaddr*>(&addr_.addr), addr_.len);
  ++seq_;
  if (n == static_cast<ssize_t>(line_.size())) {
    ++sent_;
  } else {
    ++errors_;  // no listener (ECONNREFUSED), a full buffer: counted, never fatal
  }
}

void UdpSender::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

}  // namespace ahrs::io
