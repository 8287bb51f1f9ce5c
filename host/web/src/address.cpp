// "[ADDR:]PORT" and the installed three.js (live_server.hpp).
#include <arpa/inet.h>

#include <charconv>
#include <fstream>
#include <sstream>

#include "ahrs/web/live_server.hpp"

namespace ahrs::web {

bool HttpAddress::loopback() const {
  if (host == "localhost" || host == "::1") return true;
  in_addr a{};
  return ::inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

host::Expected<HttpAddress> parse_http_address(std::string_view text) {
  const auto bad = [&] {
    return host::Error{StatusCode::kInvalidArgument,
                       "--http: bad address '" + std::string(text) +
                           "' (expected PORT, ADDR:PORT or [IPV6]:PORT; PORT 0..65535)"};
  };
  HttpAddress a;
  std::string_view port_text = text;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find("]:");
    if (close == std::string_view::npos || close < 2) return bad();
    a.host.assign(text.substr(1, close - 1));
    port_text = text.substr(close + 2);
  } else if (const std::size_t colon = text.rfind(':'); colon != std::string_view::npos) {
    if (colon == 0) return bad();
    a.host.assign(text.substr(0, colon));
    port_text = text.substr(colon + 1);
  }
  unsigned port = 0;
  const auto r = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_text.empty() || r.ec != std::errc{} || r.ptr != port_text.data() + port_text.size() ||
      port > 65535) {
    return bad();
  }
  a.port = static_cast<std::uint16_t>(port);
  return a;
}

host::Expected<WebAssets> find_assets(const std::vector<std::string>& dirs) {
  std::string tried;
  for (const std::string& dir : dirs) {
    const std::string path = dir + "/three.min.js";
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      tried += (tried.empty() ? "" : ", ") + path;
      continue;
    }
    std::ostringstream content;
    content << in.rdbuf();
    return WebAssets{path, content.str()};
  }
  return host::Error{StatusCode::kNotFound,
                     "--http: three.js not found (tried " + tried +
                         "): install Debian's libjs-three (scripts/setup does)"};
}

}  // namespace ahrs::web
