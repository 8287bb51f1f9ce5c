// Embedding the AHRS in a flight control program: the C++ API of ahrs_io (session.hpp).
//
//   ahrs_embed_example CALIBRATION.toml /dev/ttyUSB0 [BAUD]     serial link
//   ahrs_embed_example CALIBRATION.toml can:can0                CAN link
//   ahrs_embed_example CALIBRATION.toml log:flight.log          a recorded log
//
// It runs the session on a thread of its own and hands the latest attitude to the "control loop"
// (here: the main thread printing at 5 Hz) through a mutex-protected snapshot, which is how a
// flight controller would consume it.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/io/session.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s CALIBRATION.toml DEVICE|can:IFACE|log:FILE [BAUD]\n", argv[0]);
    return 2;
  }
  auto cal = ahrs::cal::HostCalibration::load(argv[1]);
  if (!cal) {
    std::fprintf(stderr, "%s\n", cal.message().c_str());
    return 1;
  }
  ahrs::io::SessionConfig cfg;
  const std::string dev = argv[2];
  if (dev.rfind("can:", 0) == 0) {
    cfg.input = ahrs::io::InputKind::kCan;
    cfg.device = dev.substr(4);
  } else if (dev.rfind("log:", 0) == 0) {
    cfg.input = ahrs::io::InputKind::kLog;
    cfg.device = dev.substr(4);
    cfg.log.realtime = true;
  } else {
    cfg.input = ahrs::io::InputKind::kSerial;
    cfg.device = dev;
    if (argc > 3) cfg.baud = static_cast<std::uint32_t>(std::strtoul(argv[3], nullptr, 10));
  }
  cfg.pipeline.calibration = *cal;
  cfg.pipeline.filter = "mekf";
  cfg.status_interval_s = 0;  // this program prints its own

  auto opened = ahrs::io::Session::open(cfg);
  if (!opened) {
    std::fprintf(stderr, "ahrs_embed_example: %s\n", opened.message().c_str());
    return 1;
  }
  std::unique_ptr<ahrs::io::Session> session = std::move(*opened);

  std::mutex mu;
  ahrs::io::AttitudeRecord latest;
  bool have = false;
  session->set_callback([&](const ahrs::io::AttitudeRecord& r) {
    std::lock_guard<std::mutex> lock(mu);
    latest = r;
    have = true;
  });

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::atomic<bool> ended{false};
  std::thread ahrs_thread([&] {
    while (g_stop == 0) {
      if (!session->step(50)) break;  // end of a log, or a fatal input error
    }
    ended = true;
  });

  // The "control loop".
  while (g_stop == 0 && !ended) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    std::lock_guard<std::mutex> lock(mu);
    if (!have) continue;
    std::printf("t=%.3f roll=%7.2f pitch=%7.2f yaw=%7.2f deg  flags=0x%03x\n", latest.t_s,
                latest.euler_deg[0], latest.euler_deg[1], latest.euler_deg[2], latest.flags);
    std::fflush(stdout);
  }
  g_stop = 1;
  ahrs_thread.join();
  const auto finished = session->finish();
  std::fprintf(stderr, "%s\n", session->summary().c_str());
  if (!finished) {
    std::fprintf(stderr, "embed_example: %s\n", finished.message().c_str());
    return 1;
  }
  return 0;
}
