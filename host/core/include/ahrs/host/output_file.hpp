// The one way the host opens a file it writes: every output of every command goes through
// OutputFile, and every command checks its files with check_distinct_files() first.
//
// Two modes:
//   kReplace  a file produced from a complete input (estimate, replay --out, calibrate, eval
//             --csv, plot data). Written to a temporary file beside the target
//             (".NAME.tmp-PID-N" in the same directory) and renamed into place by commit() only
//             when everything was written and synced. On any failure (or without commit(),
//             e.g. the input turned out bad) the temporary file is removed and an existing
//             target is left exactly as it was.
//   kLive     a file whose point is to grow while the program runs (`record --to`, `run --out`,
//             `run --record`). Written in place; flush() hands what was written to the kernel
//             and, at most once per kLiveSyncInterval_s, asks the file's sync thread for an
//             fsync: the caller (the thread that reads the board) never waits for the disk. An
//             fsync lasts as long as the disk takes to write back, which a busy disk or an SD
//             card does not bound, while a serial line's kernel buffer holds about a second of a
//             1 kHz board. While one fsync runs no other is queued. A failed fsync is returned
//             by the next flush() or commit(). commit() flushes and fsyncs the rest itself.
//             Every error is returned at once.
// "-" is stdout in both modes (written directly). An existing target that is not a regular
// file (/dev/null, /dev/full, a FIFO, a terminal) is written directly too (renaming onto a
// device node would replace it); a symbolic link is followed, so the file it points to is
// replaced, not the link.
//
//   host::OutputFile out;
//   if (auto s = out.open("out.csv", host::WriteMode::kReplace); !s) return s.error();
//   if (auto s = out.write(line); !s) return s.error();  // abandons on destruction
//   if (auto s = out.commit(); !s) return s.error();     // now out.csv is the new file
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "ahrs/host/expected.hpp"

namespace ahrs::host {

enum class WriteMode : std::uint8_t { kReplace, kLive };

/// kLive files are fsync'd at most this often (and at commit()).
inline constexpr double kLiveSyncInterval_s = 1.0;

namespace testing {
/// Tests only: the fsync(2) that kLive files call (nullptr: fsync again) and the interval
/// (negative: kLiveSyncInterval_s), for the OutputFiles opened after the call.
void set_live_sync(int (*fsync_fn)(int), double interval_s);
}  // namespace testing

class OutputFile {
 public:
  OutputFile();
  ~OutputFile();  ///< abandon() unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  /// Creates the temporary file (kReplace) or the target (kLive, truncating it). Errors name
  /// the path: kUnavailable "PATH: cannot create: REASON".
  Expected<void> open(const std::string& path, WriteMode mode);
  /// Appends `bytes` (buffered). kDataLoss "PATH: write failed: REASON" (stdout: "stdout").
  Expected<void> write(std::string_view bytes);
  /// Hands the buffer to the kernel; kLive: fsync when kLiveSyncInterval_s has passed.
  Expected<void> flush();
  /// Flushes, fsyncs and closes; kReplace: renames the temporary file onto the target. On an
  /// error nothing is left behind (kReplace) and the error says what was lost.
  Expected<void> commit();
  /// Closes without committing: kReplace removes the temporary file (the target is untouched);
  /// kLive keeps what was written so far.
  void abandon();

  [[nodiscard]] bool is_open() const { return f_ != nullptr; }
  [[nodiscard]] bool is_stdout() const { return is_stdout_; }
  /// The target as the user gave it ("stdout" for "-").
  [[nodiscard]] std::string display_name() const;

 private:
  struct SyncThread;  ///< a kLive file's background fsync (output_file.cpp)

  Expected<void> fail(StatusCode code, std::string_view what);
  Expected<void> sync_now();
  /// Stops the sync thread (waits for an fsync under way); false, errno set, when one failed.
  bool stop_sync_thread();

  std::FILE* f_ = nullptr;
  std::string path_;    ///< as given
  std::string target_;  ///< what commit() renames onto (the link's target for a symlink)
  std::string temp_;    ///< "" when writing directly
  WriteMode mode_ = WriteMode::kReplace;
  bool is_stdout_ = false;
  std::int64_t last_sync_us_ = 0;
  double sync_interval_s_ = kLiveSyncInterval_s;
  int (*fsync_)(int) = nullptr;
  std::unique_ptr<SyncThread> sync_;
};

/// A file a command reads or writes, named by the flag (or argument) that gave it.
struct FileUse {
  std::string what;  ///< "--out", "--imu-csv", "FILE", ...
  std::string path;  ///< "-" = stdout (an output) or stdin (an input)
  bool output = false;
};

/// Refuses (kInvalidArgument) when an output is the same file as an input or another output,
/// however the path is spelt: the same device and inode for an existing file (hard links,
/// symbolic links, "./x", "/dev/stdout" and "-" when stdout is that file), the same resolved
/// directory and name for a file still to be created. Terminals and other character devices
/// are not files that can be lost and are never refused. Empty paths are skipped.
///   "--out ./x.csv: is the same file as --imu-csv x.csv (refusing to overwrite it)"
Expected<void> check_distinct_files(std::span<const FileUse> uses);

}  // namespace ahrs::host
