// The live attitude page: a small read-only HTTP server for `ahrs run --http` and
// `ahrs replay --realtime --http`.
//
// It serves exactly four things: the page (/), its script (/live.js), Debian's three.js
// (/three.min.js, read from the installed package at start-up) and the stream (/events,
// Server-Sent Events). Everything else is 404; any method but GET and HEAD is 405; nothing on the
// page can change the board or the program.
//
// The estimator thread calls publish() for every record. publish() decimates to the display rate
// (30 Hz of board time by default) and hands the event to each connected stream's queue, which
// is bounded: a stream that falls behind loses its oldest events, and the losses are counted
// (LiveServer::counters(), and the page's status line). No network call is made on the caller's
// thread.
//
// Limits (WebLimits): a fixed pool of connection threads with a bounded backlog (a connection
// beyond it gets 503 at once and is closed), a bounded number of streams, one request per
// connection, request line and headers limited by cpp-httplib (8 KiB a line: 400/414), no body
// accepted (413), and read/write timeouts so that a silent peer cannot hold a thread.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/host/expected.hpp"
#include "ahrs/io/attitude.hpp"

namespace ahrs::web {

/// Where the server listens: "[ADDR:]PORT"; ADDR defaults to 127.0.0.1.
struct HttpAddress {
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;  ///< 0: any free port (tests)
  /// True for 127.0.0.0/8, ::1 and "localhost": not reachable from another machine.
  [[nodiscard]] bool loopback() const;
};
/// Parses "[ADDR:]PORT" ("8080", "127.0.0.1:8080", "0.0.0.0:8080", "[::1]:8080"); PORT 0..65535.
host::Expected<HttpAddress> parse_http_address(std::string_view text);

/// The page's JavaScript from Debian (libjs-three), found at run time.
struct WebAssets {
  std::string three_js_path;  ///< the file that was found
  std::string three_js;       ///< its content (three.js r111's classic script: global THREE)
};
/// The installed three.js: the first of `dirs` holding three.min.js. The error names the paths
/// it tried and the package to install.
host::Expected<WebAssets> find_assets(const std::vector<std::string>& dirs = {
                                          "/usr/share/javascript/three"});

struct WebLimits {
  double display_hz = 30.0;                    ///< events per second of board time, at most
  std::size_t workers = 12;                    ///< connection threads (streams included)
  std::size_t backlog = 16;                    ///< accepted connections waiting for a thread
  std::size_t max_streams = 8;                 ///< open /events streams
  std::size_t queue_events = 16;               ///< per stream: events held for a slow client
  std::chrono::milliseconds io_timeout{2000};  ///< read/write timeout of a connection
};

/// A stream's bounded queue: push never waits for the reader; when full, the oldest event is
/// dropped and counted.
class ClientQueue {
 public:
  explicit ClientQueue(std::size_t capacity) : capacity_(capacity) {}
  void push(std::string event);
  /// The next event, waiting at most `wait`; nullopt when none came or the queue is closed.
  std::optional<std::string> pop(std::chrono::milliseconds wait);
  void close();
  [[nodiscard]] bool closed() const;
  [[nodiscard]] std::uint64_t dropped() const { return dropped_.load(); }
  [[nodiscard]] std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::string> events_;
  std::size_t capacity_;
  bool closed_ = false;
  std::atomic<std::uint64_t> dropped_{0};
};

/// What the server has done, for the status line and tests.
struct WebCounters {
  std::uint64_t published = 0;            ///< events made (after decimation)
  std::uint64_t dropped = 0;              ///< events a slow stream lost (all streams)
  std::uint64_t streams = 0;              ///< streams open now
  std::uint64_t refused_connections = 0;  ///< 503: backlog or stream limit reached
};

struct LiveConfig {
  HttpAddress address;
  WebAssets assets;
  std::string calibration_source;  ///< shown on the page
  WebLimits limits;
};

/// The part of an event that the session knows and a record does not.
struct LiveContext {
  std::string status_line;  ///< the session's status line (link, rejected by cause, lost, ...)
  std::string link;         ///< "up", "down", "log"
};

class LiveServer {
 public:
  /// Binds and starts serving (threads of its own). An address in use, a bad address: an error.
  static host::Expected<std::unique_ptr<LiveServer>> start(LiveConfig config);
  ~LiveServer();
  LiveServer(const LiveServer&) = delete;
  LiveServer& operator=(const LiveServer&) = delete;

  /// For every record, on the estimator's thread. `context` is called only for the records that
  /// become an event (at the display rate), and at most 5 times per second of wall time. Never
  /// waits for a client.
  void publish(const io::AttitudeRecord& r, const std::function<LiveContext()>& context);

  [[nodiscard]] std::uint16_t port() const;
  /// "http://127.0.0.1:8080/".
  [[nodiscard]] std::string url() const;
  [[nodiscard]] WebCounters counters() const;

  class Impl;

 private:
  explicit LiveServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The event for a record, as the stream sends it (one JSON object, no newline).
std::string event_json(const io::AttitudeRecord& r, const LiveContext& context,
                       std::string_view calibration_source, double rate_hz,
                       std::uint64_t lost_total, std::uint64_t web_dropped);

}  // namespace ahrs::web
