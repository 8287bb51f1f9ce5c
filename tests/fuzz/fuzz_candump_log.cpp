// libFuzzer target for candump -l log lines (host/io candump_log.hpp): the parser against the
// writer.
//
// The input is split into lines as the log reader splits it. For every line the parser accepts:
//   - the writer's line for the parsed record (format_candump_line) parses again, to the same
//     record (time, interface, error flag, id, extended, remote, dlc, data);
//   - writing that record again gives the same text (the writer's form is a fixed point);
//   - the record is within the format's ranges: standard ids <= 0x7FF, extended and error ids
//     <= 0x1FFFFFFF, dlc <= 8, time >= 0.
#include <cstddef>
#include <cstdint>
#include <string>

#include "ahrs/io/candump_log.hpp"
#include "fuzz_support.hpp"

namespace {

using ahrs::io::CandumpParse;
using ahrs::io::CandumpRecord;

std::string show(const CandumpRecord& r) {
  std::string s;
  ahrs::io::format_candump_line(r.t_us, r.interface, r.frame, r.error_frame, s);
  return s + " (dlc " + std::to_string(r.frame.dlc) + (r.frame.remote ? ", remote)" : ")");
}

void check_line(std::string_view line) {
  CandumpRecord rec;
  if (ahrs::io::parse_candump_line(line, rec) != CandumpParse::kOk) return;
  FUZZ_CHECK(rec.t_us >= 0, std::string(line));
  FUZZ_CHECK(rec.frame.dlc <= 8, std::string(line));
  FUZZ_CHECK(rec.frame.id <= (rec.frame.extended || rec.error_frame ? 0x1FFFFFFFu : 0x7FFu),
             std::string(line));
  FUZZ_CHECK(!(rec.frame.extended && rec.error_frame), std::string(line));

  std::string written;
  ahrs::io::format_candump_line(rec.t_us, rec.interface, rec.frame, rec.error_frame, written);
  FUZZ_CHECK(!written.empty() && written.back() == '\n', written);
  const std::string_view again_line(written.data(), written.size() - 1);
  CandumpRecord again;
  FUZZ_CHECK(ahrs::io::parse_candump_line(again_line, again) == CandumpParse::kOk,
             "the writer's line does not parse: " + written);
  FUZZ_CHECK(again.t_us == rec.t_us && again.interface == rec.interface &&
                 again.error_frame == rec.error_frame && again.frame == rec.frame,
             "input " + std::string(line) + "\n  read " + show(rec) + "\n  reread " + show(again));
  std::string rewritten;
  ahrs::io::format_candump_line(again.t_us, again.interface, again.frame, again.error_frame,
                                rewritten);
  FUZZ_CHECK(rewritten == written, written + " -> " + rewritten);
}

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (std::string_view line : ahrs::fuzz::lines(ahrs::fuzz::as_text(data, size))) {
    check_line(line);
  }
  return 0;
}
