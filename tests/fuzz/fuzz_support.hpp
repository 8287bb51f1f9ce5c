// Helpers shared by the libFuzzer targets of the host's file parsers.
//
//   FUZZ_CHECK(cond, what)   a failed property: prints what and the place, then aborts (libFuzzer
//                            saves the input as a crash artifact)
//   MemFile                  an in-memory file (memfd) with a path ("/proc/self/fd/N"), for the
//                            readers that take a path; rewritten per input, no disk I/O
//   lines(text)              the input split at '\n' as the log readers split it
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#define FUZZ_CHECK(cond, what)                                                                     \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      std::fprintf(stderr, "fuzz property failed at %s:%d: %s\n  %s\n", __FILE__, __LINE__, #cond, \
                   std::string(what).c_str());                                                     \
      std::abort();                                                                                \
    }                                                                                              \
  } while (false)

namespace ahrs::fuzz {

/// An anonymous in-memory file that readers open by path. One per target, reused per input.
class MemFile {
 public:
  explicit MemFile(const char* name) : fd_(memfd_create(name, MFD_CLOEXEC)) {
    if (fd_ < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~MemFile() { ::close(fd_); }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;

  /// Replaces the contents with `bytes`.
  void set(std::string_view bytes) {
    FUZZ_CHECK(ftruncate(fd_, 0) == 0, "ftruncate");
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n =
          pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(done));
      FUZZ_CHECK(n > 0, "pwrite");
      done += static_cast<std::size_t>(n);
    }
  }
  /// The current contents (what a writer left there).
  [[nodiscard]] std::string get() const {
    std::string out;
    char buf[1 << 16];
    off_t at = 0;
    for (;;) {
      const ssize_t n = pread(fd_, buf, sizeof buf, at);
      FUZZ_CHECK(n >= 0, "pread");
      if (n == 0) return out;
      out.append(buf, static_cast<std::size_t>(n));
      at += n;
    }
  }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  int fd_;
  std::string path_;
};

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// The lines of `text` without their '\n' (a last line without one included).
inline std::vector<std::string_view> lines(std::string_view text) {
  std::vector<std::string_view> out;
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    out.push_back(text.substr(0, nl));
    if (nl == std::string_view::npos) break;
    text.remove_prefix(nl + 1);
  }
  return out;
}

}  // namespace ahrs::fuzz
