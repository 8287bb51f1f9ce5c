// OutputFile and check_distinct_files() (ahrs/host/output_file.hpp): an existing file is never
// damaged by a failed write, no temporary file is left, a live file's errors come at once, and
// the same file is recognised under any spelling.
#include "ahrs/host/output_file.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace ahrs::host {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) /
                     ("ahrs-output-file-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

std::size_t entries(const fs::path& d) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(d), {}));
}

TEST(OutputFile, ReplaceRenamesIntoPlaceOnlyOnCommit) {
  const fs::path d = fresh_dir("commit");
  spit(d / "out.csv", "precious\n");
  OutputFile f;
  ASSERT_TRUE(f.open((d / "out.csv").string(), WriteMode::kReplace).ok());
  ASSERT_TRUE(f.write("new\n").ok());
  ASSERT_TRUE(f.flush().ok());
  EXPECT_EQ(slurp(d / "out.csv"), "precious\n");  // not yet
  EXPECT_EQ(entries(d), 2u);                      // the target and the temporary file
  ASSERT_TRUE(f.commit().ok());
  EXPECT_EQ(slurp(d / "out.csv"), "new\n");
  EXPECT_EQ(entries(d), 1u);
}

TEST(OutputFile, ReplaceWithoutCommitLeavesTheOldFileAndNoTemporary) {
  const fs::path d = fresh_dir("abandon");
  spit(d / "keep.csv", "precious\n");
  {
    OutputFile f;
    ASSERT_TRUE(f.open((d / "keep.csv").string(), WriteMode::kReplace).ok());
    ASSERT_TRUE(f.write(std::string(200000, 'x')).ok());
  }  // destroyed without commit: the input turned out bad
  EXPECT_EQ(slurp(d / "keep.csv"), "precious\n");
  EXPECT_EQ(entries(d), 1u);
  {
    OutputFile f;
    ASSERT_TRUE(f.open((d / "new.csv").string(), WriteMode::kReplace).ok());
    ASSERT_TRUE(f.write("x").ok());
    f.abandon();
  }
  EXPECT_FALSE(fs::exists(d / "new.csv"));
  EXPECT_EQ(entries(d), 1u);
}

TEST(OutputFile, ReplaceFollowsASymlinkAndKeepsTheFileMode) {
  const fs::path d = fresh_dir("link");
  spit(d / "real.csv", "old\n");
  fs::permissions(d / "real.csv",
                  fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  fs::create_symlink("real.csv", d / "link.csv");
  OutputFile f;
  ASSERT_TRUE(f.open((d / "link.csv").string(), WriteMode::kReplace).ok());
  ASSERT_TRUE(f.write("new\n").ok());
  ASSERT_TRUE(f.commit().ok());
  EXPECT_TRUE(fs::is_symlink(d / "link.csv"));
  EXPECT_EQ(slurp(d / "real.csv"), "new\n");
  EXPECT_EQ(fs::status(d / "real.csv").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
}

TEST(OutputFile, AFullDeviceIsAnErrorAndTheDeviceStays) {
  for (WriteMode mode : {WriteMode::kReplace, WriteMode::kLive}) {
    OutputFile f;
    ASSERT_TRUE(f.open("/dev/full", mode).ok());
    ASSERT_TRUE(f.write("row\n").ok());  // buffered
    auto s = f.commit();
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.code(), StatusCode::kDataLoss);
    EXPECT_NE(s.error().message.find("/dev/full: write failed: No space left on device"),
              std::string::npos)
        << s.error();
  }
  EXPECT_TRUE(fs::is_character_file("/dev/full"));
}

TEST(OutputFile, APartialWriteLeavesNothingBehindAndTheOldFileIntact) {
  const fs::path d = fresh_dir("fsize");
  spit(d / "keep.csv", "precious\n");
  // A file size limit stands in for a full disk: writes beyond 16 KiB fail with EFBIG.
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  rlimit lim = old;
  lim.rlim_cur = 16384;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &lim), 0);
  OutputFile f;
  ASSERT_TRUE(f.open((d / "keep.csv").string(), WriteMode::kReplace).ok());
  bool failed = false;
  for (int i = 0; i < 1000 && !failed; ++i) failed = !f.write(std::string(100, 'x') + "\n").ok();
  if (!failed) failed = !f.commit().ok();
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &old), 0);
  std::signal(SIGXFSZ, SIG_DFL);
  EXPECT_TRUE(failed);
  EXPECT_EQ(slurp(d / "keep.csv"), "precious\n");
  EXPECT_EQ(entries(d), 1u);
}

TEST(OutputFile, LiveWritesInPlaceAndReportsAnErrorAtOnce) {
  const fs::path d = fresh_dir("live");
  OutputFile f;
  ASSERT_TRUE(f.open((d / "rec.log").string(), WriteMode::kLive).ok());
  ASSERT_TRUE(f.write("line 1\n").ok());
  ASSERT_TRUE(f.flush().ok());
  EXPECT_EQ(slurp(d / "rec.log"), "line 1\n");  // visible while the program runs
  ASSERT_TRUE(f.commit().ok());

  OutputFile full;
  ASSERT_TRUE(full.open("/dev/full", WriteMode::kLive).ok());
  ASSERT_TRUE(full.write("line 1\n").ok());
  EXPECT_FALSE(full.flush().ok());  // the first flush already fails
}

// A stand-in for a disk whose fsync takes long (an SD card, a busy disk): it blocks until the
// test releases it (at most 10 s).
std::atomic<int> g_syncs{0};
std::atomic<bool> g_sync_returned{false};
std::mutex g_sync_m;
std::condition_variable g_sync_cv;
bool g_sync_released = false;

int blocking_fsync(int /*fd*/) {
  ++g_syncs;
  std::unique_lock<std::mutex> lock(g_sync_m);
  g_sync_cv.wait_for(lock, std::chrono::seconds(10), [] { return g_sync_released; });
  g_sync_returned = true;
  return 0;
}

int failing_fsync(int /*fd*/) {
  ++g_syncs;
  errno = EIO;
  return -1;
}

/// Waits (up to 10 s) until `done()`.
template <typename F>
bool eventually(F done) {
  for (int i = 0; i < 10000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// The thread that reads the board writes its live files and never waits for their fsync: while
// one fsync is under way, flush() returns and queues no second one; commit() syncs the rest.
TEST(OutputFile, LiveFlushNeverWaitsForTheDisk) {
  const fs::path d = fresh_dir("live-slow-disk");
  g_syncs = 0;
  g_sync_returned = false;
  g_sync_released = false;
  const auto release = [] {
    {
      const std::lock_guard<std::mutex> lock(g_sync_m);
      g_sync_released = true;
    }
    g_sync_cv.notify_all();
  };
  struct Restore {
    decltype(release)& r;
    ~Restore() {
      r();
      testing::set_live_sync(nullptr, -1.0);
    }
  } restore{release};
  testing::set_live_sync(&blocking_fsync, 0.0);  // every flush asks for an fsync
  OutputFile f;
  ASSERT_TRUE(f.open((d / "rec.log").string(), WriteMode::kLive).ok());
  ASSERT_TRUE(f.write("line 1\n").ok());
  ASSERT_TRUE(f.flush().ok());
  ASSERT_FALSE(g_sync_returned.load());  // flush() came back while the fsync still ran
  ASSERT_TRUE(eventually([] { return g_syncs.load() == 1; }));
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(f.write("more\n").ok());
    ASSERT_TRUE(f.flush().ok());
  }
  EXPECT_FALSE(g_sync_returned.load());
  EXPECT_EQ(g_syncs.load(), 1);  // and asked for no other meanwhile
  release();
  ASSERT_TRUE(f.commit().ok());
  EXPECT_EQ(g_syncs.load(), 2);  // commit's own
  EXPECT_EQ(slurp(d / "rec.log").size(), 7u + 100u * 5u);
}

// A failed background fsync is the next flush()'s error, and what was written stays.
TEST(OutputFile, AFailedLiveFsyncIsTheNextFlushsError) {
  const fs::path d = fresh_dir("live-sync-error");
  testing::set_live_sync(&failing_fsync, 0.0);
  OutputFile f;
  ASSERT_TRUE(f.open((d / "rec.log").string(), WriteMode::kLive).ok());
  ASSERT_TRUE(f.write("line 1\n").ok());
  Expected<void> s;
  ASSERT_TRUE(eventually([&] { return !(s = f.flush()).ok(); }));
  EXPECT_NE(s.message().find("rec.log: write failed: Input/output error"), std::string::npos)
      << s.message();
  EXPECT_EQ(slurp(d / "rec.log"), "line 1\n");
  OutputFile g;  // commit() syncs itself and says so too
  ASSERT_TRUE(g.open((d / "other.log").string(), WriteMode::kLive).ok());
  EXPECT_FALSE(g.commit().ok());
  testing::set_live_sync(nullptr, -1.0);
}

TEST(OutputFile, ACreateErrorNamesThePath) {
  OutputFile f;
  auto s = f.open("/nonexistent-dir-ahrs/out.csv", WriteMode::kReplace);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message.rfind("/nonexistent-dir-ahrs/out.csv: cannot create: ", 0), 0u)
      << s.error();
}

TEST(CheckDistinctFiles, TheSameFileUnderAnySpellingIsRefused) {
  const fs::path d = fresh_dir("same");
  spit(d / "in.csv", "x\n");
  fs::create_hard_link(d / "in.csv", d / "hard.csv");
  fs::create_symlink(d / "in.csv", d / "soft.csv");
  fs::create_directories(d / "sub");
  const std::string in = (d / "in.csv").string();
  const std::vector<std::string> spellings = {in, (d / "sub" / ".." / "in.csv").string(),
                                              (d / "." / "in.csv").string(),
                                              (d / "hard.csv").string(), (d / "soft.csv").string()};
  for (const std::string& out : spellings) {
    const std::vector<FileUse> uses = {{"--imu-csv", in, false}, {"--out", out, true}};
    auto s = check_distinct_files(uses);
    ASSERT_FALSE(s.ok()) << out;
    EXPECT_NE(s.error().message.find("--out " + out + ": is the same file as --imu-csv " + in),
              std::string::npos)
        << s.error();
  }
  const std::vector<FileUse> distinct = {{"--imu-csv", in, false},
                                         {"--out", (d / "other.csv").string(), true}};
  EXPECT_TRUE(check_distinct_files(distinct).ok());
}

TEST(CheckDistinctFiles, TwoOutputsToOneNewFileAreRefusedTwoInputsAreNot) {
  const fs::path d = fresh_dir("new");
  const std::vector<FileUse> outs = {{"--record", (d / "x.log").string(), true},
                                     {"--out", (d / "sub" / ".." / "x.log").string(), true}};
  fs::create_directories(d / "sub");
  EXPECT_FALSE(check_distinct_files(outs).ok());
  spit(d / "a", "1");
  const std::vector<FileUse> ins = {{"--config", (d / "a").string(), false},
                                    {"--calibration", (d / "a").string(), false}};
  EXPECT_TRUE(check_distinct_files(ins).ok());
  // Terminals and /dev/null are not files that can be lost.
  const std::vector<FileUse> null = {{"--out", "/dev/null", true}, {"--record", "/dev/null", true}};
  EXPECT_TRUE(check_distinct_files(null).ok());
}

TEST(CheckDistinctFiles, StdoutIsTheFileItIsRedirectedTo) {
  const fs::path d = fresh_dir("stdout");
  const fs::path p = d / "redirected.txt";
  std::fflush(stdout);
  const int saved = ::dup(STDOUT_FILENO);
  ASSERT_NE(std::freopen(p.c_str(), "w", stdout), nullptr);
  const std::vector<FileUse> uses = {{"--record", p.string(), true}, {"--out", "-", true}};
  auto dash = check_distinct_files(uses);
  const std::vector<FileUse> uses2 = {{"--record", p.string(), true},
                                      {"--out", "/dev/stdout", true}};
  auto dev = check_distinct_files(uses2);
  std::fflush(stdout);
  ::dup2(saved, STDOUT_FILENO);
  ::close(saved);
  EXPECT_FALSE(dash.ok());
  EXPECT_FALSE(dev.ok());
}

}  // namespace
}  // namespace ahrs::host
