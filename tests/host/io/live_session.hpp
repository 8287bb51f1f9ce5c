// A live io::Session in a test: its config, and the session collecting records and log lines.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/io/session.hpp"
#include "io_test_util.hpp"

namespace ahrs::test {

/// A live input (serial path or CAN interface) with the simulated board's calibration and no
/// status lines.
inline io::SessionConfig live_config(io::InputKind input, const std::string& device) {
  io::SessionConfig cfg;
  cfg.input = input;
  cfg.device = device;
  cfg.pipeline.calibration = host_calibration(true);
  cfg.status_interval_s = 0;
  return cfg;
}

struct LiveSession {
  std::unique_ptr<io::Session> s;
  std::vector<io::AttitudeRecord> records;
  std::vector<std::string> logs;

  explicit LiveSession(const io::SessionConfig& cfg) {
    auto opened = io::Session::open(cfg);
    EXPECT_TRUE(opened.ok()) << (opened.ok() ? "" : opened.message());
    if (opened) s = std::move(*opened);
    if (s) {
      s->set_callback([this](const io::AttitudeRecord& r) { records.push_back(r); });
      s->set_log([this](std::string_view m) { logs.emplace_back(m); });
    }
  }
  LiveSession(const LiveSession&) = delete;  // the callbacks hold `this`
  LiveSession& operator=(const LiveSession&) = delete;

  // Steps until `pred` holds or the time runs out.
  template <class P>
  bool step_until(P pred, int timeout_ms = 5000) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (!pred()) {
      if (std::chrono::steady_clock::now() > end) return false;
      if (!s->step(20).ok()) return false;
    }
    return true;
  }
};

}  // namespace ahrs::test
