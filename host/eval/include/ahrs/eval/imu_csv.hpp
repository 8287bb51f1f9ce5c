// IMU CSV files in physical units (the input of `ahrs estimate`, `eval` and `plot`).
//
// Format: one header line naming the columns, then one row per sample, comma separated.
// Columns are found by name, in any order; unknown columns are ignored:
//
//   t           s      sample time, strictly increasing
//   ax ay az    m/s^2  specific force in the sensor frame (+9.81 along the up axis at rest)
//   gx gy gz    rad/s  angular rate in the sensor frame
//   mx my mz    any    magnetic field in the sensor frame (optional: all three or none)
//
// Example (the BROAD trials have the same first ten columns plus ground truth):
//
//   t,ax,ay,az,gx,gy,gz,mx,my,mz
//   0.000000,-0.236,-0.363,9.919,-0.0011,-0.0043,0.0053,0.223,15.82,-38.34
//   0.003500,-0.236,-0.330,9.900,-0.0011,0.0021,0.0075,0.223,15.82,-38.34
//
// A file whose name ends in ".gz" may be gzip-compressed; plain files are read through the same
// zlib stream (gzread passes uncompressed data through), so either kind works under any name.
// Lines may end in "\n" or "\r\n"; blank lines are skipped (they are not rows).
//
// Errors (each names the file and the 1-based line): a missing required column, a duplicate
// column name, a row with a different number of fields than the header, a field that is not a
// number, time that does not increase. Those stop the read.
//
// Not errors: a field that is empty, "nan" or infinite in a required column makes the row
// "not finite": the row is still returned (so a consumer can keep one output row per input row),
// with `finite == false`, and counted. Magnetometer fields alone being non-finite leave the row
// finite with `has_mag == false` (a 6-axis sample), also counted. A row with non-finite time does
// not take part in the increasing-time check.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ahrs/host/expected.hpp"

namespace ahrs::eval {

/// One row of an IMU CSV file.
struct ImuCsvRow {
  double t_s = 0.0;                    ///< sample time
  std::array<double, 3> accel_mps2{};  ///< specific force, sensor frame
  std::array<double, 3> gyro_radps{};  ///< angular rate, sensor frame
  std::array<double, 3> mag{};         ///< magnetic field, sensor frame, file's unit
  bool has_mag = false;                ///< file has mag columns and this row's are finite
  bool finite = false;                 ///< t, accel and gyro are all finite numbers
  std::vector<double> extra;           ///< requested extra columns, NaN where empty
  std::size_t line = 0;                ///< 1-based line number in the file
};

/// Counters of one read.
struct ImuCsvStats {
  std::size_t rows = 0;              ///< data rows returned
  std::size_t non_finite_rows = 0;   ///< rows with finite == false
  std::size_t mag_missing_rows = 0;  ///< finite rows whose magnetometer fields were not finite
};

/// Streaming reader. Typical use:
///
///   ImuCsvReader r;
///   if (auto s = r.open(path); !s) die(s.message());
///   ImuCsvRow row;
///   while (true) {
///     host::Expected<bool> got = r.next(row);
///     if (!got) die(got.message());
///     if (!*got) break;  // end of file
///     use(row);
///   }
///
/// No allocation per row once `row.extra` has its size.
class ImuCsvReader {
 public:
  ImuCsvReader();
  ~ImuCsvReader();
  ImuCsvReader(const ImuCsvReader&) = delete;
  ImuCsvReader& operator=(const ImuCsvReader&) = delete;

  /// Opens `path` and reads its header. `extra_columns` are further columns the caller wants
  /// (e.g. "qw", "valid"); each must exist, and their values land in ImuCsvRow::extra in this
  /// order. Errors: "FILE:LINE: what".
  host::Expected<void> open(const std::string& path,
                            const std::vector<std::string>& extra_columns = {});

  /// Reads the next row into `row`. true: a row; false: end of file; an error: "FILE:LINE: what".
  host::Expected<bool> next(ImuCsvRow& row);

  /// True when the header has mx, my, mz.
  [[nodiscard]] bool file_has_mag() const { return has_mag_columns_; }
  /// The header's column names, in file order.
  [[nodiscard]] const std::vector<std::string>& columns() const { return names_; }
  [[nodiscard]] const ImuCsvStats& stats() const { return stats_; }

 private:
  /// "FILE:LINE: what" (line 0: no line), kInvalidArgument.
  [[nodiscard]] host::Error fail(std::size_t line, const std::string& what) const;
  /// Next line (without end-of-line) into line_view_; false at end of file or on read error.
  bool read_line();
  host::Expected<void> read_header(const std::vector<std::string>& extra_columns);

  struct Stream;
  std::unique_ptr<Stream> stream_;
  std::string path_;
  std::vector<std::string> names_;
  /// For each file column: -1 = ignored, 0..9 = t ax ay az gx gy gz mx my mz, 10+ = extra.
  std::vector<int> role_;
  std::vector<std::string_view> fields_;
  bool has_mag_columns_ = false;
  std::size_t extra_count_ = 0;
  std::size_t line_no_ = 0;
  double last_t_ = 0.0;
  bool have_last_t_ = false;
  ImuCsvStats stats_;
  std::string_view line_view_;
};

/// Reads a whole file into memory (convenience for tests and evaluation).
struct ImuCsvFile {
  std::vector<ImuCsvRow> rows;
  ImuCsvStats stats;
  bool has_mag = false;
};
/// The whole file; errors: "FILE:LINE: what".
host::Expected<ImuCsvFile> read_imu_csv(const std::string& path,
                                        const std::vector<std::string>& extra_columns = {});

/// Writes IMU CSV files (header t,ax,ay,az,gx,gy,gz[,mx,my,mz]); ".gz" names are compressed.
class ImuCsvWriter {
 public:
  ImuCsvWriter();
  ~ImuCsvWriter();
  ImuCsvWriter(const ImuCsvWriter&) = delete;
  ImuCsvWriter& operator=(const ImuCsvWriter&) = delete;

  /// Creates `path` and writes the header. Errors name the path.
  host::Expected<void> open(const std::string& path, bool with_mag);
  /// Appends one row (mag ignored when opened without mag). Non-finite values are written "nan".
  host::Expected<void> write(const ImuCsvRow& row);
  /// Flushes and closes; also done by the destructor (which cannot report errors).
  host::Expected<void> close();

 private:
  struct Stream;
  std::unique_ptr<Stream> stream_;
  bool with_mag_ = false;
  std::string path_;
};

/// Appends the shortest decimal form of `v` that reads back exactly ("nan", "inf", "-inf" for
/// non-finite values). Locale independent.
void append_number(std::string& out, double v);

}  // namespace ahrs::eval
