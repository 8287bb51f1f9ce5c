// cross_dump: the integer results of common/ over a recorded byte stream, as text, so that the
// outputs of two architectures can be compared byte for byte (test cross_integer_identical):
//   - the $GPADC/$GPSTS decoder: every counter, and a hash of every accepted frame (codes, form,
//     counter unwrapped) and status;
//   - calibration from the paper's inputs (compute_calibration) for a set of inputs from nominal
//     to the edges of the fixed-point format: the parameters, or the error;
//   - each calibration applied to every decoded frame and to all 65536 codes of every channel
//     (hashes of the Q12.20 values and the saturated/railed masks);
//   - the flash calibration record bytes (little-endian layout, CRC).
//   cross_dump LOG[.gz]
// The hash is FNV-1a 64 over the values as fixed-width little-endian integers.
#include <zlib.h>

#include <array>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "ahrs/calibration.hpp"
#include "ahrs/calibration_record.hpp"
#include "ahrs/gpadc.hpp"

namespace {

class Fnv {
 public:
  template <class T>
  void add(T v) {
    const auto u = static_cast<std::uint64_t>(v);
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      hash_ = (hash_ ^ ((u >> (8 * i)) & 0xFFu)) * 0x100000001B3ull;
    }
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xCBF29CE484222325ull;
};

std::vector<char> read_all(const char* path) {
  std::vector<char> bytes;
  gzFile f = gzopen(path, "rb");
  if (f == nullptr) return bytes;
  std::array<char, 65536> buf{};
  int n = 0;
  while ((n = gzread(f, buf.data(), static_cast<unsigned>(buf.size()))) > 0) {
    bytes.insert(bytes.end(), buf.data(), buf.data() + n);
  }
  gzclose(f);
  return bytes;
}

void print_counters(const ahrs::DecoderCounters& c) {
  std::printf(
      "decoder accepted paper %" PRIu64 " checked %" PRIu64 " status %" PRIu64
      "\ndecoder rejected fields %" PRIu64 " prefix %" PRIu64 " hex %" PRIu64 " range %" PRIu64
      " checksum %" PRIu64 " no-checksum %" PRIu64 " no-terminator %" PRIu64 " no-line-end %" PRIu64
      " too-long %" PRIu64 " truncated %" PRIu64 " unknown %" PRIu64 " status-field %" PRIu64
      "\ndecoder sentences %" PRIu64 " garbage %" PRIu64 " bytes %" PRIu64 "\n",
      c.accepted_paper, c.accepted_checked, c.accepted_status, c.bad_field_count,
      c.missing_hex_prefix, c.non_hex_digit, c.value_out_of_range, c.bad_checksum,
      c.missing_checksum, c.missing_terminator, c.missing_line_end, c.too_long, c.truncated,
      c.unknown_sentence, c.bad_status_field, c.sentences_started, c.garbage_bytes, c.bytes);
}

std::vector<ahrs::RawSample> decode(const std::vector<char>& bytes) {
  ahrs::GpadcDecoder dec;
  ahrs::CounterUnwrapper unwrap;
  std::vector<ahrs::RawSample> samples;
  Fnv frames;
  Fnv status;
  dec.feed(std::span<const char>(bytes.data(), bytes.size()), [&](const ahrs::Message& m) {
    if (m.kind == ahrs::MessageKind::kStatus) {
      // Fixed width: add() hashes sizeof(T) bytes, and size_t is 4 bytes on armhf, 8 on amd64.
      status.add(static_cast<std::uint64_t>(samples.size()));
      return;
    }
    for (std::uint16_t code : m.frame.sample.codes) frames.add(code);
    frames.add(static_cast<std::uint8_t>(m.frame.form));
    if (m.frame.has_counter) frames.add(unwrap.unwrap(m.frame.counter));
    samples.push_back(m.frame.sample);
  });
  print_counters(dec.counters());
  std::printf("frames %zu hash %016" PRIx64 "\nstatus positions hash %016" PRIx64 "\n",
              samples.size(), frames.value(), status.value());
  return samples;
}

ahrs::CalibrationInput nominal_input() {
  ahrs::CalibrationInput in;
  in.accel_max = {45000, 45210, 44870};
  in.accel_min = {20000, 19870, 20150};
  in.mag_max = {40000, 39000, 41000};
  in.mag_min = {25000, 26000, 24000};
  in.gyro_sensitivity_nv_per_dps = {2'000'000, 2'000'000, 2'000'000};
  in.gyro_null_q15 = std::array<std::int32_t, 3>{32768 << 15, (32700 << 15) + 12345, 32801 << 15};
  return in;
}

// Inputs from nominal to the edges of the format (each must give the same result, or the same
// error, on every architecture).
std::vector<std::pair<const char*, ahrs::CalibrationInput>> inputs() {
  std::vector<std::pair<const char*, ahrs::CalibrationInput>> v;
  v.emplace_back("nominal", nominal_input());
  auto in = nominal_input();
  in.accel_max = {65535, 65535, 65535};
  in.accel_min = {0, 0, 0};
  in.mag_max = {32769, 65535, 1};
  in.mag_min = {32768, 0, 0};
  v.emplace_back("full and one-code ranges", in);
  in = nominal_input();
  in.gravity_umps2 = ahrs::kReferenceMaxMicro;
  in.field_ugauss = 1;
  in.gyro_sensitivity_nv_per_dps = {1, 4'294'967'295u, 76'294};
  in.gyro_null_q15 = std::array<std::int32_t, 3>{0, ahrs::kNullMaxQ15, 1};
  v.emplace_back("largest reference, extreme sensitivities and nulls", in);
  in = nominal_input();
  in.gravity_umps2 = ahrs::kReferenceMaxMicro + 1;
  v.emplace_back("reference out of range", in);
  in = nominal_input();
  in.accel_min[1] = in.accel_max[1];
  v.emplace_back("empty accel range", in);
  in = nominal_input();
  in.gyro_null_q15.reset();
  in.mounting.matrix = {{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}};
  v.emplace_back("nominal gyro null, rotated mounting", in);
  return v;
}

void dump_calibration(const char* name, const ahrs::CalibrationInput& in,
                      const std::vector<ahrs::RawSample>& samples) {
  const auto cal = ahrs::compute_calibration(in);
  std::printf("calibration \"%s\": %s\n", name, cal.status().str());
  if (!cal.ok()) return;
  for (std::size_t i = 0; i < ahrs::kChannelCount; ++i) {
    const auto& p = cal->channel[i];
    std::printf("  channel %zu null_q15 %" PRId32 " scale_mant %" PRId32 " shift %u\n", i,
                p.null_q15, p.scale_mant, static_cast<unsigned>(p.scale_shift));
  }
  Fnv frames;
  for (const auto& raw : samples) {
    const auto s = ahrs::calibrate(*cal, raw);
    for (std::int32_t v : s.value) frames.add(v);
    frames.add(s.saturated_mask);
    frames.add(s.railed_mask);
    frames.add(static_cast<std::uint8_t>(s.gyro_null_nominal));
  }
  std::printf("  frames calibrated hash %016" PRIx64 "\n", frames.value());
  for (std::size_t i = 0; i < ahrs::kChannelCount; ++i) {
    Fnv sweep;
    for (std::uint32_t code = 0; code <= 0xFFFFu; ++code) {
      const auto cv = ahrs::apply_channel(cal->channel[i], static_cast<std::uint16_t>(code));
      sweep.add(cv.value);
      sweep.add(static_cast<std::uint8_t>(cv.saturated));
    }
    std::printf("  channel %zu all codes hash %016" PRIx64 "\n", i, sweep.value());
  }
  std::array<std::byte, ahrs::kRecordSize> record{};
  const auto n = ahrs::serialize(*cal, record);
  Fnv rec;
  for (std::byte b : record) rec.add(static_cast<std::uint8_t>(b));
  std::printf("  record %zu bytes hash %016" PRIx64 "\n", n.value_or(0), rec.value());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: cross_dump LOG[.gz]\n");
    return 2;
  }
  const auto bytes = read_all(argv[1]);
  if (bytes.empty()) {
    std::fprintf(stderr, "cross_dump: cannot read %s (or it is empty)\n", argv[1]);
    return 1;
  }
  // On stderr: differs between architectures by design, and only stdout is compared.
  std::fprintf(stderr, "cross_dump: %zu bytes; sizeof(long) %zu, sizeof(void*) %zu\n", bytes.size(),
               sizeof(long), sizeof(void*));
  const auto samples = decode(bytes);
  for (const auto& [name, in] : inputs()) dump_calibration(name, in, samples);
  return 0;
}
