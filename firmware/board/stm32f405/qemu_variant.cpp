// The QEMU board variant (test images only, see test_hooks.hpp): the app's ADC codes from a host
// file through semihosting (AHRS_FW_QEMU_ADC), or the calibration digest over all codes
// (AHRS_FW_TEST_CAL_DIGEST). Files are looked up in QEMU's working directory.
#include <array>
#include <cstddef>

#include "ahrs/calibration_digest.hpp"
#include "ahrs/calibration_record.hpp"
#include "ahrs/fw/text_sentence.hpp"
#include "board.hpp"
#include "semihosted_adc.hpp"
#include "semihosting.hpp"
#include "test_hooks.hpp"

namespace ahrs::board {
namespace {

constexpr const char* kCodesFile = "ahrs-adc-codes.bin";
constexpr const char* kRecordsFile = "ahrs-cal-records.bin";

SemihostedAdcBus g_adc;

void print(const fw::TextLine& line) {
  std::array<char, fw::kMaxText + 2> text{};
  std::size_t n = 0;
  for (const char c : line.text()) text[n++] = c;
  text[n++] = '\n';
  text[n] = '\0';
  semihosting::write0(text.data());
}

#ifdef AHRS_FW_TEST_CAL_DIGEST
/// "cal-digest <index> 0x<crc>" for every record of the file; exits QEMU.
[[noreturn]] void run_calibration_digests() {
  fw::TextLine line;
  const int fd = semihosting::open(kRecordsFile);
  if (fd < 0) {
    print(line.str("cal-digest error: cannot open ").str(kRecordsFile));
    semihosting::exit(1);
  }
  std::array<std::byte, ahrs::kRecordSize> record{};
  for (std::uint32_t i = 0; semihosting::read(fd, record) == 0; ++i) {
    const Result<ahrs::Calibration> c = ahrs::deserialize(record);
    line.clear();
    if (!c.ok()) {
      print(line.str("cal-digest error: record ").num(i).str(" ").str(c.status().str()));
      semihosting::exit(1);
    }
    print(line.str("cal-digest ").num(i).str(" ").hex(ahrs::all_codes_digest(*c)));
  }
  semihosting::exit(0);
}
#endif

}  // namespace

void prepare_qemu_variant([[maybe_unused]] Board& board) {
#ifdef AHRS_FW_TEST_CAL_DIGEST
  run_calibration_digests();
#else
  (void)g_adc.open(kCodesFile);
  board.use_adc_bus(g_adc);
#endif
}

void service_qemu_variant(Board& board) {
  if (!g_adc.at_end()) return;
  // Every set has been sampled and its frame queued by the poll() before this: send it all out.
  (void)board.uart().drain(10'000'000);
  fw::TextLine line;
  print(line.str("adc-file sets ").num(g_adc.sets_read()).str(" done"));
  semihosting::exit(0);
}

}  // namespace ahrs::board
