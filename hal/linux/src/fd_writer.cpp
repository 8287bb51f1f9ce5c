#include "ahrs/hal/posix/fd_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace ahrs::hal::posix {

FdWriter::FdWriter(int fd, bool blocking, bool owned)
    : fd_(fd), blocking_(blocking), owned_(owned) {
  if (fd_ >= 0) {
    const int fl = ::fcntl(fd_, F_GETFL);
    original_flags_ = fl;
    if (fl >= 0) ::fcntl(fd_, F_SETFL, blocking_ ? (fl & ~O_NONBLOCK) : (fl | O_NONBLOCK));
  }
}

FdWriter::~FdWriter() {
  if (fd_ < 0) return;
  if (owned_) {
    ::close(fd_);
  } else if (original_flags_ >= 0) {
    ::fcntl(fd_, F_SETFL, original_flags_);
  }
}

Status FdWriter::open_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int e = errno;
    error_ = path + ": " + std::strerror(e);
    if (e == ENOENT || e == ENOTDIR) return StatusCode::kNotFound;
    if (e == EACCES || e == EPERM || e == EROFS) return StatusCode::kFailedPrecondition;
    return StatusCode::kUnavailable;
  }
  if (owned_ && fd_ >= 0) ::close(fd_);
  fd_ = fd;
  owned_ = true;
  blocking_ = true;
  return Status::Ok();
}

Result<std::size_t> FdWriter::DoWrite(std::span<const std::byte> data) {
  if (fd_ < 0) return StatusCode::kFailedPrecondition;
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + done, data.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;  // non-blocking: full
    const int e = n < 0 ? errno : EIO;
    error_ = std::string("write failed: ") + std::strerror(e);
    if (e == EPIPE || e == EIO || e == ENXIO || e == ENODEV || e == ECONNRESET) {
      return StatusCode::kUnavailable;
    }
    return StatusCode::kInternal;
  }
  return done;
}

std::size_t FdWriter::DoWriteSpace() const {
  // Files and blocking pipes take everything; a non-blocking fd takes "some": report a pipe's
  // default capacity, write() tells the truth.
  return blocking_ ? static_cast<std::size_t>(1) << 30 : 4096;
}

}  // namespace ahrs::hal::posix
