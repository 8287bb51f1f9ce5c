// OutputFile and check_distinct_files() (see output_file.hpp).
#include "ahrs/host/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <system_error>
#include <vector>

namespace ahrs::host {
namespace {

std::int64_t monotonic_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

std::string reason() { return std::strerror(errno); }

/// "DIR/.NAME.tmp-PID-N" beside `target`.
std::string temp_name_beside(const std::string& target) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(target);
  const std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                           "-" + std::to_string(counter++);
  return (p.parent_path() / name).string();
}

}  // namespace

OutputFile::~OutputFile() { abandon(); }

std::string OutputFile::display_name() const { return is_stdout_ ? "stdout" : path_; }

Expected<void> OutputFile::fail(StatusCode code, std::string_view what) {
  const std::string why = std::string(what) + ": " + reason();
  abandon();
  return Error::at(code, display_name(), 0, "", why);
}

Expected<void> OutputFile::open(const std::string& path, WriteMode mode) {
  abandon();
  path_ = path;
  mode_ = mode;
  is_stdout_ = path == "-";
  temp_.clear();
  last_sync_us_ = monotonic_us();
  if (is_stdout_) {
    f_ = stdout;
    return {};
  }
  target_ = path;
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  int fd = -1;
  if (mode == WriteMode::kReplace && (!exists || S_ISREG(st.st_mode))) {
    std::error_code ec;
    if (exists) target_ = std::filesystem::canonical(path, ec).string();
    if (ec) target_ = path;
    for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
      temp_ = temp_name_beside(target_);
      fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd < 0 && errno != EEXIST) break;
    }
    if (fd >= 0 && exists) (void)::fchmod(fd, st.st_mode & 07777);
  } else {
    fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  }
  if (fd < 0) {
    temp_.clear();
    return fail(StatusCode::kUnavailable, "cannot create");
  }
  f_ = ::fdopen(fd, "wb");
  if (f_ == nullptr) {
    ::close(fd);
    return fail(StatusCode::kUnavailable, "cannot create");
  }
  std::setvbuf(f_, nullptr, _IOFBF, 1 << 16);
  return {};
}

Expected<void> OutputFile::write(std::string_view bytes) {
  if (f_ == nullptr) return Error::at(StatusCode::kFailedPrecondition, path_, 0, "", "not open");
  if (std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size()) {
    return fail(StatusCode::kDataLoss, "write failed");
  }
  return {};
}

Expected<void> OutputFile::sync_now() {
  last_sync_us_ = monotonic_us();
  if (is_stdout_) return {};
  // EINVAL: a device or pipe that cannot be synced; nothing is lost by that.
  if (::fsync(::fileno(f_)) != 0 && errno != EINVAL && errno != EROFS) {
    return fail(StatusCode::kDataLoss, "write failed");
  }
  return {};
}

Expected<void> OutputFile::flush() {
  if (f_ == nullptr) return Error::at(StatusCode::kFailedPrecondition, path_, 0, "", "not open");
  if (std::fflush(f_) != 0) return fail(StatusCode::kDataLoss, "write failed");
  const double since_s = static_cast<double>(monotonic_us() - last_sync_us_) * 1e-6;
  if (mode_ == WriteMode::kLive && since_s >= kLiveSyncInterval_s) return sync_now();
  return {};
}

Expected<void> OutputFile::commit() {
  if (f_ == nullptr) return {};
  if (std::fflush(f_) != 0) return fail(StatusCode::kDataLoss, "write failed");
  if (auto s = sync_now(); !s) return s;
  if (is_stdout_) {
    f_ = nullptr;
    return {};
  }
  std::FILE* f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) {
    const int e = errno;
    if (!temp_.empty()) ::unlink(temp_.c_str());
    temp_.clear();
    errno = e;
    return Error::at(StatusCode::kDataLoss, display_name(), 0, "",
                     std::string("write failed: ") + reason());
  }
  if (temp_.empty()) return {};
  if (::rename(temp_.c_str(), target_.c_str()) != 0) {
    const std::string why = "cannot rename " + temp_ + " onto it: " + reason();
    ::unlink(temp_.c_str());
    temp_.clear();
    return Error::at(StatusCode::kUnavailable, display_name(), 0, "", why);
  }
  temp_.clear();
  return {};
}

void OutputFile::abandon() {
  if (f_ != nullptr) {
    if (is_stdout_) {
      std::fflush(f_);
    } else {
      std::fclose(f_);
    }
    f_ = nullptr;
  }
  if (!temp_.empty()) {
    ::unlink(temp_.c_str());
    temp_.clear();
  }
}

// ---------------------------------------------------------------------------------------------

namespace {

/// What makes two paths the same file; nullopt for what cannot be lost (a terminal, /dev/null).
struct FileIdentity {
  dev_t dev = 0;
  ino_t ino = 0;
  std::string resolved;  ///< for a file still to be created ("" when it exists)
  bool operator==(const FileIdentity& o) const {
    return dev == o.dev && ino == o.ino && resolved == o.resolved;
  }
};

std::optional<FileIdentity> identity_of(const FileUse& u) {
  struct stat st {};
  int rc = 0;
  if (u.path == "-") {
    rc = ::fstat(u.output ? STDOUT_FILENO : STDIN_FILENO, &st);
  } else {
    rc = ::stat(u.path.c_str(), &st);
  }
  if (rc == 0) {
    if (S_ISCHR(st.st_mode)) return std::nullopt;
    return FileIdentity{st.st_dev, st.st_ino, ""};
  }
  if (u.path == "-") return std::nullopt;
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::absolute(u.path, ec);
  std::filesystem::path dir = std::filesystem::weakly_canonical(p.parent_path(), ec);
  if (ec) dir = p.parent_path().lexically_normal();
  return FileIdentity{0, 0, (dir / p.filename()).string()};
}

}  // namespace

Expected<void> check_distinct_files(std::span<const FileUse> uses) {
  std::vector<std::optional<FileIdentity>> ids;
  ids.reserve(uses.size());
  for (const FileUse& u : uses) ids.push_back(u.path.empty() ? std::nullopt : identity_of(u));
  for (std::size_t i = 0; i < uses.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (!ids[i] || !ids[j] || !(*ids[i] == *ids[j])) continue;
      if (!uses[i].output && !uses[j].output) continue;
      const FileUse& out = uses[i].output ? uses[i] : uses[j];
      const FileUse& other = uses[i].output ? uses[j] : uses[i];
      return Error{out.what + " " + out.path + ": is the same file as " + other.what + " " +
                   other.path + " (refusing to overwrite it)"};
    }
  }
  return {};
}

}  // namespace ahrs::host
