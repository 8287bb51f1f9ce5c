// Does a stalled browser slow the estimator? Replay throughput (samples per second, reported as
// items_per_second, over wall time) of the committed 25 s log through the whole pipeline, with:
//   BM_NoPage            no --http
//   BM_PageNoClient      the live page's server fed every record, nobody connected
//   BM_PageStalledClient the same with one /events client that connected and never reads
//                        (a 4 KiB receive buffer: its queue fills, its events are dropped)
//
//   build/host-release/tests/bench/web/bench_live_page --benchmark_repetitions=5
// The replay runs as fast as it can, so the page gets events at 30 Hz of board time, far more
// per second of wall time than a live run (worst case for the server).
#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <memory>
#include <string>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/io/session.hpp"
#include "ahrs/web/live_server.hpp"

namespace {

const std::string kLog = std::string(AHRS_SOURCE_DIR) + "/tests/data/web/cart_25s.raw.gz";
const std::string kCal = std::string(AHRS_SOURCE_DIR) + "/tests/data/cross/board.toml";

int stalled_client(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int rcvbuf = 4096;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return -1;
  const std::string req =
      "GET /events HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n\r\n";
  (void)::send(fd, req.data(), req.size(), MSG_NOSIGNAL);
  return fd;
}

void replay(benchmark::State& state, bool page, bool stalled) {
  auto cal = ahrs::cal::HostCalibration::load(kCal);
  if (!cal) {
    state.SkipWithError(cal.message().c_str());
    return;
  }
  std::shared_ptr<ahrs::web::LiveServer> server;
  int client = -1;
  if (page) {
    ahrs::web::LiveConfig c;
    c.assets = {"bench", "var THREE = {};"};
    auto s = ahrs::web::LiveServer::start(c);
    if (!s) {
      state.SkipWithError(s.message().c_str());
      return;
    }
    server = std::move(*s);
    if (stalled) client = stalled_client(server->port());
  }
  std::uint64_t samples = 0;
  for (auto _ : state) {
    ahrs::io::SessionConfig cfg;
    cfg.input = ahrs::io::InputKind::kLog;
    cfg.device = kLog;
    cfg.pipeline.calibration = *cal;
    cfg.status_interval_s = 0;
    cfg.out_path = "";
    auto opened = ahrs::io::Session::open(cfg);
    if (!opened) {
      state.SkipWithError(opened.message().c_str());
      return;
    }
    auto& s = *opened;
    s->set_log([](std::string_view) {});
    if (server) {
      const ahrs::io::Session* sp = s.get();
      s->set_callback([&server, sp](const ahrs::io::AttitudeRecord& r) {
        server->publish(r, [sp] { return ahrs::web::LiveContext{sp->status_line(), "log"}; });
      });
    }
    while (s->step(100).ok()) {
    }
    (void)s->finish();
    samples += s->pipeline().stats().samples;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  if (server) {
    const auto c = server->counters();
    state.counters["events"] = static_cast<double>(c.published);
    state.counters["dropped"] = static_cast<double>(c.dropped);
    state.counters["streams"] = static_cast<double>(c.streams);
  }
  if (client >= 0) ::close(client);
}

void BM_NoPage(benchmark::State& s) { replay(s, false, false); }
void BM_PageNoClient(benchmark::State& s) { replay(s, true, false); }
void BM_PageStalledClient(benchmark::State& s) { replay(s, true, true); }

BENCHMARK(BM_NoPage)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PageNoClient)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PageStalledClient)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
