// The live page's server (live_server.hpp): cpp-httplib with a bounded connection pool, one
// request per connection, and one bounded queue per stream.
#include "ahrs/web/live_server.hpp"

#include <httplib.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <list>
#include <thread>

#include "page_assets.hpp"

namespace ahrs::web {
namespace {

// Set on the accepting thread while it refuses a connection that found the backlog full.
thread_local bool t_refuse = false;

// A fixed pool of threads with a bounded backlog. A connection beyond the backlog is handed to
// the accepting thread with t_refuse set, which answers 503 without reading (microseconds).
class BoundedPool final : public httplib::TaskQueue {
 public:
  BoundedPool(std::size_t threads, std::size_t backlog) : backlog_(backlog) {
    for (std::size_t i = 0; i < threads; ++i) threads_.emplace_back([this] { work(); });
  }
  ~BoundedPool() override { BoundedPool::shutdown(); }
  BoundedPool(const BoundedPool&) = delete;
  BoundedPool& operator=(const BoundedPool&) = delete;

  void enqueue(std::function<void()> fn) override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!stop_ && jobs_.size() < backlog_) {
        jobs_.push_back(std::move(fn));
        ready_.notify_one();
        return;
      }
    }
    t_refuse = true;
    fn();
    t_refuse = false;
  }

  void shutdown() override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (stop_ && threads_.empty()) return;
      stop_ = true;
    }
    ready_.notify_all();
    for (std::thread& t : threads_) t.join();
    threads_.clear();
  }

 private:
  void work() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
        if (jobs_.empty()) return;  // stopping, nothing left
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      job();
    }
  }

  std::size_t backlog_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::list<std::function<void()>> jobs_;
  std::vector<std::thread> threads_;
  bool stop_ = false;
};

// A connected socket as cpp-httplib's Stream, with the read/write timeouts of WebLimits.
class SocketStream final : public httplib::Stream {
 public:
  SocketStream(int fd, int timeout_ms) : fd_(fd), timeout_ms_(timeout_ms) {}
  bool is_readable() const override { return wait(POLLIN); }
  bool is_writable() const override { return wait(POLLOUT); }
  ssize_t read(char* ptr, size_t size) override {
    if (!wait(POLLIN)) return -1;
    return ::recv(fd_, ptr, size, 0);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (!wait(POLLOUT)) return -1;
    return ::send(fd_, ptr, size, MSG_NOSIGNAL | MSG_DONTWAIT);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip.clear();
    port = 0;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip.clear();
    port = 0;
  }
  socket_t socket() const override { return fd_; }

 private:
  bool wait(short events) const {
    pollfd p{fd_, events, 0};
    return ::poll(&p, 1, timeout_ms_) == 1 && (p.revents & (POLLERR | POLLNVAL)) == 0;
  }
  int fd_;
  int timeout_ms_;
};

// One request per connection, through our stream; refused at once when the pool is full.
class GuardedServer final : public httplib::Server {
 public:
  explicit GuardedServer(int timeout_ms, std::atomic<std::uint64_t>& refused)
      : timeout_ms_(timeout_ms), refused_(refused) {}

 private:
  bool process_and_close_socket(socket_t sock) override {
    bool ok = false;
    if (t_refuse) {
      refused_.fetch_add(1);
      static constexpr char kBusy[] =
          "HTTP/1.1 503 Service Unavailable\r\nConnection: close\r\nContent-Length: 0\r\n\r\n";
      (void)::send(sock, kBusy, sizeof kBusy - 1, MSG_NOSIGNAL | MSG_DONTWAIT);
    } else {
      SocketStream strm(sock, timeout_ms_);
      bool closed = false;
      ok = process_request(strm, /*close_connection=*/true, closed, nullptr);
    }
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return ok;
  }
  int timeout_ms_;
  std::atomic<std::uint64_t>& refused_;
};

bool allowed_host(const httplib::Request& req, const HttpAddress& a, std::uint16_t port) {
  if (!a.loopback()) return true;  // exposed on purpose: any name may reach it
  // Loopback only: refuse other Host names (a page elsewhere rebinding its name to 127.0.0.1).
  const std::string host = req.get_header_value("Host");
  const std::string p = ":" + std::to_string(port);
  for (const char* name : {"127.0.0.1", "localhost", "[::1]"}) {
    if (host == name || host == std::string(name) + p) return true;
  }
  return false;
}

}  // namespace

class LiveServer::Impl {
 public:
  explicit Impl(LiveConfig config)
      : cfg_(std::move(config)),
        server_(static_cast<int>(cfg_.limits.io_timeout.count()), refused_) {}

  host::Expected<void> start() {
    const WebLimits lim = cfg_.limits;
    server_.new_task_queue = [lim] { return new BoundedPool(lim.workers, lim.backlog); };
    server_.set_payload_max_length(0);
    server_.set_read_timeout(std::chrono::milliseconds(lim.io_timeout));
    server_.set_write_timeout(std::chrono::milliseconds(lim.io_timeout));
    routes();
    int port = cfg_.address.port;
    if (port == 0) {
      port = server_.bind_to_any_port(cfg_.address.host);
    } else if (!server_.bind_to_port(cfg_.address.host, port)) {
      port = -1;
    }
    if (port <= 0) {
      return host::Error{StatusCode::kUnavailable,
                         "--http: cannot listen on " + cfg_.address.host + ":" +
                             std::to_string(cfg_.address.port) +
                             " (address in use, or not an address of this machine)"};
    }
    port_ = static_cast<std::uint16_t>(port);
    listener_ = std::thread([this] {
      server_.listen_after_bind();
      listen_ended_ = true;
    });
    // stop() is a no-op until the accept loop runs: wait for it, so that a destructor right
    // after start() (an error opening the input) cannot leave the loop running.
    while (!server_.is_running() && !listen_ended_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return {};
  }

  ~Impl() {
    {
      const std::lock_guard<std::mutex> lock(clients_mutex_);
      stopping_ = true;
      for (auto& c : clients_) c->close();
    }
    server_.stop();
    if (listener_.joinable()) listener_.join();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void publish(const io::AttitudeRecord& r, const std::function<LiveContext()>& context) {
    lost_total_ += r.lost;
    ++records_in_window_;
    const auto now = std::chrono::steady_clock::now();
    const double window_s = std::chrono::duration<double>(now - window_start_).count();
    if (window_s >= 1.0) {
      rate_hz_ = static_cast<double>(records_in_window_) / window_s;
      records_in_window_ = 0;
      window_start_ = now;
    }
    // Events on a fixed grid of board time: the display rate on average whatever the sample
    // rate; a step back in time (a new log, a reset clock) restarts the grid.
    const double period_s = 1.0 / cfg_.limits.display_hz;
    if (published_ > 0 && r.t_s >= last_event_t_s_ && r.t_s < next_event_t_s_) return;
    const bool restart =
        published_ == 0 || r.t_s < last_event_t_s_ || r.t_s >= next_event_t_s_ + period_s;
    next_event_t_s_ = (restart ? r.t_s : next_event_t_s_) + period_s;
    last_event_t_s_ = r.t_s;
    ++published_;
    // The session's status line changes slowly: asked for at most 5 times a second.
    if (context && now - context_time_ >= std::chrono::milliseconds(200)) {
      context_ = context();
      context_time_ = now;
    }
    std::string e =
        event_json(r, context_, cfg_.calibration_source, rate_hz_, lost_total_, dropped());
    const std::lock_guard<std::mutex> lock(clients_mutex_);
    for (auto& c : clients_) c->push(e);
    last_event_ = std::move(e);
  }

  [[nodiscard]] WebCounters counters() const {
    WebCounters c;
    c.published = published_;
    c.dropped = dropped();
    const std::lock_guard<std::mutex> lock(clients_mutex_);
    c.streams = clients_.size();
    c.refused_connections = refused_.load();
    return c;
  }

  [[nodiscard]] std::uint16_t port() const { return port_; }

  [[nodiscard]] std::string url() const {
    std::string host = cfg_.address.host;
    if (host == "0.0.0.0" || host == "::") host = "127.0.0.1";  // every address: this machine's
    if (host.find(':') != std::string::npos) host = "[" + host + "]";
    return "http://" + host + ":" + std::to_string(port_) + "/";
  }

 private:
  [[nodiscard]] std::uint64_t dropped() const {
    const std::lock_guard<std::mutex> lock(clients_mutex_);
    std::uint64_t n = dropped_closed_;
    for (const auto& c : clients_) n += c->dropped();
    return n;
  }

  std::shared_ptr<ClientQueue> add_client() {
    const std::lock_guard<std::mutex> lock(clients_mutex_);
    if (stopping_ || clients_.size() >= cfg_.limits.max_streams) return nullptr;
    auto c = std::make_shared<ClientQueue>(cfg_.limits.queue_events);
    if (!last_event_.empty()) c->push(last_event_);
    clients_.push_back(c);
    return c;
  }

  void remove_client(const std::shared_ptr<ClientQueue>& c) {
    const std::lock_guard<std::mutex> lock(clients_mutex_);
    c->close();
    for (auto it = clients_.begin(); it != clients_.end(); ++it) {
      if (*it == c) {
        dropped_closed_ += c->dropped();
        clients_.erase(it);
        break;
      }
    }
  }

  void serve_static(const std::string& path, const std::string* body, const char* type) {
    server_.Get(path, [body, type](const httplib::Request&, httplib::Response& res) {
      res.set_content(*body, type);
    });
  }

  void stream(httplib::Response& res) {
    auto client = add_client();
    if (!client) {
      refused_.fetch_add(1);
      res.status = 503;
      res.set_content("too many streams\n", "text/plain");
      return;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_chunked_content_provider(
        "text/event-stream",
        [client](std::size_t, httplib::DataSink& sink) {
          auto e = client->pop(std::chrono::milliseconds(500));
          if (client->closed()) return false;
          const std::string msg = e ? "data: " + *e + "\n\n" : std::string(": idle\n\n");
          return sink.write(msg.data(), msg.size());
        },
        [this, client](bool) { remove_client(client); });
  }

  void routes() {
    page_html_ = std::string(kIndexHtml);
    page_js_ = std::string(kLiveJs);
    server_.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      using H = httplib::Server::HandlerResponse;
      if (req.method != "GET" && req.method != "HEAD") {
        res.status = 405;
        res.set_header("Allow", "GET, HEAD");
        return H::Handled;
      }
      if (!allowed_host(req, cfg_.address, port_)) {
        res.status = 403;
        res.set_content("unexpected Host header\n", "text/plain");
        return H::Handled;
      }
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_header("Content-Security-Policy",
                     "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:");
      return H::Unhandled;
    });
    serve_static("/", &page_html_, "text/html; charset=utf-8");
    serve_static("/live.js", &page_js_, "text/javascript");
    serve_static("/three.min.js", &cfg_.assets.three_js, "text/javascript");
    server_.Get("/events",
                [this](const httplib::Request&, httplib::Response& res) { stream(res); });
  }

  LiveConfig cfg_;
  std::atomic<std::uint64_t> refused_{0};
  GuardedServer server_;
  std::thread listener_;
  std::atomic<bool> listen_ended_{false};
  std::uint16_t port_ = 0;
  std::string page_html_, page_js_;

  mutable std::mutex clients_mutex_;
  std::vector<std::shared_ptr<ClientQueue>> clients_;
  std::uint64_t dropped_closed_ = 0;
  std::string last_event_;
  bool stopping_ = false;

  // The estimator thread's state.
  std::uint64_t published_ = 0;
  double last_event_t_s_ = 0.0;
  double next_event_t_s_ = 0.0;
  std::uint64_t lost_total_ = 0;
  std::uint64_t records_in_window_ = 0;
  std::chrono::steady_clock::time_point window_start_ = std::chrono::steady_clock::now();
  double rate_hz_ = 0.0;
  LiveContext context_;
  std::chrono::steady_clock::time_point context_time_{};
};

host::Expected<std::unique_ptr<LiveServer>> LiveServer::start(LiveConfig config) {
  auto impl = std::make_unique<Impl>(std::move(config));
  if (auto s = impl->start(); !s) return s.error();
  return std::unique_ptr<LiveServer>(new LiveServer(std::move(impl)));
}

LiveServer::LiveServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LiveServer::~LiveServer() = default;

void LiveServer::publish(const io::AttitudeRecord& r, const std::function<LiveContext()>& context) {
  impl_->publish(r, context);
}

std::uint16_t LiveServer::port() const { return impl_->port(); }

std::string LiveServer::url() const { return impl_->url(); }

WebCounters LiveServer::counters() const { return impl_->counters(); }

}  // namespace ahrs::web
