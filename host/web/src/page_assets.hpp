// The live page's own files (host/web/page/), compiled in by embed_page.cmake.
#pragma once

#include <string_view>

namespace ahrs::web {
extern const std::string_view kIndexHtml;
extern const std::string_view kLiveJs;
}  // namespace ahrs::web
