// The live page's server over real loopback TCP: what it serves and refuses, the stream at the
// display rate, bounded queues for slow clients, the stream limit and a connection flood.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "ahrs/web/live_server.hpp"

namespace ahrs::web {
namespace {

using namespace std::chrono_literals;

// A TCP connection to 127.0.0.1:port (blocking unless told otherwise).
class Conn {
 public:
  explicit Conn(std::uint16_t port, bool nonblocking = false, int rcvbuf = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | (nonblocking ? SOCK_NONBLOCK : 0), 0);
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    (void)::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  ~Conn() {
    if (fd_ >= 0) ::close(fd_);
  }
  Conn(const Conn&) = delete;
  Conn& operator=(const Conn&) = delete;
  Conn(Conn&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }

  void send(const std::string& s) const { (void)::send(fd_, s.data(), s.size(), MSG_NOSIGNAL); }
  // What arrives until `until` is seen, the peer closes, or `timeout` passes.
  std::string read(std::chrono::milliseconds timeout, const std::string& until = "") const {
    std::string got;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) != 1) continue;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) break;
      got.append(buf, static_cast<std::size_t>(n));
      if (!until.empty() && got.find(until) != std::string::npos) break;
    }
    return got;
  }

 private:
  int fd_ = -1;
};

std::string request(std::uint16_t port, const std::string& text) {
  Conn c(port);
  c.send(text);
  return c.read(3s);
}

std::string get(std::uint16_t port, const std::string& path, const std::string& host = "") {
  const std::string h = host.empty() ? "127.0.0.1:" + std::to_string(port) : host;
  return request(port, "GET " + path + " HTTP/1.1\r\nHost: " + h + "\r\n\r\n");
}

int status_of(const std::string& response) {
  if (response.rfind("HTTP/1.1 ", 0) != 0) return -1;
  return std::stoi(response.substr(9, 3));
}

LiveConfig test_config(WebLimits limits = {}) {
  LiveConfig c;
  c.address.port = 0;  // any free port
  c.assets = {"test", "/* three.js stand-in */ var THREE = {};"};
  c.calibration_source = "board \"A\"";
  limits.io_timeout = 300ms;
  c.limits = limits;
  return c;
}

std::unique_ptr<LiveServer> start(WebLimits limits = {}) {
  auto s = LiveServer::start(test_config(limits));
  EXPECT_TRUE(s.ok()) << s.message();
  return std::move(*s);
}

io::AttitudeRecord record(double t_s, double roll_deg = 1.5) {
  io::AttitudeRecord r;
  r.t_s = t_s;
  r.euler_deg = {roll_deg, -2.25, 33.0};
  r.flags = io::kFlagInitialised | io::kFlagAtRest;
  return r;
}

TEST(HttpAddress, PortAloneIsLoopbackAndOthersAreExplicit) {
  auto a = parse_http_address("8080");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 8080);
  EXPECT_TRUE(a->loopback());
  auto any = parse_http_address("0.0.0.0:80");
  ASSERT_TRUE(any.ok());
  EXPECT_FALSE(any->loopback());
  auto v6 = parse_http_address("[::1]:9000");
  ASSERT_TRUE(v6.ok());
  EXPECT_EQ(v6->host, "::1");
  EXPECT_TRUE(v6->loopback());
  for (const char* bad : {"", "http", "70000", ":80", "1.2.3.4:", "[::1]80", "80x"}) {
    EXPECT_FALSE(parse_http_address(bad).ok()) << bad;
  }
}

TEST(WebAssets, MissingThreeJsNamesThePackage) {
  auto a = find_assets({"/nonexistent-dir"});
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.message().find("/nonexistent-dir/three.min.js"), std::string::npos);
  EXPECT_NE(a.message().find("libjs-three"), std::string::npos);
}

TEST(ClientQueue, FullQueueDropsTheOldestAndCountsIt) {
  ClientQueue q(3);
  for (int i = 0; i < 5; ++i) q.push(std::to_string(i));
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.pop(0ms).value_or(""), "2");
  q.close();
  EXPECT_FALSE(q.pop(0ms).has_value());
}

TEST(EventJson, CarriesTheAttitudeAndEscapesText) {
  const std::string e =
      event_json(record(12.5), {"rejected 3 (checksum 3)\n", "up"}, "a \"b\"\\c", 99.5, 4, 7);
  EXPECT_NE(e.find("\"roll_deg\":1.5000"), std::string::npos) << e;
  EXPECT_NE(e.find("\"pitch_deg\":-2.2500"), std::string::npos) << e;
  EXPECT_NE(e.find("\"flags\":3"), std::string::npos) << e;
  EXPECT_NE(e.find("\"cal\":\"a \\\"b\\\"\\\\c\""), std::string::npos) << e;
  EXPECT_NE(e.find("checksum 3)\\u000a\""), std::string::npos) << e;
  EXPECT_NE(e.find("\"web_dropped\":7"), std::string::npos) << e;
}

TEST(LiveServer, ServesThePageItsScriptAndThreeJs) {
  auto s = start();
  const std::string page = get(s->port(), "/");
  EXPECT_EQ(status_of(page), 200) << page;
  EXPECT_NE(page.find("<canvas id=\"model\""), std::string::npos);
  EXPECT_NE(page.find("Content-Security-Policy"), std::string::npos);
  EXPECT_EQ(status_of(get(s->port(), "/live.js")), 200);
  const std::string three = get(s->port(), "/three.min.js");
  EXPECT_EQ(status_of(three), 200);
  EXPECT_NE(three.find("three.js stand-in"), std::string::npos);
}

TEST(LiveServer, AnythingElseIsRefused) {
  auto s = start();
  const std::uint16_t p = s->port();
  for (const char* path : {"/index.html", "/../etc/passwd", "/three.min.js/..", "/events/x",
                           "/usr/share/javascript/three/three.min.js"}) {
    EXPECT_EQ(status_of(get(p, path)), 404) << path;
  }
  const std::string host = "Host: 127.0.0.1:" + std::to_string(p) + "\r\n";
  EXPECT_EQ(status_of(request(p, "POST / HTTP/1.1\r\n" + host + "Content-Length: 2\r\n\r\nhi")),
            405);
  EXPECT_EQ(status_of(request(p, "DELETE /events HTTP/1.1\r\n" + host + "\r\n")), 405);
  // Loopback only: another Host name is a page elsewhere (DNS rebinding), not a user here.
  EXPECT_EQ(status_of(get(p, "/", "attacker.example:" + std::to_string(p))), 403);
  EXPECT_EQ(status_of(get(p, "/", "localhost:" + std::to_string(p))), 200);
}

TEST(LiveServer, MalformedAndOversizedRequestsGet4xx) {
  auto s = start();
  const std::uint16_t p = s->port();
  const std::string host = "Host: 127.0.0.1:" + std::to_string(p) + "\r\n";
  const int garbage = status_of(request(p, "\x01\x02 garbage\r\n\r\n"));
  EXPECT_GE(garbage, 400);
  EXPECT_LT(garbage, 500);
  const int big_header = status_of(
      request(p, "GET / HTTP/1.1\r\n" + host + "X-Big: " + std::string(20000, 'a') + "\r\n\r\n"));
  EXPECT_GE(big_header, 400);
  EXPECT_LT(big_header, 500);
  const int long_uri = status_of(get(p, "/" + std::string(10000, 'a')));
  EXPECT_GE(long_uri, 400);
  EXPECT_LT(long_uri, 500);
  // The server is still there.
  EXPECT_EQ(status_of(get(p, "/")), 200);
}

// Reads one stream's events until `n` have come (or 3 s passed).
std::string stream_events(const Conn& c, int n) {
  std::string got;
  for (int i = 0; i < 300 && static_cast<int>(got.size()) >= 0; ++i) {
    got += c.read(10ms);
    std::size_t count = 0;
    for (std::size_t at = got.find("data: "); at != std::string::npos;
         at = got.find("data: ", at + 1)) {
      ++count;
    }
    if (static_cast<int>(count) >= n) break;
  }
  return got;
}

Conn open_stream(std::uint16_t port, int rcvbuf = 0) {
  Conn c(port, false, rcvbuf);
  c.send("GET /events HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n\r\n");
  return c;
}

void wait_streams(const LiveServer& s, std::uint64_t n) {
  for (int i = 0; i < 300 && s.counters().streams < n; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(s.counters().streams, n);
}

TEST(LiveServer, StreamsAtTheDisplayRateNotTheSampleRate) {
  auto s = start();
  Conn c = open_stream(s->port());
  wait_streams(*s, 1);
  for (int i = 0; i < 600; ++i) s->publish(record(100.0 + i * 0.005), nullptr);  // 200 Hz, 3 s
  EXPECT_EQ(s->counters().published, 90u);  // 30 Hz of board time
  // The newest event always arrives (a queue drops its oldest): the last grid point, 1/30 s
  // steps from 100 s, before 103 s.
  std::string got;
  for (int i = 0; i < 100 && got.find("102.970000") == std::string::npos; ++i) got += c.read(20ms);
  EXPECT_NE(got.find("text/event-stream"), std::string::npos) << got;
  EXPECT_NE(got.find("data: {\"t_s\":102.970000,\"roll_deg\":1.5000"), std::string::npos) << got;
}

TEST(LiveServer, AStalledClientDropsItsUpdatesAndOthersStillGetThem) {
  WebLimits lim;
  lim.queue_events = 4;
  auto s = start(lim);
  Conn stalled = open_stream(s->port(), 4096);  // never reads
  Conn reader = open_stream(s->port());
  wait_streams(*s, 2);
  double t = 0;
  for (int i = 0; i < 3000; ++i, t += 0.04) {
    s->publish(record(t, i), nullptr);
    if (i % 100 == 0) (void)reader.read(1ms);
  }
  EXPECT_EQ(s->counters().published, 3000u);
  EXPECT_GT(s->counters().dropped, 0u);
  s->publish(record(t, 777.0), nullptr);
  std::string got;
  for (int i = 0; i < 200 && got.find("777.0000") == std::string::npos; ++i)
    got += reader.read(10ms);
  EXPECT_NE(got.find("\"roll_deg\":777.0000"), std::string::npos);
}

TEST(LiveServer, ManyStreamsAtOnceAndTheOneTooManyIsRefused) {
  WebLimits lim;
  lim.max_streams = 6;
  auto s = start(lim);
  std::vector<Conn> streams;
  for (int i = 0; i < 6; ++i) streams.push_back(open_stream(s->port()));
  wait_streams(*s, 6);
  Conn extra = open_stream(s->port());
  EXPECT_EQ(status_of(extra.read(2s, "\r\n")), 503);
  s->publish(record(5.0, 42.0), nullptr);
  for (const Conn& c : streams) {
    EXPECT_NE(stream_events(c, 1).find("\"roll_deg\":42.0000"), std::string::npos);
  }
  EXPECT_GE(s->counters().refused_connections, 1u);
}

TEST(LiveServer, AConnectionFloodIsCappedAndTheServerRecovers) {
  WebLimits lim;
  lim.workers = 4;
  lim.backlog = 4;
  auto cfg = test_config(lim);
  cfg.limits.io_timeout = 2s;  // the flood's silent connections hold their threads
  auto started = LiveServer::start(cfg);
  ASSERT_TRUE(started.ok());
  auto& s = *started;
  // 40 connections that send nothing, one after the other (a burst beyond the kernel's listen
  // queue waits in the kernel for its SYN retries, which caps it there).
  std::vector<Conn> flood;
  for (int i = 0; i < 40; ++i) flood.emplace_back(s->port());
  int busy = 0;
  for (const Conn& c : flood) busy += status_of(c.read(50ms, "\r\n")) == 503 ? 1 : 0;
  // 4 being read and 4 waiting at most; of the other 32, those the kernel has let through by
  // now (most: a few may still wait for a SYN retry) were answered 503 at once and closed.
  EXPECT_GE(busy, 20);
  EXPECT_LE(busy, 32);
  EXPECT_EQ(s->counters().refused_connections, static_cast<std::uint64_t>(busy));
  flood.clear();
  std::this_thread::sleep_for(2500ms);  // the held ones time out (io_timeout)
  EXPECT_EQ(status_of(get(s->port(), "/")), 200);
}

}  // namespace
}  // namespace ahrs::web
