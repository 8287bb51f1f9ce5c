// termios serial ports and pseudo-terminals (see serial_port.hpp).
#include "ahrs/hal/posix/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <utility>

#include "ahrs/hal/posix/monotonic_clock.hpp"

namespace ahrs::hal::posix {
namespace {

struct BaudEntry {
  std::uint32_t baud;
  speed_t code;
};

constexpr BaudEntry kBauds[] = {
    {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
    {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
    {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
    {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
    {3500000, B3500000}, {4000000, B4000000},
};

bool speed_code(std::uint32_t baud, speed_t* out) {
  for (const auto& e : kBauds) {
    if (e.baud == baud) {
      *out = e.code;
      return true;
    }
  }
  return false;
}

// Errors that mean "the device is gone" (hangup, unplugged, pty master closed).
bool is_gone_errno(int err) {
  return err == EIO || err == ENXIO || err == ENODEV || err == EBADF || err == EPIPE;
}

// Unix98 pty slaves: majors 136..143 (Documentation/admin-guide/devices.txt).
bool is_pty_slave(dev_t rdev) { return major(rdev) >= 136 && major(rdev) <= 143; }

bool same_time(const timespec& a, const timespec& b) {
  return a.tv_sec == b.tv_sec && a.tv_nsec == b.tv_nsec;
}

enum class Wait { kReady, kTimeout, kHangup, kError };

// poll() for `events`, retrying on EINTR with the remaining time.
Wait wait_for(int fd, short events, int timeout_ms, int* err) {
  const std::int64_t deadline = timeout_ms < 0 ? 0 : monotonic_now_ms() + timeout_ms;
  for (;;) {
    pollfd p{fd, events, 0};
    int left = -1;
    if (timeout_ms >= 0) {
      const std::int64_t rem = deadline - monotonic_now_ms();
      left = rem > 0 ? static_cast<int>(rem) : 0;
    }
    const int r = ::poll(&p, 1, left);
    if (r < 0) {
      if (errno == EINTR) continue;
      *err = errno;
      return Wait::kError;
    }
    if (r == 0) return Wait::kTimeout;
    if (p.revents & POLLNVAL) {
      *err = EBADF;
      return Wait::kHangup;
    }
    if (p.revents & events) return Wait::kReady;  // data first: drain before the hangup
    if (p.revents & (POLLHUP | POLLERR)) {
      *err = EIO;
      return Wait::kHangup;
    }
    return Wait::kReady;
  }
}

// Shared read: poll, then read(2) once. A readable tty fd (VMIN = 0) returning 0 bytes is a hangup.
Result<std::size_t> read_fd(int fd, std::span<std::byte> buffer, std::uint32_t timeout_ms,
                            int* err) {
  const int t = timeout_ms > 0x7fffffffu ? 0x7fffffff : static_cast<int>(timeout_ms);
  const Wait w = wait_for(fd, POLLIN, t, err);
  if (w == Wait::kTimeout) return StatusCode::kDeadlineExceeded;
  if (w == Wait::kHangup) return StatusCode::kUnavailable;
  if (w == Wait::kError) return StatusCode::kInternal;
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n > 0) return static_cast<std::size_t>(n);
    if (n == 0) {
      *err = EIO;  // poll() said readable but there is nothing: end of file (hung up)
      return StatusCode::kUnavailable;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return StatusCode::kDeadlineExceeded;
    *err = errno;
    return is_gone_errno(errno) ? StatusCode::kUnavailable : StatusCode::kInternal;
  }
}

// Pushes `tx` to `fd`, waiting up to timeout_ms for room. Returns the bytes still pending.
Result<std::size_t> flush_fd(TxBuffer& tx, int fd, std::uint32_t timeout_ms, int* err) {
  const std::int64_t deadline = monotonic_now_ms() + static_cast<std::int64_t>(timeout_ms);
  for (;;) {
    auto left = tx.drain(fd, err);
    if (!left.ok() || *left == 0) return left;
    const std::int64_t rem = deadline - monotonic_now_ms();
    if (rem <= 0) return left;
    const Wait w = wait_for(fd, POLLOUT, static_cast<int>(rem), err);
    if (w == Wait::kTimeout) return left;
    if (w == Wait::kHangup) return StatusCode::kUnavailable;
    if (w == Wait::kError) return StatusCode::kInternal;
  }
}

std::string errno_text(const std::string& prefix, const char* what, int err) {
  std::string s = prefix;
  s += ": ";
  s += what;
  if (err != 0) {
    s += ": ";
    s += std::strerror(err);
  }
  return s;
}

}  // namespace

bool is_supported_baud(std::uint32_t baud) {
  speed_t c{};
  return speed_code(baud, &c);
}

std::size_t TxBuffer::push(std::span<const std::byte> data) {
  const std::size_t n = data.size() < space() ? data.size() : space();
  for (std::size_t i = 0; i < n; ++i) buf_[(head_ + size_ + i) % kTxBufferBytes] = data[i];
  size_ += n;
  return n;
}

Result<std::size_t> TxBuffer::drain(int fd, int* err) {
  while (size_ > 0) {
    // The contiguous part from head_ (the ring may wrap once).
    const std::size_t chunk = head_ + size_ <= kTxBufferBytes ? size_ : kTxBufferBytes - head_;
    const ssize_t n = ::write(fd, buf_.data() + head_, chunk);
    if (n > 0) {
      head_ = (head_ + static_cast<std::size_t>(n)) % kTxBufferBytes;
      size_ -= static_cast<std::size_t>(n);
      if (size_ == 0) head_ = 0;
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    *err = n < 0 ? errno : EIO;
    return is_gone_errno(*err) ? StatusCode::kUnavailable : StatusCode::kInternal;
  }
  return size_;
}

Status configure_raw(int fd, std::uint32_t baud) {
  speed_t code{};
  if (!speed_code(baud, &code)) return StatusCode::kInvalidArgument;
  termios t{};
  if (::tcgetattr(fd, &t) != 0) return StatusCode::kInvalidArgument;
  ::cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::cfsetispeed(&t, code) != 0 || ::cfsetospeed(&t, code) != 0) {
    return StatusCode::kInvalidArgument;
  }
  if (::tcsetattr(fd, TCSANOW, &t) != 0) return StatusCode::kInvalidArgument;
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// SerialPort

SerialPort::~SerialPort() { close(); }

SerialPort::SerialPort(SerialPort&& other) noexcept
    : tx_(other.tx_),
      fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      options_(other.options_),
      opened_(other.opened_),
      error_(std::move(other.error_)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close();
    tx_ = other.tx_;
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    options_ = other.options_;
    opened_ = other.opened_;
    error_ = std::move(other.error_);
  }
  return *this;
}

Status SerialPort::fail(StatusCode code, const char* what, int err) {
  error_ = errno_text(path_, what, err);
  return code;
}

void SerialPort::io_failed(StatusCode code, const char* what, int err) {
  error_ = errno_text(path_, what, err);
  if (code == StatusCode::kUnavailable) opened_.gone = true;
}

Status SerialPort::open(const std::string& path, const SerialOptions& options) {
  close();
  path_ = path;
  options_ = options;
  opened_ = {};
  error_.clear();
  speed_t code{};
  if (!speed_code(options.baud, &code)) {
    error_ = path + ": unsupported baud rate " + std::to_string(options.baud);
    return StatusCode::kInvalidArgument;
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT || e == ENOTDIR) return fail(StatusCode::kNotFound, "no such device", 0);
    if (e == EACCES || e == EPERM) {
      return fail(StatusCode::kFailedPrecondition,
                  "permission denied (is the user in the 'dialout' group?)", e);
    }
    if (e == EBUSY) return fail(StatusCode::kUnavailable, "busy (opened exclusively elsewhere)", 0);
    return fail(StatusCode::kUnavailable, "cannot open", e);
  }
  fd_ = fd;
  if (!::isatty(fd)) {
    const int e = errno;
    close();
    return fail(StatusCode::kInvalidArgument, "not a terminal device", e);
  }
  if (options.exclusive) {
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      close();
      if (e == EWOULDBLOCK) {
        return fail(StatusCode::kUnavailable, "busy (locked by another program)", 0);
      }
      return fail(StatusCode::kUnavailable, "flock failed", e);
    }
    if (::ioctl(fd, TIOCEXCL) != 0) {
      const int e = errno;
      close();
      return fail(StatusCode::kUnavailable, "TIOCEXCL failed", e);
    }
  }
  if (!configure_raw(fd, options.baud).ok()) {
    const int e = errno;
    close();
    return fail(is_gone_errno(e) ? StatusCode::kUnavailable : StatusCode::kInvalidArgument,
                "cannot configure termios", e);
  }
  if (options.flush_input) ::tcflush(fd, TCIFLUSH);
  struct stat st {};
  if (::fstat(fd, &st) == 0) {
    opened_.known = true;
    opened_.rdev = st.st_rdev;
    opened_.ino = st.st_ino;
    opened_.ctime = st.st_ctim;
    struct stat ln {};
    if (::lstat(path.c_str(), &ln) == 0 && S_ISLNK(ln.st_mode)) {
      opened_.via_link = true;
      opened_.link_ino = ln.st_ino;
      opened_.link_ctime = ln.st_ctim;
    }
  }
  return Status::Ok();
}

Status SerialPort::reopen() {
  const Identity before = opened_;
  struct stat st {};
  if (before.known && is_pty_slave(before.rdev) && ::stat(path_.c_str(), &st) == 0 &&
      st.st_rdev == before.rdev && (before.gone || !same_time(st.st_ctim, before.ctime))) {
    // The same pty number, but a new pty. Only a symlink remade since leads there on purpose.
    struct stat ln {};
    const bool link_remade =
        before.via_link && ::lstat(path_.c_str(), &ln) == 0 && S_ISLNK(ln.st_mode) &&
        (ln.st_ino != before.link_ino || !same_time(ln.st_ctim, before.link_ctime));
    if (!link_remade) {
      close();
      error_ = path_ +
               ": the pty it led to was closed by its master and its number now belongs to "
               "another program's pty; not opening that (a restarted simulated board keeps a "
               "stable name with ahrs-board-sim --link PATH)";
      return StatusCode::kUnavailable;
    }
  }
  const Status s = open(std::string(path_), options_);
  if (!s.ok()) opened_ = before;  // keep judging later attempts against the device we had
  return s;
}

void SerialPort::close() {
  tx_.clear();
  if (fd_ >= 0) {
    ::ioctl(fd_, TIOCNXCL);
    ::close(fd_);  // releases the flock too
    fd_ = -1;
  }
}

bool SerialPort::path_still_valid() const {
  if (fd_ < 0) return false;
  struct stat st {};
  if (::stat(path_.c_str(), &st) != 0) return false;
  if (st.st_rdev != opened_.rdev || st.st_ino != opened_.ino) return false;
  return !is_pty_slave(st.st_rdev) || same_time(st.st_ctim, opened_.ctime);
}

Result<std::size_t> SerialPort::DoRead(std::span<std::byte> out, std::uint32_t timeout_ms) {
  if (fd_ < 0) {
    error_ = path_ + ": not open";
    return StatusCode::kFailedPrecondition;
  }
  int err = 0;
  auto r = read_fd(fd_, out, timeout_ms, &err);
  if (r.ok()) return r;
  if (r.status().code() == StatusCode::kDeadlineExceeded) {
    // Quiet line: make sure the device is still the one we opened (unplugged adapters can leave
    // an fd that never wakes up; a udev symlink may now point at a new device).
    if (timeout_ms != 0 && !path_still_valid()) {
      error_ = path_ + ": device disappeared (path gone or replaced)";
      opened_.gone = true;
      return StatusCode::kUnavailable;
    }
    return r;
  }
  io_failed(r.status().code(),
            r.status().code() == StatusCode::kUnavailable ? "device disappeared" : "read failed",
            err);
  return r;
}

Result<std::size_t> SerialPort::DoWrite(std::span<const std::byte> data) {
  if (fd_ < 0) {
    error_ = path_ + ": not open";
    return StatusCode::kFailedPrecondition;
  }
  const std::size_t n = tx_.push(data);
  int err = 0;
  auto left = tx_.drain(fd_, &err);
  if (!left.ok()) {
    io_failed(left.status().code(), "write failed (device disappeared?)", err);
    return left.status();
  }
  return n;
}

Result<std::size_t> SerialPort::flush(std::uint32_t timeout_ms) {
  if (fd_ < 0) return StatusCode::kFailedPrecondition;
  int err = 0;
  auto r = flush_fd(tx_, fd_, timeout_ms, &err);
  if (!r.ok()) io_failed(r.status().code(), "write failed (device disappeared?)", err);
  return r;
}

// ---------------------------------------------------------------------------------------------
// PtyMaster

PtyMaster::~PtyMaster() { close(); }

PtyMaster::PtyMaster(PtyMaster&& other) noexcept
    : tx_(other.tx_),
      master_fd_(std::exchange(other.master_fd_, -1)),
      slave_fd_(std::exchange(other.slave_fd_, -1)),
      slave_path_(std::move(other.slave_path_)),
      error_(std::move(other.error_)) {}

PtyMaster& PtyMaster::operator=(PtyMaster&& other) noexcept {
  if (this != &other) {
    close();
    tx_ = other.tx_;
    master_fd_ = std::exchange(other.master_fd_, -1);
    slave_fd_ = std::exchange(other.slave_fd_, -1);
    slave_path_ = std::move(other.slave_path_);
    error_ = std::move(other.error_);
  }
  return *this;
}

Status PtyMaster::fail(StatusCode code, const char* what, int err) {
  error_ = errno_text("pty", what, err);
  close();
  return code;
}

Status PtyMaster::open(bool hold_slave_open) {
  close();
  error_.clear();
  master_fd_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_fd_ < 0) return fail(StatusCode::kUnavailable, "posix_openpt failed", errno);
  if (::grantpt(master_fd_) != 0) return fail(StatusCode::kUnavailable, "grantpt failed", errno);
  if (::unlockpt(master_fd_) != 0) return fail(StatusCode::kUnavailable, "unlockpt failed", errno);
  char name[128] = {};
  if (::ptsname_r(master_fd_, name, sizeof name) != 0) {
    return fail(StatusCode::kUnavailable, "ptsname failed", errno);
  }
  slave_path_ = name;
  // Termios requests on the master act on the slave's line discipline (Linux pty driver).
  if (!configure_raw(master_fd_, 115200).ok()) {
    return fail(StatusCode::kUnavailable, "cannot set raw mode", errno);
  }
  const int fl = ::fcntl(master_fd_, F_GETFL);
  if (fl < 0 || ::fcntl(master_fd_, F_SETFL, fl | O_NONBLOCK) != 0) {
    return fail(StatusCode::kUnavailable, "cannot set O_NONBLOCK", errno);
  }
  if (hold_slave_open) {
    slave_fd_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (slave_fd_ < 0) return fail(StatusCode::kUnavailable, "cannot open the slave", errno);
  }
  return Status::Ok();
}

void PtyMaster::close() {
  tx_.clear();
  if (slave_fd_ >= 0) ::close(slave_fd_);
  if (master_fd_ >= 0) ::close(master_fd_);
  slave_fd_ = -1;
  master_fd_ = -1;
}

Result<std::size_t> PtyMaster::DoRead(std::span<std::byte> out, std::uint32_t timeout_ms) {
  if (master_fd_ < 0) return StatusCode::kFailedPrecondition;
  int err = 0;
  auto r = read_fd(master_fd_, out, timeout_ms, &err);
  if (!r.ok() && r.status().code() != StatusCode::kDeadlineExceeded) {
    error_ = errno_text(slave_path_, "pty read failed", err);
  }
  return r;
}

Result<std::size_t> PtyMaster::DoWrite(std::span<const std::byte> data) {
  if (master_fd_ < 0) return StatusCode::kFailedPrecondition;
  const std::size_t n = tx_.push(data);
  int err = 0;
  auto left = tx_.drain(master_fd_, &err);
  if (!left.ok()) {
    error_ = errno_text(slave_path_, "pty write failed", err);
    return left.status();
  }
  return n;
}

Result<std::size_t> PtyMaster::flush(std::uint32_t timeout_ms) {
  if (master_fd_ < 0) return StatusCode::kFailedPrecondition;
  int err = 0;
  auto r = flush_fd(tx_, master_fd_, timeout_ms, &err);
  if (!r.ok()) error_ = errno_text(slave_path_, "pty write failed", err);
  return r;
}

}  // namespace ahrs::hal::posix
