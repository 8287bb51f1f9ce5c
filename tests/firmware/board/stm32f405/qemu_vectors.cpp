// The host side of the QEMU variant tests (qemu_adc.py), from the same common/ code the image
// uses:
//   qemu_vectors frames CODES FORM   the bytes the board must send for the code sets in CODES
//                                    (18-byte little-endian sets): common's encode_frame, counter
//                                    = set index, FORM checked or paper
//   qemu_vectors records OUT         writes calibration records (common's serialize) to OUT, and
//                                    prints the host's "cal-digest <i> 0x<crc>" line for each
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "ahrs/calibration.hpp"
#include "ahrs/calibration_digest.hpp"
#include "ahrs/calibration_record.hpp"
#include "ahrs/gpadc.hpp"

namespace {

using ahrs::Calibration;
using ahrs::CalibrationInput;

int frames(const char* path, const char* form_name) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<unsigned char> raw((std::istreambuf_iterator<char>(in)), {});
  if (!in.eof() && !in.good()) return 2;
  const bool paper = std::strcmp(form_name, "paper") == 0;
  const auto form = paper ? ahrs::FrameForm::kPaper : ahrs::FrameForm::kChecked;
  constexpr std::size_t kSet = 2 * ahrs::kChannelCount;
  for (std::size_t i = 0; (i + 1) * kSet <= raw.size(); ++i) {
    ahrs::RawSample s;
    for (std::size_t c = 0; c < ahrs::kChannelCount; ++c) {
      s.codes[c] =
          static_cast<std::uint16_t>(raw[i * kSet + 2 * c] | raw[i * kSet + 2 * c + 1] << 8);
    }
    char buf[ahrs::kMaxFrameLength];
    const std::size_t n = ahrs::encode_frame(s, form, static_cast<std::uint16_t>(i), buf);
    std::fwrite(buf, 1, n, stdout);
  }
  return 0;
}

/// Calibrations that cover the code paths: paper inputs with measured and nominal gyro nulls,
/// mountings with sign flips, spans so small that most codes saturate, odd constants.
std::vector<Calibration> calibrations() {
  std::vector<Calibration> out;
  CalibrationInput in;
  in.accel_max = {39300, 39120, 39500};
  in.accel_min = {26200, 26410, 26050};
  in.mag_max = {36100, 35950, 36400};
  in.mag_min = {29900, 30030, 29700};
  in.gyro_sensitivity_nv_per_dps = {12'500'000, 12'500'000, 12'500'000};
  in.gyro_null_q15 = std::array<std::int32_t, 3>{32768 << 15, (32771 << 15) + 16384, 32760 << 15};
  out.push_back(*ahrs::compute_calibration(in));

  CalibrationInput moved = in;
  moved.gyro_null_q15.reset();  // nominal nulls, flagged
  moved.mounting.matrix = {{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}};
  moved.gravity_umps2 = 9'806'650;
  moved.field_ugauss = 480'000;
  out.push_back(*ahrs::compute_calibration(moved));

  CalibrationInput tight = in;  // a span of 3 codes: almost every code saturates
  tight.accel_max = {32770, 40000, 65535};
  tight.accel_min = {32767, 100, 0};
  tight.mag_max = {65535, 33001, 1000};
  tight.mag_min = {0, 32999, 999};
  tight.gyro_sensitivity_nv_per_dps = {1, 670'000, 4'000'000'000u};
  tight.mounting.matrix = {{{0, 0, 1}, {0, -1, 0}, {1, 0, 0}}};
  out.push_back(*ahrs::compute_calibration(tight));

  Calibration raw;  // direct parameters at the edges of their ranges
  for (std::size_t c = 0; c < ahrs::kChannelCount; ++c) {
    raw.channel[c].null_q15 = c % 2 == 0 ? 0 : ahrs::kNullMaxQ15;
    raw.channel[c].scale_mant = c % 3 == 0 ? ahrs::kScaleMantMin : ahrs::kScaleMantMax;
    raw.channel[c].scale_shift = static_cast<std::uint8_t>(c % 2 == 0 ? 30 + c : 62 - c);
  }
  raw.gyro_null_valid = true;
  out.push_back(raw);
  return out;
}

int records(const char* path) {
  std::ofstream out(path, std::ios::binary);
  int i = 0;
  for (const Calibration& c : calibrations()) {
    if (!c.validate().ok()) {
      std::fprintf(stderr, "qemu_vectors: calibration %d is not valid\n", i);
      return 2;
    }
    std::array<std::byte, ahrs::kRecordSize> rec{};
    if (!ahrs::serialize(c, rec).ok()) return 2;
    out.write(reinterpret_cast<const char*>(rec.data()), static_cast<std::streamsize>(rec.size()));
    std::printf("cal-digest %d 0x%08X\n", i++, static_cast<unsigned>(ahrs::all_codes_digest(c)));
  }
  return out.good() ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "frames") == 0) return frames(argv[2], argv[3]);
  if (argc == 3 && std::strcmp(argv[1], "records") == 0) return records(argv[2]);
  std::fprintf(stderr, "usage: qemu_vectors frames CODES checked|paper | records OUT\n");
  return 2;
}
