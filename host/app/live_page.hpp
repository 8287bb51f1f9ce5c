// `--http [ADDR:]PORT` of `ahrs run` and `ahrs replay --realtime`: the thin hook from a session
// to the live page's server (host/web).
#pragma once

#include <cstdio>
#include <functional>
#include <memory>
#include <string>

#include "ahrs/io/session.hpp"
#include "ahrs/web/live_server.hpp"
#include "commands.hpp"

namespace ahrs::app {

/// Starts the live page when `http` is not empty (exit 2 for a bad address, missing three.js,
/// an address in use); says where it is, and warns when it is reachable from elsewhere.
inline std::shared_ptr<web::LiveServer> open_live_page(const Failure& fail, const std::string& http,
                                                       const std::string& calibration_source) {
  if (http.empty()) return nullptr;
  auto address = web::parse_http_address(http);
  if (!address) fail(2, address.error());
  auto assets = web::find_assets();
  if (!assets) fail(2, assets.error());
  auto server = web::LiveServer::start({*address, std::move(*assets), calibration_source, {}});
  if (!server) fail(2, server.error());
  if (!address->loopback()) {
    std::fprintf(stderr,
                 "ahrs %s: warning: the live page listens on %s, not only on this machine: "
                 "anyone who can reach it can watch the attitude (read-only)\n",
                 fail.command(), http.c_str());
  }
  std::fprintf(stderr, "ahrs %s: live page at %s\n", fail.command(), (*server)->url().c_str());
  return std::shared_ptr<web::LiveServer>(std::move(*server));
}

/// The session's callback with the page fed too (at the display rate; `next` for every record).
inline std::function<void(const io::AttitudeRecord&)> feed_live_page(
    std::shared_ptr<web::LiveServer> page, const io::Session& session,
    std::function<void(const io::AttitudeRecord&)> next) {
  if (!page) return next;
  const io::Session* s = &session;
  auto context = [s] {
    const io::SourceKind k = s->source().kind();
    const bool live = k == io::SourceKind::kSerial || k == io::SourceKind::kCan;
    return web::LiveContext{s->status_line(), !live                   ? "log"
                                              : s->source().link().up ? "up"
                                                                      : "down"};
  };
  return [page = std::move(page), next = std::move(next), context](const io::AttitudeRecord& r) {
    page->publish(r, context);
    if (next) next(r);
  };
}

}  // namespace ahrs::app
