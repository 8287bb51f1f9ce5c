// Real serial ports on Linux: termios raw mode, exclusive open, reads and writes with timeouts,
// and pseudo-terminal pairs (the simulated board's "UART" and the tests' cable).
//
//   ahrs::hal::posix::SerialPort port;
//   if (auto s = port.open("/dev/ttyUSB0", {.baud = 460800}); !s.ok())
//     fprintf(stderr, "%s\n", port.error_text().c_str());
//   std::array<std::byte, 256> buf;
//   auto n = port.read(buf, 100);   // >= 1 bytes; kDeadlineExceeded: nothing in 100 ms;
//                                   // kUnavailable: the device is gone (close, re-open later)
//
// Writing follows hal::ByteWriter: never blocks. Bytes go to the kernel's TX queue; what does not
// fit right now waits in a user-space TX buffer (kTxBufferBytes) and goes out on the next write()
// or flush(). write_space() is the free room in that buffer, so a caller that checks it before
// writing a frame never tears a frame (the board's "drop whole frames when full" rule).
//
// What "raw" means here (termios(3) cfmakeraw plus): 8 data bits, no parity, 1 stop bit, no
// hardware or software flow control, CLOCAL (ignore modem lines), no echo, no CR/NL translation,
// VMIN = VTIME = 0 with O_NONBLOCK; waiting is done with poll(2) so every wait is bounded.
//
// Exclusive open: TIOCEXCL (further open(2) of the tty fail with EBUSY, except for root) and a
// non-blocking flock(LOCK_EX), so two cooperating programs (also root ones that use flock, like
// minicom/picocom lock files do not) never read the same port.
//
// Device disappearance (a USB-serial adapter unplugged, the pty master closed): poll reports
// POLLHUP/POLLERR, read(2) fails with EIO/ENXIO or returns end-of-file on a readable fd, or the
// path no longer names the device that was opened (gone, or a udev symlink such as
// /dev/serial/by-id/... now points elsewhere). All of these are reported as
// StatusCode::kUnavailable; the caller closes the port and re-opens the path later with reopen()
// (the host's frame source does that with back-off).
//
// A pty is not a device that comes back: it ends with its master, and the kernel gives its number
// to the next pty created anywhere on the machine. reopen() therefore refuses a path that still
// leads to the same /dev/pts/N once that pty was reported gone, or when it is a different pty
// (the devpts inode's change time is set when the pty is created; its clock is coarse, so a gone
// pty is never trusted to be the same one), unless the path is a symlink that was remade since (a
// restarted `ahrs-board-sim --link PATH`). Without that, a host left running after its
// simulated board stopped would open, lock and drain some other program's terminal.
#pragma once

#include <sys/types.h>
#include <time.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "ahrs/hal/byte_stream.hpp"
#include "ahrs/status.hpp"

namespace ahrs::hal::posix {

/// Baud rates the port accepts (those of termios' Bxxx constants from 9600 to 4000000). The
/// board uses 115200 (default), 230400, 460800 and 921600.
bool is_supported_baud(std::uint32_t baud);

/// Puts an open terminal fd in raw 8N1 mode at `baud` (no flow control, CLOCAL, CREAD).
Status configure_raw(int fd, std::uint32_t baud);

/// Size of the user-space TX buffer of SerialPort and PtyMaster.
inline constexpr std::size_t kTxBufferBytes = 4096;

/// Fixed-capacity FIFO of bytes waiting for the kernel (no allocation after construction).
class TxBuffer {
 public:
  [[nodiscard]] std::size_t pending() const { return size_; }
  [[nodiscard]] std::size_t space() const { return kTxBufferBytes - size_; }
  /// Appends as much of `data` as fits; returns the count.
  std::size_t push(std::span<const std::byte> data);
  /// Hands pending bytes to non-blocking `fd` with write(2). Returns the bytes still pending or
  /// kUnavailable (device gone, errno in *err).
  Result<std::size_t> drain(int fd, int* err);
  void clear() { head_ = size_ = 0; }

 private:
  std::array<std::byte, kTxBufferBytes> buf_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

/// Options of SerialPort::open().
struct SerialOptions {
  std::uint32_t baud = 115200;  ///< bits per second, see is_supported_baud()
  bool exclusive = true;        ///< TIOCEXCL + flock(LOCK_EX | LOCK_NB)
  bool flush_input = true;      ///< discard bytes received before open (stale data)
};

/// A serial port (a tty device: /dev/ttyUSB*, /dev/ttyACM*, /dev/ttyS*, a pty slave) in raw
/// mode. Move-only; closes on destruction. Not thread-safe (one reader, one writer thread is
/// fine: read and write use different directions of the same fd).
class SerialPort : public hal::ByteStream {
 public:
  SerialPort() = default;
  ~SerialPort() override;
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Opens `path` (symlinks are followed) and configures it. Errors: kNotFound (no such file),
  /// kUnavailable (busy: another program holds it, or it vanished during open),
  /// kInvalidArgument (not a terminal, unsupported baud), kFailedPrecondition (permission
  /// denied: join the `dialout` group). error_text() says which.
  Status open(const std::string& path, const SerialOptions& options = {});
  /// Opens the last path again with the last options, after the device went away (see the header
  /// comment: a pty number now used by another pty is refused with kUnavailable).
  Status reopen();
  void close();
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] int fd() const { return fd_; }
  [[nodiscard]] const std::string& path() const { return path_; }

  // read(out, timeout_ms) and write(data) / write_space() come from hal::ByteStream.
  // read(): kUnavailable when the device is gone (see the header comment), kFailedPrecondition
  // when not open. write(): kUnavailable when gone.

  /// Pushes buffered TX bytes to the kernel, waiting at most `timeout_ms`. Returns the bytes
  /// still pending (0: all handed over), or kUnavailable when the device is gone.
  Result<std::size_t> flush(std::uint32_t timeout_ms);
  /// Bytes waiting in the user-space TX buffer.
  [[nodiscard]] std::size_t tx_pending() const { return tx_.pending(); }

  /// True when `path` still names the device that was opened (same device number and inode; for
  /// a pty slave also the same pty, not a new one with the same number).
  [[nodiscard]] bool path_still_valid() const;

  /// Human-readable text of the last error, naming the path and errno text.
  [[nodiscard]] const std::string& error_text() const { return error_; }

 private:
  Result<std::size_t> DoRead(std::span<std::byte> out, std::uint32_t timeout_ms) override;
  Result<std::size_t> DoWrite(std::span<const std::byte> data) override;
  [[nodiscard]] std::size_t DoWriteSpace() const override { return tx_.space(); }

  Status fail(StatusCode code, const char* what, int err);
  /// A read or write failed: the error text, and kUnavailable marks the device gone.
  void io_failed(StatusCode code, const char* what, int err);

  /// What the path led to at the last successful open.
  struct Identity {
    bool known = false;
    dev_t rdev = 0;         ///< the device
    ino_t ino = 0;          ///< its inode
    timespec ctime{};       ///< the inode's change time (for a pty: when it was created)
    bool via_link = false;  ///< the path was a symlink
    ino_t link_ino = 0;     ///< the symlink's own inode and change time
    timespec link_ctime{};
    bool gone = false;  ///< read/write reported it gone (for a pty: its master closed)
  };

  TxBuffer tx_;
  int fd_ = -1;
  std::string path_;
  SerialOptions options_{};
  Identity opened_{};
  std::string error_;
};

/// A pseudo-terminal pair (posix_openpt): the master side is the "board" end, the slave path
/// (/dev/pts/N) is what a host program opens as its serial port. The slave's line discipline is
/// put in raw mode at creation so that bytes written before the host opens it are not altered.
class PtyMaster : public hal::ByteStream {
 public:
  PtyMaster() = default;
  ~PtyMaster() override;
  PtyMaster(PtyMaster&& other) noexcept;
  PtyMaster& operator=(PtyMaster&& other) noexcept;
  PtyMaster(const PtyMaster&) = delete;
  PtyMaster& operator=(const PtyMaster&) = delete;

  /// Creates the pair. `hold_slave_open`: keep one slave fd open here too, so that writes to the
  /// master do not fail (EIO) while no host has the slave open, and the slave survives host
  /// reconnects; false: the host sees the pty go away when this master closes.
  Status open(bool hold_slave_open = true);
  void close();
  [[nodiscard]] bool is_open() const { return master_fd_ >= 0; }
  [[nodiscard]] int fd() const { return master_fd_; }
  /// The slave device path, e.g. "/dev/pts/3".
  [[nodiscard]] const std::string& slave_path() const { return slave_path_; }

  /// See SerialPort::flush().
  Result<std::size_t> flush(std::uint32_t timeout_ms);
  [[nodiscard]] std::size_t tx_pending() const { return tx_.pending(); }

  [[nodiscard]] const std::string& error_text() const { return error_; }

 private:
  Result<std::size_t> DoRead(std::span<std::byte> out, std::uint32_t timeout_ms) override;
  Result<std::size_t> DoWrite(std::span<const std::byte> data) override;
  [[nodiscard]] std::size_t DoWriteSpace() const override { return tx_.space(); }
  Status fail(StatusCode code, const char* what, int err);

  TxBuffer tx_;
  int master_fd_ = -1;
  int slave_fd_ = -1;
  std::string slave_path_;
  std::string error_;
};

}  // namespace ahrs::hal::posix
