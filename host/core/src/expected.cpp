// The host's message format (see expected.hpp).
#include "ahrs/host/expected.hpp"

#include <ostream>

namespace ahrs::host {

std::string format_message(std::string_view file, std::size_t line, std::string_view key,
                           std::string_view what) {
  std::string m(file);
  if (!file.empty() && line > 0) {
    m += ':';
    m += std::to_string(line);
  }
  for (std::string_view part : {key, what}) {
    if (part.empty()) continue;
    if (!m.empty()) m += ": ";
    m += part;
  }
  return m;
}

std::string unknown_name_message(std::string_view what, std::string_view got,
                                 std::span<const std::string_view> valid) {
  std::string m = "unknown ";
  m += what;
  m += " '";
  m += got;
  m += "' (valid: ";
  for (std::size_t i = 0; i < valid.size(); ++i) {
    if (i > 0) m += ", ";
    m += valid[i];
  }
  m += ')';
  return m;
}

std::ostream& operator<<(std::ostream& os, const Error& e) { return os << e.message; }

}  // namespace ahrs::host
