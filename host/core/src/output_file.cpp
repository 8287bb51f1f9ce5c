// OutputFile and check_distinct_files() (see output_file.hpp).
#include "ahrs/host/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>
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

std::atomic<int (*)(int)> g_fsync{nullptr};
std::atomic<double> g_interval_s{-1.0};

/// fsync that is not an error for what cannot be synced (a device, a pipe: EINVAL; a read-only
/// file system); -1 with errno set otherwise.
int sync_fd(int (*fsync_fn)(int), int fd) {
  if (fsync_fn(fd) == 0 || errno == EINVAL || errno == EROFS) return 0;
  return -1;
}

}  // namespace

namespace testing {
void set_live_sync(int (*fsync_fn)(int), double interval_s) {
  g_fsync = fsync_fn;
  g_interval_s = interval_s;
}
}  // namespace testing

/// One thread per kLive file: fsyncs the descriptor when asked, one fsync at a time; the first
/// failure's errno is kept for the writer.
struct OutputFile::SyncThread {
  SyncThread(int fd, int (*fsync_fn)(int))
      : fd_(fd), fsync_(fsync_fn), thread_([this] { run(); }) {}
  ~SyncThread() { stop(); }
  SyncThread(const SyncThread&) = delete;
  SyncThread& operator=(const SyncThread&) = delete;

  /// Asks for an fsync unless one is asked for or under way; never waits for the disk.
  void request() {
    const std::lock_guard<std::mutex> lock(m_);
    if (wanted_ || busy_) return;
    wanted_ = true;
    cv_.notify_one();
  }
  /// errno of the first failed fsync, 0 while none failed.
  [[nodiscard]] int error() const { return error_.load(); }
  void stop() {
    {
      const std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
      cv_.notify_one();
    }
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run() {
    std::unique_lock<std::mutex> lock(m_);
    for (;;) {
      cv_.wait(lock, [this] { return wanted_ || stop_; });
      if (stop_) return;
      wanted_ = false;
      busy_ = true;
      lock.unlock();
      const int rc = sync_fd(fsync_, fd_);
      const int e = errno;
      lock.lock();
      busy_ = false;
      if (rc != 0 && error_.load() == 0) error_ = e;
    }
  }

  const int fd_;
  int (*const fsync_)(int);
  std::mutex m_;
  std::condition_variable cv_;
  bool wanted_ = false, busy_ = false, stop_ = false;
  std::atomic<int> error_{0};
  std::thread thread_;  // last: starts once the members above exist
};

OutputFile::OutputFile() = default;
OutputFile::~OutputFile() { abandon(); }

bool OutputFile::stop_sync_thread() {
  if (!sync_) return true;
  sync_->stop();
  const int e = sync_->error();
  sync_.reset();
  if (e == 0) return true;
  errno = e;
  return false;
}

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
  fsync_ = g_fsync.load() != nullptr ? g_fsync.load() : &::fsync;
  sync_interval_s_ = g_interval_s.load() >= 0.0 ? g_interval_s.load() : kLiveSyncInterval_s;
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
  if (mode == WriteMode::kLive) sync_ = std::make_unique<SyncThread>(fd, fsync_);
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
  if (sync_fd(fsync_, ::fileno(f_)) != 0) return fail(StatusCode::kDataLoss, "write failed");
  return {};
}

Expected<void> OutputFile::flush() {
  if (f_ == nullptr) return Error::at(StatusCode::kFailedPrecondition, path_, 0, "", "not open");
  if (std::fflush(f_) != 0) return fail(StatusCode::kDataLoss, "write failed");
  if (!sync_) return {};
  if (const int e = sync_->error(); e != 0) {
    errno = e;
    return fail(StatusCode::kDataLoss, "write failed");
  }
  const double since_s = static_cast<double>(monotonic_us() - last_sync_us_) * 1e-6;
  if (since_s >= sync_interval_s_) {
    last_sync_us_ = monotonic_us();
    sync_->request();
  }
  return {};
}

Expected<void> OutputFile::commit() {
  if (f_ == nullptr) return {};
  if (std::fflush(f_) != 0) return fail(StatusCode::kDataLoss, "write failed");
  if (!stop_sync_thread()) return fail(StatusCode::kDataLoss, "write failed");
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
  (void)stop_sync_thread();  // before the descriptor closes; its error is moot now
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
