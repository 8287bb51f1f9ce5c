// libFuzzer target for IMU CSV files (host/eval imu_csv.hpp), the input of `ahrs estimate`.
//
// The first input byte picks a mode, the rest is the data.
//   even: the data is the file. It is read to its end or its first error; when it reads without
//         error, the rows written again with ImuCsvWriter and read back are the same rows
//         (bit for bit: time, accel, gyro, and mag where the row has it; the finite and has_mag
//         flags; the counters), and the reader's counters agree with the rows.
//   odd:  the data is one numeric field (up to the first comma or line end), placed in a file as
//         the gz column of one row. The reader must take it as the C library's strtod does:
//         the same value, bit for bit, for a number; "not a number" only where strtod does not
//         consume the whole (trimmed) field; an empty field reads as NaN.
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "ahrs/eval/imu_csv.hpp"
#include "fuzz_support.hpp"

namespace {

using ahrs::eval::ImuCsvFile;
using ahrs::eval::ImuCsvRow;

bool same_bits(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same_row(const ImuCsvRow& a, const ImuCsvRow& b) {
  if (!same_bits(a.t_s, b.t_s) || a.finite != b.finite || a.has_mag != b.has_mag) return false;
  for (std::size_t i = 0; i < 3; ++i) {
    if (!same_bits(a.accel_mps2[i], b.accel_mps2[i]) ||
        !same_bits(a.gyro_radps[i], b.gyro_radps[i])) {
      return false;
    }
    if (a.has_mag && !same_bits(a.mag[i], b.mag[i])) return false;
  }
  return true;
}

void check_counters(const ImuCsvFile& f) {
  std::size_t non_finite = 0, mag_missing = 0;
  for (const ImuCsvRow& r : f.rows) {
    non_finite += r.finite ? 0 : 1;
    mag_missing += r.finite && f.has_mag && !r.has_mag ? 1 : 0;
    FUZZ_CHECK(!r.has_mag || f.has_mag, "a row has mag in a file without mag columns");
  }
  FUZZ_CHECK(f.stats.rows == f.rows.size() && f.stats.non_finite_rows == non_finite &&
                 f.stats.mag_missing_rows == mag_missing,
             "counters disagree with the rows");
}

void whole_file(std::string_view text, ahrs::fuzz::MemFile& in, ahrs::fuzz::MemFile& out) {
  in.set(text);
  ahrs::host::Expected<ImuCsvFile> read = ahrs::eval::read_imu_csv(in.path());
  if (!read) {
    FUZZ_CHECK(!read.message().empty(), "an error without a message");
    return;
  }
  const ImuCsvFile& first = *read;
  check_counters(first);
  ahrs::eval::ImuCsvWriter w;
  const ahrs::host::Expected<void> opened = w.open(out.path(), first.has_mag);
  FUZZ_CHECK(opened.ok(), opened.message());
  for (const ImuCsvRow& r : first.rows) {
    const ahrs::host::Expected<void> wrote = w.write(r);
    FUZZ_CHECK(wrote.ok(), wrote.message());
  }
  const ahrs::host::Expected<void> closed = w.close();
  FUZZ_CHECK(closed.ok(), closed.message());
  const ahrs::host::Expected<ImuCsvFile> again = ahrs::eval::read_imu_csv(out.path());
  FUZZ_CHECK(again.ok(), "the writer's file does not read back: " + again.message());
  const ImuCsvFile& second = *again;
  FUZZ_CHECK(second.has_mag == first.has_mag, "has_mag changed");
  FUZZ_CHECK(second.rows.size() == first.rows.size(), "row count changed");
  for (std::size_t i = 0; i < first.rows.size(); ++i) {
    FUZZ_CHECK(same_row(first.rows[i], second.rows[i]), "row " + std::to_string(i + 1));
  }
  FUZZ_CHECK(second.stats.non_finite_rows == first.stats.non_finite_rows &&
                 second.stats.mag_missing_rows == first.stats.mag_missing_rows,
             "counters changed");
}

void one_field(std::string_view data, ahrs::fuzz::MemFile& in) {
  std::string field(data.substr(0, data.find_first_of(",\n\r")));
  if (field.find('\0') != std::string::npos) return;  // strtod would stop there
  in.set("t,ax,ay,az,gx,gy,gz\n0,0,0,0,0,0," + field + "\n");
  const ahrs::host::Expected<ImuCsvFile> read = ahrs::eval::read_imu_csv(in.path());
  const bool ok = read.ok();
  const ImuCsvFile f = ok ? *read : ImuCsvFile{};
  const std::string error = ok ? std::string() : read.message();
  // The reference: strtod in the C locale over the field without surrounding blanks.
  std::string_view t = field;
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
  const std::string trimmed(t);
  if (trimmed.empty()) {
    FUZZ_CHECK(ok && f.rows.size() == 1 && std::isnan(f.rows[0].gyro_radps[2]), "empty field");
    return;
  }
  char* end = nullptr;
  const double ref = std::strtod(trimmed.c_str(), &end);
  const bool ref_number = end == trimmed.c_str() + trimmed.size() &&
                          // strtod also skips leading '\v', '\f', ...; the reader only blanks
                          std::isspace(static_cast<unsigned char>(trimmed.front())) == 0 &&
                          // strtod also reads hex floats; the format is decimal only
                          trimmed.find_first_of("xX") == std::string::npos;
  if (!ref_number) return;  // the reader may refuse it, or read a form strtod lacks
  FUZZ_CHECK(ok, "'" + trimmed + "' is a number to strtod, the reader says: " + error);
  FUZZ_CHECK(f.rows.size() == 1, "one row");
  const double got = f.rows[0].gyro_radps[2];
  char msg[160];
  std::snprintf(msg, sizeof msg, "'%.60s': strtod %.17g, the reader %.17g", trimmed.c_str(), ref,
                got);
  FUZZ_CHECK(same_bits(got, ref), msg);
}

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static ahrs::fuzz::MemFile in("fuzz-imu-in");
  static ahrs::fuzz::MemFile out("fuzz-imu-out");
  if (size == 0) return 0;
  const std::string_view rest = ahrs::fuzz::as_text(data + 1, size - 1);
  if (data[0] % 2 == 0) {
    whole_file(rest, in, out);
  } else {
    one_field(rest, in);
  }
  return 0;
}
