// Recorded logs as a frame source: ahrs raw log, candump -l log, plain bytes (see source.hpp).
#include <sys/stat.h>
#include <time.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "ahrs/hal/posix/monotonic_clock.hpp"
#include "ahrs/io/candump_log.hpp"
#include "ahrs/io/raw_log.hpp"
#include "ahrs/io/source.hpp"

namespace ahrs::io {
namespace {

void sleep_us(std::int64_t us) {
  if (us <= 0) return;
  timespec ts{static_cast<time_t>(us / 1000000), static_cast<long>((us % 1000000) * 1000)};
  while (nanosleep(&ts, &ts) != 0) {
  }
}

constexpr std::size_t kReadBlock = 1 << 20;
constexpr std::size_t kMaxLine = 1 << 20;  // longer "lines" are malformed (raw logs split at 4k)

class LogSource final : public FrameSource {
 public:
  ~LogSource() override {
    if (gz_ != nullptr) gzclose(gz_);
  }

  host::Expected<void> open(const std::string& path, const LogOptions& options) {
    path_ = path;
    options_ = options;
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
      return host::Error{StatusCode::kNotFound, path + ": cannot open: " + std::strerror(errno)};
    }
    if (S_ISDIR(st.st_mode)) return host::Error{path + ": is a directory"};
    file_size_ = static_cast<double>(st.st_size);
    gz_ = gzopen(path.c_str(), "rb");
    if (gz_ == nullptr) {
      return host::Error{StatusCode::kNotFound, path + ": cannot open: " + std::strerror(errno)};
    }
    gzbuffer(gz_, 256 * 1024);
    if (!fill()) return read_error();
    const std::string_view head(buf_.data() + pos_, end_ - pos_);
    if (options.format.empty()) {
      kind_ = detect_log_format(head);
    } else if (options.format == "raw") {
      kind_ = SourceKind::kRawLog;
    } else if (options.format == "candump") {
      kind_ = SourceKind::kCandumpLog;
    } else if (options.format == "plain") {
      kind_ = SourceKind::kPlainBytes;
    } else {
      return host::Error{"--input-format: unknown format '" + options.format +
                         "' (valid: raw, candump, plain)"};
    }
    return {};
  }

  host::Expected<void> poll(ChunkHandler& handler, std::uint32_t timeout_ms) override {
    if (eof_ && pos_ >= end_) return end_of_input();
    const std::int64_t budget_end =
        hal::posix::monotonic_now_us() + static_cast<std::int64_t>(timeout_ms) * 1000;
    if (kind_ == SourceKind::kPlainBytes) {
      // Plain bytes have no times: deliver blocks, time 0 (no arrival-time information).
      if (pos_ >= end_ && !fill()) return read_error();
      if (pos_ >= end_) return end_of_input();
      handler.on_bytes(0, std::span<const char>(buf_.data() + pos_, end_ - pos_));
      consumed_ += end_ - pos_;
      pos_ = end_;
      return {};
    }
    for (int lines = 0; lines < 8192; ++lines) {
      std::string_view line;
      if (!next_line(line)) return read_failed_ ? read_error() : end_of_input();
      ++line_no_;
      if (line.empty() || line.front() == '#') {
        if (kind_ == SourceKind::kRawLog && line.substr(0, kLinkDownTag.size()) == kLinkDownTag) {
          const std::string_view rest = line.substr(kLinkDownTag.size());
          const std::size_t sp = rest.find(' ');
          std::int64_t t = 0;
          if (parse_time_us(rest.substr(0, sp), t)) {
            const std::string text(sp == std::string_view::npos ? std::string_view{}
                                                                : rest.substr(sp + 1));
            consumed_line();
            handler.on_link(false, t, "recorded: " + text);
            continue;
          }
        }
        consumed_line();
        continue;
      }
      std::int64_t t_us = 0;
      bool ok = false;
      if (kind_ == SourceKind::kRawLog) {
        ok = parse_raw_log_line(line, raw_);
        t_us = raw_.t_us;
      } else {
        const CandumpParse p = parse_candump_line(line, can_);
        if (p == CandumpParse::kFd) {
          ++link_.log_fd_frames;
          consumed_line();
          continue;
        }
        ok = p == CandumpParse::kOk;
        t_us = can_.t_us;
      }
      if (!ok) {
        if (link_.log_malformed++ == 0) link_.log_first_bad_line = line_no_;
        consumed_line();
        continue;
      }
      if (options_.realtime) {
        if (!paced_) {
          paced_ = true;
          wall0_us_ = hal::posix::monotonic_now_us();
          log0_us_ = t_us;
        }
        const double speed = options_.speed > 0 ? options_.speed : 1.0;
        const std::int64_t target =
            wall0_us_ + static_cast<std::int64_t>(static_cast<double>(t_us - log0_us_) / speed);
        const std::int64_t now = hal::posix::monotonic_now_us();
        if (target > now) {
          if (target > budget_end) {  // not yet: keep the line for the next poll
            --line_no_;
            sleep_us(budget_end - now);
            return {};
          }
          sleep_us(target - now);
        }
      }
      consumed_line();
      if (kind_ == SourceKind::kRawLog) {
        handler.on_bytes(t_us, raw_.bytes);
      } else {
        if (!options_.candump_interface.empty() && can_.interface != options_.candump_interface) {
          continue;
        }
        handler.on_can(t_us, can_.frame, can_.error_frame, can_.interface);
      }
      if (options_.realtime && hal::posix::monotonic_now_us() >= budget_end) break;
    }
    return {};
  }

  [[nodiscard]] SourceKind kind() const override { return kind_; }
  [[nodiscard]] std::string describe() const override {
    return std::string(to_string(kind_)) + " " + path_;
  }
  [[nodiscard]] double progress() const override {
    if (file_size_ <= 0) return 1.0;
    const double off = static_cast<double>(gzoffset(gz_));
    return std::clamp(off / file_size_, 0.0, 1.0);
  }

 private:
  // A truncated or corrupt compressed log is an error, as in every command (docs/host.md):
  // "LOG:LINE: read error after this line: unexpected end of file (...)".
  [[nodiscard]] host::Error read_error() const {
    const std::string why = read_error_text_ + " (a truncated or corrupt compressed file)";
    if (kind_ == SourceKind::kPlainBytes) {
      return host::Error::at(StatusCode::kDataLoss, path_, 0, "",
                             "read error after " + std::to_string(consumed_) + " bytes: " + why);
    }
    return host::Error::at(StatusCode::kDataLoss, path_, line_no_, "",
                           "read error after this line: " + why);
  }

  // Appends the next block to the buffer. false on a read error.
  bool fill() {
    if (eof_) return true;
    if (pos_ > 0) {  // keep the unconsumed tail at the front
      std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
      end_ -= pos_;
      pos_ = 0;
    }
    if (buf_.size() < end_ + kReadBlock) buf_.resize(end_ + kReadBlock);
    const int n = gzread(gz_, buf_.data() + end_, static_cast<unsigned>(kReadBlock));
    int errnum = Z_OK;
    const char* msg = n <= 0 ? gzerror(gz_, &errnum) : nullptr;
    if (n < 0 || (n == 0 && errnum != Z_OK && errnum != Z_STREAM_END)) {
      read_error_text_ = msg != nullptr ? msg : "read error";  // "unexpected end of file"
      return false;
    }
    if (n == 0) eof_ = true;
    end_ += static_cast<std::size_t>(n);
    return true;
  }

  // The next line (without "\n"); false at the end (read_failed_ set on a read error).
  bool next_line(std::string_view& line) {
    for (;;) {
      const char* start = buf_.data() + pos_;
      const void* nl = std::memchr(start, '\n', end_ - pos_);
      if (nl != nullptr) {
        const auto len = static_cast<std::size_t>(static_cast<const char*>(nl) - start);
        line = std::string_view(start, len);
        line_len_ = len + 1;
        return true;
      }
      if (eof_) {
        if (pos_ >= end_) return false;
        line = std::string_view(start, end_ - pos_);  // last line without "\n" (cut short)
        line_len_ = end_ - pos_;
        return true;
      }
      if (end_ - pos_ > kMaxLine) {  // absurdly long: skip it as malformed
        if (link_.log_malformed++ == 0) link_.log_first_bad_line = line_no_ + 1;
        pos_ = end_;
      }
      if (!fill()) {
        read_failed_ = true;
        return false;
      }
    }
  }

  void consumed_line() {
    pos_ += line_len_;
    consumed_ += line_len_;
    line_len_ = 0;
  }

  std::string path_;
  LogOptions options_;
  gzFile gz_ = nullptr;
  double file_size_ = 0;
  SourceKind kind_ = SourceKind::kPlainBytes;
  std::vector<char> buf_;
  std::size_t pos_ = 0;
  std::size_t end_ = 0;
  std::size_t line_len_ = 0;
  std::uint64_t consumed_ = 0;
  std::uint64_t line_no_ = 0;
  bool eof_ = false;
  bool read_failed_ = false;
  std::string read_error_text_;
  RawLogLine raw_;
  CandumpRecord can_;
  bool paced_ = false;
  std::int64_t wall0_us_ = 0;
  std::int64_t log0_us_ = 0;
};

}  // namespace

SourceKind detect_log_format(std::string_view head) {
  constexpr int kLinesLooked = 64;  // a few lines suffice; a bad first line does not decide
  int raw = 0, candump = 0, looked = 0;
  while (!head.empty() && looked < kLinesLooked) {
    const std::size_t nl = head.find('\n');
    if (nl == std::string_view::npos && head.size() >= kReadBlock) break;  // no line end
    std::string_view line = head.substr(0, nl);
    head = nl == std::string_view::npos ? std::string_view{} : head.substr(nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.substr(0, kRawLogMagic.size()) == kRawLogMagic) return SourceKind::kRawLog;
    if (line.empty() || line.front() == '#') continue;
    ++looked;
    CandumpRecord rec;
    RawLogLine raw_line;
    if (line.front() == '(' && parse_candump_line(line, rec) != CandumpParse::kMalformed) {
      ++candump;
    } else if (parse_raw_log_line(line, raw_line)) {
      ++raw;
    }
  }
  // The lines of one kind must be most of those looked at: a byte capture can hold a line that
  // happens to parse.
  if (candump > 0 && 2 * candump > looked) return SourceKind::kCandumpLog;
  if (raw > 0 && 2 * raw > looked) return SourceKind::kRawLog;
  return SourceKind::kPlainBytes;
}

host::Expected<std::unique_ptr<FrameSource>> open_log_source(const std::string& path,
                                                             const LogOptions& options) {
  auto s = std::make_unique<LogSource>();
  if (auto opened = s->open(path, options); !opened) return opened.error();
  return std::unique_ptr<FrameSource>(std::move(s));
}

}  // namespace ahrs::io
