// Output formats: CSV, JSON lines, the binary UDP datagram, and a real UDP round trip.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <string>

#include "ahrs/io/output.hpp"

namespace ahrs::io {
namespace {

AttitudeRecord sample_record() {
  AttitudeRecord r;
  r.t_s = 1699999999.5;
  r.t_host_s = 1699999999.501234;
  r.counter = 70000;
  r.q = {0.5, -0.5, 0.5, -0.5};
  r.euler_deg = {1.25, -2.5, 179.999999};
  r.gyro_bias_radps = {1e-4, -2e-4, 0.0};
  r.attitude_std_deg = 0.75;
  r.lost = 3;
  r.flags = kFlagInitialised | kFlagGap | kFlagMagUsed;
  r.form = InputForm::kChecked;
  return r;
}

TEST(Output, CsvRowMatchesTheDocumentedColumns) {
  std::string row;
  append_csv(sample_record(), row);
  EXPECT_EQ(csv_header(),
            "t,t_host,counter,qw,qx,qy,qz,roll,pitch,yaw,bias_x,bias_y,bias_z,att_std,lost,flags,"
            "form\n");
  EXPECT_EQ(row,
            "1699999999.500000,1699999999.501234,70000,0.500000000,-0.500000000,0.500000000,"
            "-0.500000000,1.250000,-2.500000,179.999999,0.000100000,-0.000200000,0.000000000,"
            "0.750000,3,193,checked\n");
}

TEST(Output, JsonLineAndNonFiniteValues) {
  AttitudeRecord r = sample_record();
  r.euler_deg[2] = std::nan("");
  r.gyro_bias_radps[2] = -1e-12;  // prints as 0, never "-0.000000000"
  std::string line;
  append_jsonl(r, line);
  EXPECT_EQ(line,
            "{\"t\":1699999999.500000,\"t_host\":1699999999.501234,\"counter\":70000,"
            "\"q\":[0.500000000,-0.500000000,0.500000000,-0.500000000],"
            "\"rpy_deg\":[1.250000,-2.500000,nan],"
            "\"bias_radps\":[0.000100000,-0.000200000,0.000000000],\"att_std_deg\":0.750000,"
            "\"lost\":3,\"flags\":193,\"form\":\"checked\"}\n");
}

TEST(Output, UdpDatagramLayout) {
  std::array<unsigned char, kUdpDatagramBytes> d{};
  encode_udp_datagram(sample_record(), 7, d);
  EXPECT_EQ(std::memcmp(d.data(), "AHR1", 4), 0);
  std::uint32_t flags = 0;
  std::memcpy(&flags, d.data() + 4, 4);  // this test machine is little-endian
  EXPECT_EQ(flags, 193u);
  std::uint64_t counter = 0;
  std::memcpy(&counter, d.data() + 8, 8);
  EXPECT_EQ(counter, 70000u);
  double q0 = 0, yaw = 0;
  std::memcpy(&q0, d.data() + 24, 8);
  std::memcpy(&yaw, d.data() + 56 + 16, 8);
  EXPECT_EQ(q0, 0.5);
  EXPECT_EQ(yaw, 179.999999);
  std::uint32_t lost = 0, seq = 0;
  std::memcpy(&lost, d.data() + 104, 4);
  std::memcpy(&seq, d.data() + 108, 4);
  EXPECT_EQ(lost, 3u);
  EXPECT_EQ(seq, 7u);
}

std::uint32_t ipv4_of(const UdpTarget& t) {
  EXPECT_EQ(t.family(), AF_INET);
  return ntohl(reinterpret_cast<const sockaddr_in*>(&t.addr)->sin_addr.s_addr);
}

TEST(Output, UdpTargetParsing) {
  auto a = parse_udp_target("5005");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->port(), 5005);
  EXPECT_EQ(ipv4_of(*a), INADDR_LOOPBACK);
  a = parse_udp_target(":6000");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->port(), 6000);
  a = parse_udp_target("127.0.0.2:7000");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(ipv4_of(*a), 0x7F000002u);
  // Bracketed IPv6 (issue 12: "[::1]:5005" could not be resolved).
  a = parse_udp_target("[::1]:5005");
  ASSERT_TRUE(a.ok()) << a.error();
  EXPECT_EQ(a->family(), AF_INET6);
  EXPECT_EQ(a->port(), 5005);
  EXPECT_TRUE(IN6_IS_ADDR_LOOPBACK(&reinterpret_cast<const sockaddr_in6*>(&a->addr)->sin6_addr));
  EXPECT_FALSE(parse_udp_target("[::1]").ok());
  EXPECT_FALSE(parse_udp_target("[]:5005").ok());
  EXPECT_FALSE(parse_udp_target("127.0.0.1:0").ok());
  EXPECT_FALSE(parse_udp_target("127.0.0.1:99999").ok());
  EXPECT_FALSE(parse_udp_target("host:").ok());
  const auto e = parse_udp_target("x:12ab");
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.message().find("x:12ab"), std::string::npos);
}

TEST(Output, UdpSenderDeliversOneDatagramPerRecordToLoopback) {
  const int rx = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(rx, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ASSERT_EQ(::bind(rx, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::string target = std::to_string(ntohs(addr.sin_port));

  for (UdpFormat fmt : {UdpFormat{BinaryFormat{}}, UdpFormat{JsonlFormat{}}}) {
    UdpSender tx;
    const auto opened = tx.open(target, fmt);
    ASSERT_TRUE(opened.ok()) << opened.error();
    tx.send(sample_record());
    tx.send(sample_record());
    EXPECT_EQ(tx.sent(), 2u);
    for (int i = 0; i < 2; ++i) {
      pollfd p{rx, POLLIN, 0};
      ASSERT_EQ(::poll(&p, 1, 2000), 1);
      char buf[2048];
      const ssize_t n = ::recv(rx, buf, sizeof buf, 0);
      if (std::holds_alternative<BinaryFormat>(fmt)) {
        ASSERT_EQ(n, static_cast<ssize_t>(kUdpDatagramBytes));
        std::uint32_t seq = 0;
        std::memcpy(&seq, buf + 108, 4);
        EXPECT_EQ(seq, static_cast<std::uint32_t>(i));
      } else {
        std::string expect;
        append_jsonl(sample_record(), expect);
        EXPECT_EQ(std::string(buf, static_cast<std::size_t>(n)), expect);
      }
    }
  }
  ::close(rx);
}

TEST(Output, UdpSenderDeliversToIpv6Loopback) {
  const int rx = ::socket(AF_INET6, SOCK_DGRAM, 0);
  ASSERT_GE(rx, 0);
  sockaddr_in6 addr{};
  addr.sin6_family = AF_INET6;
  addr.sin6_addr = in6addr_loopback;
  ASSERT_EQ(::bind(rx, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0) << "no ::1";
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  UdpSender tx;
  const auto opened =
      tx.open("[::1]:" + std::to_string(ntohs(addr.sin6_port)), UdpFormat{BinaryFormat{}});
  ASSERT_TRUE(opened.ok()) << opened.error();
  tx.send(sample_record());
  EXPECT_EQ(tx.sent(), 1u);
  pollfd p{rx, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 2000), 1);
  char buf[2048];
  EXPECT_EQ(::recv(rx, buf, sizeof buf, 0), static_cast<ssize_t>(kUdpDatagramBytes));
  ::close(rx);
}

}  // namespace
}  // namespace ahrs::io
