// IMU CSV reader and writer; format and error classes in ahrs/eval/imu_csv.hpp.
#include "ahrs/eval/imu_csv.hpp"

#include <zlib.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>

namespace ahrs::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kChunkBytes = 1u << 18;

// Roles of the required columns, in ImuCsvReader::role_ terms.
constexpr std::array<std::string_view, 10> kRoleNames = {"t",  "ax", "ay", "az", "gx",
                                                         "gy", "gz", "mx", "my", "mz"};
constexpr int kRoleT = 0;
constexpr int kRoleMagFirst = 7;
constexpr int kRoleExtraFirst = 10;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

enum class FieldParse { kNumber, kEmpty, kBad };

/// Parses one numeric field; empty -> NaN. Accepts what strtod accepts in the "C" locale for
/// decimal numbers (including nan and inf), plus a leading '+'.
FieldParse parse_field(std::string_view s, double& v) {
  s = trim(s);
  if (s.empty()) {
    v = kNaN;
    return FieldParse::kEmpty;
  }
  if (s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, v, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) {
    // Beyond double's range: from_chars leaves v unchanged. Read it as strtod does (the "C"
    // locale; this program never sets another): +-0 below the range, +-inf above.
    if (ptr != end) return FieldParse::kBad;
    const std::string text(s);
    v = std::strtod(text.c_str(), nullptr);
    return FieldParse::kNumber;
  }
  if (ec != std::errc{} || ptr != end) return FieldParse::kBad;
  return FieldParse::kNumber;
}

void split_commas(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(line.substr(start));
      return;
    }
    out.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

std::string quoted_excerpt(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string r = "'";
  r.append(s.substr(0, kMax));
  if (s.size() > kMax) r.append("...");
  r.append("'");
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Reader

struct ImuCsvReader::Stream {
  gzFile file = nullptr;
  std::string buf;  // bytes read, not yet consumed, from `pos`
  std::size_t pos = 0;
  bool eof = false;
  bool read_error = false;
  std::string read_error_text;
  ~Stream() {
    if (file != nullptr) gzclose(file);
  }
  /// Refills the buffer, keeping unconsumed bytes; false when nothing more can come.
  bool fill() {
    if (eof) return false;
    if (pos > 0) {
      buf.erase(0, pos);
      pos = 0;
    }
    const std::size_t old = buf.size();
    buf.resize(old + kChunkBytes);
    const int got = gzread(file, buf.data() + old, static_cast<unsigned>(kChunkBytes));
    if (got < 0) {
      int errnum = 0;
      const char* msg = gzerror(file, &errnum);
      read_error = true;
      read_error_text = msg != nullptr ? msg : "read error";
      buf.resize(old);
      eof = true;
      return false;
    }
    buf.resize(old + static_cast<std::size_t>(got));
    if (got == 0) {
      eof = true;
      int errnum = Z_OK;
      const char* msg = gzerror(file, &errnum);
      if (errnum != Z_OK && errnum != Z_STREAM_END) {
        read_error = true;
        read_error_text = msg != nullptr ? msg : "read error";
      }
      return false;
    }
    return true;
  }
};

ImuCsvReader::ImuCsvReader() = default;
ImuCsvReader::~ImuCsvReader() = default;

host::Error ImuCsvReader::fail(std::size_t line, const std::string& what) const {
  return host::Error::at(StatusCode::kInvalidArgument, path_, line, "", what);
}

bool ImuCsvReader::read_line() {
  Stream& s = *stream_;
  while (true) {
    // A line ends at "\n", "\r\n" or a lone "\r" (old Mac files: CR-only line endings).
    const std::size_t nl = s.buf.find_first_of("\r\n", s.pos);
    if (nl != std::string::npos) {
      const bool cr = s.buf[nl] == '\r';
      if (cr && nl + 1 == s.buf.size() && !s.eof) {  // is a '\n' next? read on to see
        (void)s.fill();
        continue;
      }
      line_view_ = std::string_view(s.buf).substr(s.pos, nl - s.pos);
      s.pos = nl + 1 + (cr && nl + 1 < s.buf.size() && s.buf[nl + 1] == '\n' ? 1 : 0);
      ++line_no_;
      return true;
    }
    if (!s.fill()) {
      if (s.read_error) return false;  // a truncated/corrupt stream: no partial last line
      if (s.pos < s.buf.size()) {      // last line without '\n'
        line_view_ = std::string_view(s.buf).substr(s.pos);
        s.pos = s.buf.size();
        ++line_no_;
        return true;
      }
      return false;
    }
  }
}

host::Expected<void> ImuCsvReader::open(const std::string& path,
                                        const std::vector<std::string>& extra_columns) {
  path_ = path;
  stats_ = {};
  line_no_ = 0;
  have_last_t_ = false;
  stream_ = std::make_unique<Stream>();
  stream_->file = gzopen(path.c_str(), "rb");
  if (stream_->file == nullptr) {
    const int err = errno;
    return fail(0,
                std::string("cannot open: ") + (err != 0 ? std::strerror(err) : "gzopen failed"));
  }
  gzbuffer(stream_->file, 1u << 17);
  return read_header(extra_columns);
}

host::Expected<void> ImuCsvReader::read_header(const std::vector<std::string>& extra_columns) {
  // The header is the first non-blank line.
  do {
    if (!read_line()) {
      if (stream_->read_error) return fail(line_no_, "read error: " + stream_->read_error_text);
      return fail(0, "empty file: no header line");
    }
  } while (trim(line_view_).empty());
  std::string_view header = line_view_;
  if (line_no_ == 1 && header.substr(0, 3) == "\xEF\xBB\xBF") header.remove_prefix(3);  // BOM
  split_commas(header, fields_);

  names_.clear();
  role_.assign(fields_.size(), -1);
  std::array<int, 10> col_of_role{};
  col_of_role.fill(-1);
  std::vector<int> col_of_extra(extra_columns.size(), -1);
  for (std::size_t i = 0; i < fields_.size(); ++i) {
    std::string_view name = trim(fields_[i]);
    if (name.size() >= 2 && name.front() == '"' && name.back() == '"') {
      name = name.substr(1, name.size() - 2);
    }
    for (std::size_t j = 0; j < names_.size(); ++j) {
      if (!name.empty() && names_[j] == name) {
        return fail(line_no_, "duplicate column '" + std::string(name) + "' (fields " +
                                  std::to_string(j + 1) + " and " + std::to_string(i + 1) + ")");
      }
    }
    names_.emplace_back(name);
    for (std::size_t r = 0; r < kRoleNames.size(); ++r) {
      if (name == kRoleNames[r]) {
        col_of_role[r] = static_cast<int>(i);
        role_[i] = static_cast<int>(r);
      }
    }
    for (std::size_t e = 0; e < extra_columns.size(); ++e) {
      if (name == extra_columns[e]) {
        if (role_[i] >= 0) {
          return fail(line_no_, "column '" + std::string(name) +
                                    "' requested as an extra column is a required column");
        }
        col_of_extra[e] = static_cast<int>(i);
        role_[i] = kRoleExtraFirst + static_cast<int>(e);
      }
    }
  }
  std::string missing;
  for (int r = 0; r < kRoleMagFirst; ++r) {
    if (col_of_role[static_cast<std::size_t>(r)] < 0) {
      missing += missing.empty() ? "" : ", ";
      missing += kRoleNames[static_cast<std::size_t>(r)];
    }
  }
  const int mag_present = (col_of_role[7] >= 0) + (col_of_role[8] >= 0) + (col_of_role[9] >= 0);
  if (mag_present != 0 && mag_present != 3) {
    for (int r = kRoleMagFirst; r < kRoleExtraFirst; ++r) {
      if (col_of_role[static_cast<std::size_t>(r)] < 0) {
        missing += missing.empty() ? "" : ", ";
        missing += kRoleNames[static_cast<std::size_t>(r)];
      }
    }
  }
  for (std::size_t e = 0; e < extra_columns.size(); ++e) {
    if (col_of_extra[e] < 0) {
      missing += missing.empty() ? "" : ", ";
      missing += extra_columns[e];
    }
  }
  if (!missing.empty()) {
    return fail(line_no_, "missing column(s): " + missing +
                              " (header must name t, ax, ay, az, gx, gy, gz and optionally "
                              "mx, my, mz)");
  }
  has_mag_columns_ = mag_present == 3;
  extra_count_ = extra_columns.size();
  return {};
}

host::Expected<bool> ImuCsvReader::next(ImuCsvRow& row) {
  if (!stream_ || stream_->file == nullptr) {
    return host::Error{StatusCode::kFailedPrecondition, path_ + ": not open"};
  }
  // Skip blank lines.
  do {
    if (!read_line()) {
      if (stream_->read_error) {
        return fail(line_no_, "read error after this line: " + stream_->read_error_text);
      }
      return false;
    }
  } while (trim(line_view_).empty());

  split_commas(line_view_, fields_);
  if (fields_.size() != role_.size()) {
    return fail(line_no_, std::to_string(fields_.size()) + " fields, but the header has " +
                              std::to_string(role_.size()) + " columns");
  }
  row.line = line_no_;
  row.extra.assign(extra_count_, kNaN);
  std::array<double, 10> v{};
  v.fill(kNaN);
  for (std::size_t i = 0; i < fields_.size(); ++i) {
    const int role = role_[i];
    if (role < 0) continue;
    double x = kNaN;
    if (parse_field(fields_[i], x) == FieldParse::kBad) {
      return fail(line_no_, "column '" + names_[i] + "' (field " + std::to_string(i + 1) +
                                "): " + quoted_excerpt(trim(fields_[i])) + " is not a number");
    }
    if (role < kRoleExtraFirst) {
      v[static_cast<std::size_t>(role)] = x;
    } else {
      row.extra[static_cast<std::size_t>(role - kRoleExtraFirst)] = x;
    }
  }
  row.t_s = v[kRoleT];
  row.accel_mps2 = {v[1], v[2], v[3]};
  row.gyro_radps = {v[4], v[5], v[6]};
  row.mag = {v[7], v[8], v[9]};
  bool finite = true;
  for (int r = 0; r < kRoleMagFirst; ++r)
    finite = finite && std::isfinite(v[static_cast<std::size_t>(r)]);
  row.finite = finite;
  const bool mag_finite = std::isfinite(v[7]) && std::isfinite(v[8]) && std::isfinite(v[9]);
  row.has_mag = has_mag_columns_ && mag_finite;

  if (std::isfinite(row.t_s)) {
    if (have_last_t_ && !(row.t_s > last_t_)) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "time %.9g s does not increase (previous row: %.9g s)",
                    row.t_s, last_t_);
      return fail(line_no_, buf);
    }
    last_t_ = row.t_s;
    have_last_t_ = true;
  }
  ++stats_.rows;
  if (!finite) ++stats_.non_finite_rows;
  if (finite && has_mag_columns_ && !mag_finite) ++stats_.mag_missing_rows;
  return true;
}

host::Expected<ImuCsvFile> read_imu_csv(const std::string& path,
                                        const std::vector<std::string>& extra_columns) {
  ImuCsvReader reader;
  if (auto s = reader.open(path, extra_columns); !s) return s.error();
  ImuCsvFile out;
  out.has_mag = reader.file_has_mag();
  ImuCsvRow row;
  while (true) {
    host::Expected<bool> got = reader.next(row);
    if (!got) return got.error();
    if (!*got) break;
    out.rows.push_back(row);
  }
  out.stats = reader.stats();
  return out;
}

// ---------------------------------------------------------------------------------------------
// Writer

void append_number(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  if (std::isinf(v)) {
    out += v > 0 ? "inf" : "-inf";
    return;
  }
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  if (ec != std::errc{}) {
    out += "nan";
    return;
  }
  out.append(buf, ptr);
}

struct ImuCsvWriter::Stream {
  gzFile gz = nullptr;
  std::FILE* plain = nullptr;
  std::string line;
  ~Stream() {
    if (gz != nullptr) gzclose(gz);
    if (plain != nullptr) std::fclose(plain);
  }
};

ImuCsvWriter::ImuCsvWriter() = default;
ImuCsvWriter::~ImuCsvWriter() { (void)close(); }

host::Expected<void> ImuCsvWriter::open(const std::string& path, bool with_mag) {
  path_ = path;
  with_mag_ = with_mag;
  stream_ = std::make_unique<Stream>();
  const bool gz = path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  if (gz) {
    stream_->gz = gzopen(path.c_str(), "wb6");
  } else {
    stream_->plain = std::fopen(path.c_str(), "wb");
  }
  if (stream_->gz == nullptr && stream_->plain == nullptr) {
    stream_.reset();
    return host::Error{StatusCode::kUnavailable, path + ": cannot create: " + std::strerror(errno)};
  }
  stream_->line = with_mag ? "t,ax,ay,az,gx,gy,gz,mx,my,mz\n" : "t,ax,ay,az,gx,gy,gz\n";
  const std::string header = stream_->line;
  stream_->line.clear();
  const bool ok =
      gz ? gzwrite(stream_->gz, header.data(), static_cast<unsigned>(header.size())) ==
               static_cast<int>(header.size())
         : std::fwrite(header.data(), 1, header.size(), stream_->plain) == header.size();
  if (!ok) return host::Error{StatusCode::kUnavailable, path + ": write failed"};
  return {};
}

host::Expected<void> ImuCsvWriter::write(const ImuCsvRow& row) {
  if (!stream_) return host::Error{StatusCode::kFailedPrecondition, path_ + ": not open"};
  std::string& l = stream_->line;
  l.clear();
  append_number(l, row.t_s);
  for (double x : row.accel_mps2) {
    l += ',';
    append_number(l, x);
  }
  for (double x : row.gyro_radps) {
    l += ',';
    append_number(l, x);
  }
  if (with_mag_) {
    for (double x : row.mag) {
      l += ',';
      append_number(l, row.has_mag ? x : kNaN);
    }
  }
  l += '\n';
  const bool ok = stream_->gz != nullptr
                      ? gzwrite(stream_->gz, l.data(), static_cast<unsigned>(l.size())) ==
                            static_cast<int>(l.size())
                      : std::fwrite(l.data(), 1, l.size(), stream_->plain) == l.size();
  if (!ok) return host::Error{StatusCode::kUnavailable, path_ + ": write failed"};
  return {};
}

host::Expected<void> ImuCsvWriter::close() {
  if (!stream_) return {};
  bool ok = true;
  if (stream_->gz != nullptr) {
    ok = gzclose(stream_->gz) == Z_OK;
    stream_->gz = nullptr;
  }
  if (stream_->plain != nullptr) {
    ok = std::fclose(stream_->plain) == 0;
    stream_->plain = nullptr;
  }
  stream_.reset();
  if (!ok) return host::Error{StatusCode::kUnavailable, path_ + ": close failed"};
  return {};
}

}  // namespace ahrs::eval
