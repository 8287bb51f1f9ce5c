// libFuzzer target for the host configuration file (host/io config.hpp, `ahrs run --config`).
//
// The input is the file's text, applied over the defaults. It has no writer, so the properties
// are: no crash, hang or sanitizer report; a refusal carries a message that names the source;
// a refusal leaves the options as they were (all or nothing).
// Written against today's API (apply_config_text); only the call changes when the loader's
// signature does.
#include <cstddef>
#include <cstdint>
#include <string>

#include "ahrs/io/config.hpp"
#include "fuzz_support.hpp"

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = ahrs::fuzz::as_text(data, size);
  ahrs::io::RunOptions opts;
  opts.session.out_path = "untouched";
  const ahrs::host::Expected<void> applied =
      ahrs::io::apply_config_text(text, "fuzz.toml", "/fuzz-base", opts);
  if (!applied) {
    const std::string& error = applied.message();
    FUZZ_CHECK(error.starts_with("fuzz.toml"), "error without the source: " + error);
    FUZZ_CHECK(opts.session.out_path == "untouched" && opts.serial.empty() &&
                   opts.session.pipeline.filter == "mekf",
               "a refused file changed the options: " + error);
  }
  return 0;
}
