// FdWriter beyond the ByteWriter conformance test: a closed pipe is kUnavailable, a full
// non-blocking pipe takes what fits and never blocks.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <cstddef>

#include "ahrs/hal/posix/fd_writer.hpp"

namespace ahrs {
namespace {

TEST(FdWriter, ClosedPipeIsUnavailable) {
  int p[2];
  ASSERT_EQ(::pipe2(p, O_CLOEXEC), 0);
  ::signal(SIGPIPE, SIG_IGN);
  hal::posix::FdWriter w(p[1], /*blocking=*/false, /*owned=*/true);
  ::close(p[0]);
  const std::array<std::byte, 4> b{};
  EXPECT_EQ(w.write(b).status(), Status(StatusCode::kUnavailable));
}

TEST(FdWriter, NonBlockingFullPipeTakesWhatFits) {
  int p[2];
  ASSERT_EQ(::pipe2(p, O_CLOEXEC), 0);
  hal::posix::FdWriter w(p[1], /*blocking=*/false, /*owned=*/true);
  std::array<std::byte, 4096> b{};
  std::size_t total = 0;
  for (int i = 0; i < 64; ++i) {
    const Result<std::size_t> n = w.write(b);
    ASSERT_TRUE(n.ok());
    total += *n;
    if (*n < b.size()) break;
  }
  EXPECT_LT(total, 64u * 4096);  // the pipe filled; the writer did not block
  ::close(p[0]);
}

}  // namespace
}  // namespace ahrs
