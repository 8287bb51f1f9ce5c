// A ByteWriter on a file descriptor: a regular file, stdout, a pipe or a socket.
//
// Blocking mode (files, or pipes whose reader sets the pace): write() hands over everything or
// fails. Non-blocking mode (a real-time producer must not wait): write() hands over what the
// kernel takes now. A reader that went away (EPIPE; SIGPIPE must be ignored by the program)
// and EIO are kUnavailable.
#pragma once

#include <cstddef>
#include <string>

#include "ahrs/hal/byte_stream.hpp"
#include "ahrs/status.hpp"

namespace ahrs::hal::posix {

class FdWriter final : public ByteWriter {
 public:
  FdWriter() = default;
  /// Wraps `fd` (not owned unless `owned`); sets O_NONBLOCK as `blocking` asks and restores the
  /// fd's flags on destruction (a shared terminal must not stay non-blocking).
  FdWriter(int fd, bool blocking, bool owned = false);
  ~FdWriter() override;
  FdWriter(const FdWriter&) = delete;
  FdWriter& operator=(const FdWriter&) = delete;

  /// Creates or truncates `path` for writing (blocking). kNotFound / kFailedPrecondition
  /// (permission) / kUnavailable; error_text() says which.
  Status open_file(const std::string& path);

  [[nodiscard]] int fd() const { return fd_; }
  [[nodiscard]] const std::string& error_text() const { return error_; }

 private:
  Result<std::size_t> DoWrite(std::span<const std::byte> data) override;
  [[nodiscard]] std::size_t DoWriteSpace() const override;

  int fd_ = -1;
  int original_flags_ = -1;  // restored on destruction when the fd is not owned (e.g. stdout)
  bool blocking_ = true;
  bool owned_ = false;
  std::string error_;
};

}  // namespace ahrs::hal::posix
