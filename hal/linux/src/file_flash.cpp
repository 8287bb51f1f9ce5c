#include "ahrs/hal/posix/file_flash.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace ahrs::hal::posix {

Status FileFlash::open(const std::string& path) {
  path_ = path;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno != ENOENT) {
      error_ = path + ": " + std::strerror(errno);
      return StatusCode::kUnavailable;
    }
    std::fill(mem_.begin(), mem_.end(), kFlashErased);
    return persist();
  }
  struct stat st {};
  ::fstat(fd, &st);
  if (static_cast<std::size_t>(st.st_size) != mem_.size()) {
    ::close(fd);
    error_ = path + ": size " + std::to_string(st.st_size) + " is not the page size " +
             std::to_string(mem_.size());
    return StatusCode::kInvalidArgument;
  }
  std::size_t got = 0;
  while (got < mem_.size()) {
    const ssize_t n = ::read(fd, mem_.data() + got, mem_.size() - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (got != mem_.size()) {
    error_ = path + ": short read";
    return StatusCode::kDataLoss;
  }
  return Status::Ok();
}

Status FileFlash::persist() {
  if (path_.empty()) return Status::Ok();  // RAM only
  const std::string tmp = path_ + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    error_ = tmp + ": " + std::strerror(errno);
    return StatusCode::kUnavailable;
  }
  std::size_t put = 0;
  while (put < mem_.size()) {
    const ssize_t n = ::write(fd, mem_.data() + put, mem_.size() - put);
    if (n <= 0) break;
    put += static_cast<std::size_t>(n);
  }
  const bool ok = put == mem_.size() && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || ::rename(tmp.c_str(), path_.c_str()) != 0) {
    error_ = path_ + ": write failed";
    return StatusCode::kDataLoss;
  }
  return Status::Ok();
}

Status FileFlash::DoRead(std::size_t offset, std::span<std::byte> out) const {
  std::copy_n(mem_.begin() + static_cast<std::ptrdiff_t>(offset), out.size(), out.begin());
  return Status::Ok();
}

Status FileFlash::DoErase() {
  std::fill(mem_.begin(), mem_.end(), kFlashErased);
  return persist();
}

Status FileFlash::DoProgram(std::size_t offset, std::span<const std::byte> data) {
  for (std::size_t i = 0; i < data.size(); ++i) mem_[offset + i] &= data[i];
  return persist();
}

}  // namespace ahrs::hal::posix
