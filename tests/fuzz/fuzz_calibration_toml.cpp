// libFuzzer target for the calibration file (host/cal calibration_file.hpp, schema v1).
//
// The input is the file's text. When parse_calibration_toml accepts it:
//   - to_toml() of the result parses again to an equal CalibrationFile (the writer's promise:
//     parse(to_toml(f)) == f, doubles included), and to_toml() of that is the same text;
//   - to_input() and HostCalibration::from_file() either refuse it with a message or give a
//     calibration that applies to codes 0, 32768 and 65535 without a sanitizer report.
// A refusal must carry a message that names the source.
#include <cstddef>
#include <cstdint>
#include <string>

#include "ahrs/cal/calibration_file.hpp"
#include "fuzz_support.hpp"

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ahrs::cal;
  using ahrs::host::Expected;
  const std::string_view text = ahrs::fuzz::as_text(data, size);
  const Expected<CalibrationFile> f = parse_calibration_toml(text, "fuzz.toml");
  if (!f) {
    FUZZ_CHECK(f.message().starts_with("fuzz.toml"), "error without the source: " + f.message());
    return 0;
  }
  const std::string written = to_toml(*f);
  const Expected<CalibrationFile> again = parse_calibration_toml(written, "again.toml");
  FUZZ_CHECK(again.ok(), "the writer's file is refused: " + again.message() + "\n" + written);
  FUZZ_CHECK(*again == *f, "parse(to_toml(f)) != f:\n" + written);
  FUZZ_CHECK(to_toml(*again) == written, "to_toml is not a fixed point:\n" + written);

  (void)to_input(*f, "fuzz.toml");
  const Expected<HostCalibration> cal = HostCalibration::from_file(*f, "fuzz.toml");
  if (!cal) {
    FUZZ_CHECK(cal.message().starts_with("fuzz.toml"),
               "error without the source: " + cal.message());
    return 0;
  }
  for (const std::uint16_t code : {std::uint16_t{0}, std::uint16_t{32768}, std::uint16_t{65535}}) {
    ahrs::RawSample raw{};
    raw.codes.fill(code);
    (void)cal->apply(raw);
  }
  return 0;
}
