// The real termios code through pseudo-terminal pairs: raw mode, exclusive open, checked frames in
// and attitude out, the device vanishing and coming back (gap counted), and a stream with
// injected garbage and bit flips.
#include <gtest/gtest.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "ahrs/hal/posix/serial_port.hpp"
#include "ahrs/io/session.hpp"
#include "io_test_util.hpp"
#include "live_session.hpp"

namespace ahrs::io {
namespace {

using hal::posix::PtyMaster;
using hal::posix::SerialPort;
using test::frame_text;
using test::level_sample;
using test::LiveSession;

std::span<const std::byte> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

// Writes everything (the pty's buffer drains as the reader reads).
void write_all(PtyMaster& m, const std::string& s) {
  std::size_t done = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (done < s.size() && std::chrono::steady_clock::now() < deadline) {
    auto n = m.write(as_bytes(s).subspan(done));
    ASSERT_TRUE(n.ok());
    done += *n;
    (void)m.flush(5);
  }
  while (m.tx_pending() > 0 && std::chrono::steady_clock::now() < deadline) (void)m.flush(5);
  ASSERT_EQ(done, s.size());
}

TEST(SerialPortPty, RawModeExclusiveOpenAndBytesUnaltered) {
  PtyMaster m;
  ASSERT_TRUE(m.open(/*hold_slave_open=*/false).ok()) << m.error_text();
  SerialPort p;
  ASSERT_TRUE(p.open(m.slave_path(), {.baud = 460800}).ok()) << p.error_text();

  termios t{};
  ASSERT_EQ(tcgetattr(p.fd(), &t), 0);
  EXPECT_EQ(t.c_lflag & (ICANON | ECHO | ISIG), 0u);
  EXPECT_EQ(t.c_iflag & (ICRNL | IXON | ISTRIP), 0u);
  EXPECT_EQ(t.c_oflag & OPOST, 0u);
  EXPECT_EQ(t.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(t.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
  EXPECT_EQ(cfgetispeed(&t), static_cast<speed_t>(B460800));

  // Exclusive: a second open of the same device is refused with a clear message.
  SerialPort second;
  const Status s = second.open(m.slave_path());
  EXPECT_EQ(s.code(), StatusCode::kUnavailable);
  EXPECT_NE(second.error_text().find("busy"), std::string::npos) << second.error_text();

  // Every byte value passes unaltered, CR LF included (no line discipline processing).
  std::string all;
  for (int b = 0; b < 256; ++b) all.push_back(static_cast<char>(b));
  all += "\r\n\r\r\n";
  write_all(m, all);
  std::string got;
  std::array<std::byte, 512> buf{};
  while (got.size() < all.size()) {
    auto r = p.read(buf, 1000);
    ASSERT_TRUE(r.ok()) << r.status().str();
    got.append(reinterpret_cast<const char*>(buf.data()), *r);
  }
  EXPECT_EQ(got, all);

  // Nothing arrives: a bounded wait that reports the deadline.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(p.read(buf, 50).status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(1000));

  // The other direction.
  ASSERT_TRUE(p.write(as_bytes("ping\r\n")).ok());
  ASSERT_TRUE(p.flush(1000).ok());
  auto r = m.read(buf, 1000);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(buf.data()), *r), "ping\r\n");

  // The master goes away: the port reports the device gone.
  m.close();
  auto gone = p.read(buf, 1000);
  EXPECT_EQ(gone.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(p.error_text().find("disappeared"), std::string::npos) << p.error_text();
}

TEST(SerialPortPty, OpenErrorsAreClear) {
  SerialPort p;
  EXPECT_EQ(p.open("/dev/does-not-exist-ahrs").code(), StatusCode::kNotFound);
  EXPECT_NE(p.error_text().find("/dev/does-not-exist-ahrs"), std::string::npos);
  EXPECT_EQ(p.open("/dev/null").code(), StatusCode::kInvalidArgument);  // not a tty
  EXPECT_NE(p.error_text().find("not a terminal"), std::string::npos) << p.error_text();
  PtyMaster m;
  ASSERT_TRUE(m.open().ok());
  EXPECT_EQ(p.open(m.slave_path(), {.baud = 12345}).code(), StatusCode::kInvalidArgument);
  EXPECT_NE(p.error_text().find("12345"), std::string::npos);
}

io::SessionConfig serial_config(const std::string& path) {
  return test::live_config(InputKind::kSerial, path);
}

std::string frames(std::uint16_t first, std::uint16_t count) {
  std::string out;
  for (std::uint16_t k = 0; k < count; ++k) {
    const auto c = static_cast<std::uint16_t>(first + k);
    out += frame_text(level_sample(c), ahrs::FrameForm::kChecked, c);
  }
  return out;
}

TEST(SerialSessionPty, CheckedFramesInAttitudeOut) {
  PtyMaster m;
  ASSERT_TRUE(m.open(false).ok());
  LiveSession live(serial_config(m.slave_path()));
  ASSERT_NE(live.s, nullptr);
  // The board writes from its own thread while the host reads (the pty buffer holds ~4 KB).
  std::thread board([&] { write_all(m, frames(0, 200)); });
  const bool got = live.step_until([&] { return live.records.size() >= 200; }, 15000);
  board.join();
  ASSERT_TRUE(got);
  EXPECT_EQ(live.records.size(), 200u);
  for (std::size_t k = 0; k < live.records.size(); ++k) {
    EXPECT_EQ(live.records[k].counter, k);
  }
  const auto& last = live.records.back();
  EXPECT_NEAR(last.euler_deg[0], 0.0, 1.0);
  EXPECT_NEAR(last.euler_deg[1], 0.0, 1.0);
  EXPECT_NEAR(last.euler_deg[2], 0.0, 5.0);
  EXPECT_EQ(live.s->pipeline().decoder_counters().accepted_checked, 200u);
  EXPECT_EQ(live.s->pipeline().decoder_counters().rejected_total(), 0u);
  EXPECT_NE(live.s->status_line().find("samples 200"), std::string::npos) << live.s->status_line();
}

TEST(SerialSessionPty, MasterClosedAndReopenedTheProgramResumesAndCountsTheGap) {
  // The host opens a stable path (like /dev/serial/by-id/...): a symlink to the current pty.
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "ahrs-pty-reopen";
  std::filesystem::create_directories(dir);
  const std::filesystem::path link = dir / "ttyBOARD";
  std::filesystem::remove(link);

  auto m1 = std::make_unique<PtyMaster>();
  ASSERT_TRUE(m1->open(false).ok());
  std::filesystem::create_symlink(m1->slave_path(), link);
  LiveSession live(serial_config(link.string()));
  ASSERT_NE(live.s, nullptr);

  {
    std::thread board([&] { write_all(*m1, frames(0, 100)); });
    const bool got = live.step_until([&] { return live.records.size() >= 100; });
    board.join();
    ASSERT_TRUE(got);
  }

  // Cable pulled: udev removes the stable link, then the device goes. The link must go first: the
  // kernel hands a freed pts number to the next pty opened anywhere (another test running in
  // parallel), and a reconnect through a stale link would open somebody else's terminal.
  std::filesystem::remove(link);
  m1.reset();
  ASSERT_TRUE(live.step_until([&] { return !live.s->source().link().up; }));
  EXPECT_EQ(live.s->source().link().disconnects, 1u);
  // The program keeps running without the device for a while.
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(live.s->step(20).ok());
  EXPECT_FALSE(live.s->source().link().up);

  // The device comes back (a new pty behind the same path); the board skipped 50 samples.
  PtyMaster m2;
  ASSERT_TRUE(m2.open(false).ok());
  const std::filesystem::path tmp = dir / "ttyBOARD.new";
  std::filesystem::remove(tmp);
  std::filesystem::create_symlink(m2.slave_path(), tmp);
  std::filesystem::rename(tmp, link);
  ASSERT_TRUE(live.step_until([&] { return live.s->source().link().up; }));
  {
    std::thread board([&] { write_all(m2, frames(150, 100)); });
    const bool got = live.step_until([&] { return live.records.size() >= 200; });
    board.join();
    ASSERT_TRUE(got);
  }

  EXPECT_EQ(live.records.size(), 200u);
  EXPECT_EQ(live.records[100].counter, 150u);
  EXPECT_EQ(live.records[100].lost, 50u);
  EXPECT_TRUE(live.records[100].flags & kFlagGap);
  EXPECT_EQ(live.s->pipeline().stats().lost, 50u);
  EXPECT_EQ(live.s->source().link().reconnects, 1u);
  EXPECT_GT(live.s->source().link().outage_s, 0.1);
  bool reported_gone = false, reported_back = false;
  for (const auto& l : live.logs) {
    reported_gone |= l.find("disappeared") != std::string::npos;
    reported_back |= l.find("is back") != std::string::npos;
  }
  EXPECT_TRUE(reported_gone);
  EXPECT_TRUE(reported_back);
}

// The N of "/dev/pts/N", -1 for anything else.
int pty_number(const std::string& slave_path) {
  const std::string prefix = "/dev/pts/";
  if (slave_path.rfind(prefix, 0) != 0) return -1;
  try {
    return std::stoi(slave_path.substr(prefix.size()));
  } catch (const std::exception&) {
    return -1;
  }
}

// A new pty that gets `slave_path` (the number a closed pty left). The kernel hands out the lowest
// free number, so this is the next pty made, unless another program (a test running in parallel)
// takes it first: then wait until that program frees it, holding the ptys we get with lower
// numbers (so the kernel moves past them) and giving back the ones with higher numbers. The wait
// is bounded (90 s, within the test's CTest timeout of 120 s) by about the longest a test of
// this suite holds a pty (an end-to-end run: 40 s of board and its start-up and drain); null
// after that, which fails the caller (never a skip: the check would silently not be made).
std::unique_ptr<PtyMaster> pty_numbered(const std::string& slave_path) {
  const int wanted = pty_number(slave_path);
  if (wanted < 0) return nullptr;
  std::vector<std::unique_ptr<PtyMaster>> lower;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  while (std::chrono::steady_clock::now() < end && lower.size() < 256) {
    auto m = std::make_unique<PtyMaster>();
    if (!m->open(false).ok()) return nullptr;
    const int got = pty_number(m->slave_path());
    if (got == wanted) return m;
    if (got < wanted) {
      lower.push_back(std::move(m));
      continue;  // the next one is higher: try again at once
    }
    m.reset();  // higher: the wanted number is still taken; give this one back and wait
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return nullptr;
}

// True when nobody holds the pty's slave: an exclusive open of it succeeds.
bool slave_is_free(const PtyMaster& m) {
  SerialPort probe;
  return probe.open(m.slave_path()).ok();
}

TEST(SerialPortPty, ReopenRefusesAReusedPtyNumberAndFollowsARemadeLink) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("ahrs-pty-reuse-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path link = dir / "ttyBOARD";
  std::filesystem::remove(link);

  auto m1 = std::make_unique<PtyMaster>();
  ASSERT_TRUE(m1->open(false).ok());
  const std::string number = m1->slave_path();
  std::filesystem::create_symlink(number, link);
  // Not exclusive, so that both can be open at once and both see the hang-up.
  SerialPort direct, linked;
  ASSERT_TRUE(direct.open(number, {.exclusive = false}).ok()) << direct.error_text();
  ASSERT_TRUE(linked.open(link.string(), {.exclusive = false}).ok()) << linked.error_text();
  // The same pty is still there: reopening it is fine.
  direct.close();
  ASSERT_TRUE(direct.reopen().ok()) << direct.error_text();

  m1.reset();  // the board ends; a stale link stays behind (the board was killed)
  std::array<std::byte, 64> buf{};
  for (SerialPort* p : {&direct, &linked}) {
    EXPECT_EQ(p->read(buf, 1000).status().code(), StatusCode::kUnavailable) << p->path();
    p->close();
  }
  // The kernel frees the number only when the slave side is closed too: now another pty takes it.
  auto m2 = pty_numbered(number);
  ASSERT_NE(m2, nullptr) << "could not get " << number << " again within 90 s";

  // Through the bare number and through the stale link: refused, and the new pty is left alone.
  for (SerialPort* p : {&direct, &linked}) {
    EXPECT_EQ(p->reopen().code(), StatusCode::kUnavailable) << p->path();
    EXPECT_NE(p->error_text().find("another program's pty"), std::string::npos) << p->error_text();
    EXPECT_FALSE(p->is_open());
  }
  EXPECT_TRUE(slave_is_free(*m2));

  // A link remade since (a restarted board with --link) is followed, even to the same number.
  const std::filesystem::path tmp = dir / "ttyBOARD.new";
  std::filesystem::remove(tmp);
  std::filesystem::create_symlink(m2->slave_path(), tmp);
  std::filesystem::rename(tmp, link);
  ASSERT_TRUE(linked.reopen().ok()) << linked.error_text();
  EXPECT_TRUE(linked.path_still_valid());
  EXPECT_EQ(direct.reopen().code(), StatusCode::kUnavailable);  // the bare number still is not
  linked.close();
  std::filesystem::remove_all(dir);
}

TEST(SerialSessionPty, AHostWhoseBoardEndedDoesNotTakeTheNextPtyWithThatNumber) {
  auto m1 = std::make_unique<PtyMaster>();
  ASSERT_TRUE(m1->open(false).ok());
  const std::string number = m1->slave_path();
  LiveSession live(serial_config(number));
  ASSERT_NE(live.s, nullptr);
  {
    std::thread board([&] { write_all(*m1, frames(0, 20)); });
    const bool got = live.step_until([&] { return live.records.size() >= 20; });
    board.join();
    ASSERT_TRUE(got);
  }
  m1.reset();
  // The host closes its side when it sees the link down; only then does the kernel free the
  // number for another pty.
  ASSERT_TRUE(live.step_until([&] { return !live.s->source().link().up; }));
  auto m2 = pty_numbered(number);
  ASSERT_NE(m2, nullptr) << "could not get " << number << " again within 90 s";
  // Another program's board writes to its new pty; the host keeps retrying (back-off up to 2 s)
  // but never opens it, so none of those frames reach it and the pty stays free for its owner.
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  while (std::chrono::steady_clock::now() < end) {
    (void)m2->write(as_bytes(frames(500, 1)));
    ASSERT_TRUE(live.s->step(20).ok());
  }
  EXPECT_EQ(live.records.size(), 20u);
  EXPECT_FALSE(live.s->source().link().up);
  EXPECT_EQ(live.s->source().link().reconnects, 0u);
  EXPECT_NE(live.s->source().link().last_error.find("another program's pty"), std::string::npos)
      << live.s->source().link().last_error;
  EXPECT_TRUE(slave_is_free(*m2));
}

bool special(char c) { return c == '$' || c == '*' || c == '\r' || c == '\n'; }

// Flips one bit of `frame`, avoiding results that are a protocol delimiter ('$', '*', CR, LF: those
// change the framing, not the content) and pure case changes of a hex letter ('E' <-> 'e' is the
// same value: no corruption). hex_digits_only: only the digits of the ten values.
void flip_one_bit(std::string& frame, std::mt19937& rng, bool hex_digits_only) {
  std::uniform_int_distribution<int> bit(0, 7);
  for (;;) {
    std::size_t i = 0;
    if (hex_digits_only) {
      // "$GPADC," then ten values "0xHHHH," of 7 bytes each.
      std::uniform_int_distribution<std::size_t> value(0, 9), digit(0, 3);
      i = 7 + 7 * value(rng) + 2 + digit(rng);
    } else {
      std::uniform_int_distribution<std::size_t> pos(0, frame.size() - 1);
      i = pos(rng);
    }
    const int b = bit(rng);
    const char orig = frame[i];
    const char flipped = static_cast<char>(orig ^ (1 << b));
    if (hex_digits_only && special(flipped)) continue;
    if (std::isalpha(static_cast<unsigned char>(orig)) && b == 5) continue;
    frame[i] = flipped;
    return;
  }
}

void run_corruption(bool hex_digits_only, std::uint32_t seed) {
  PtyMaster m;
  ASSERT_TRUE(m.open(false).ok());
  LiveSession live(serial_config(m.slave_path()));
  ASSERT_NE(live.s, nullptr);
  std::mt19937 rng(seed);
  constexpr int kFrames = 400;
  std::set<std::uint64_t> corrupted;
  std::uint64_t garbage = 0;
  std::string stream;
  std::uniform_int_distribution<int> coin(0, 99);
  std::uniform_int_distribution<int> byte(0, 255);
  for (std::uint16_t c = 0; c < kFrames; ++c) {
    std::string f = frame_text(level_sample(c), ahrs::FrameForm::kChecked, c);
    if (c > 0 && coin(rng) < 15) {  // the first frame stays clean: it starts the time line
      flip_one_bit(f, rng, hex_digits_only);
      corrupted.insert(c);
    }
    stream += f;
    if (coin(rng) < 20) {  // garbage between frames (never '$', CR or LF)
      const int n = 1 + coin(rng) % 8;
      for (int k = 0; k < n; ++k) {
        char g;
        do {
          g = static_cast<char>(byte(rng));
        } while (special(g) && g != '*');
        stream.push_back(g);
        ++garbage;
      }
    }
  }
  const std::size_t expect = kFrames - corrupted.size();
  std::thread board([&] { write_all(m, stream); });
  const bool got = live.step_until([&] { return live.records.size() >= expect; }, 15000);
  board.join();
  ASSERT_TRUE(got);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(live.s->step(20).ok());  // nothing more may come

  // No wrong frame accepted: the records are exactly the clean frames, in order.
  ASSERT_EQ(live.records.size(), expect);
  std::size_t i = 0;
  for (std::uint16_t c = 0; c < kFrames; ++c) {
    if (corrupted.count(c)) continue;
    EXPECT_EQ(live.records[i++].counter, c);
  }
  const auto& d = live.s->pipeline().decoder_counters();
  EXPECT_EQ(d.accepted_checked, expect);
  if (hex_digits_only) {
    // Counters match the injection exactly.
    EXPECT_EQ(d.bad_checksum, corrupted.size());
    EXPECT_EQ(d.rejected_total(), corrupted.size());
    EXPECT_EQ(d.garbage_bytes, garbage);
  } else {
    EXPECT_GE(d.rejected_total() + d.garbage_bytes, corrupted.size());
  }
  // Lost samples are exactly the rejected frames (the counter shows each one).
  std::uint64_t last_clean = 0;
  for (std::uint16_t c = 0; c < kFrames; ++c) {
    if (!corrupted.count(c)) last_clean = c;
  }
  std::uint64_t revealed = 0;  // a rejected frame shows as lost once a later frame arrives
  for (auto c : corrupted) revealed += c < last_clean ? 1 : 0;
  EXPECT_EQ(live.s->pipeline().stats().lost, revealed);
}

TEST(SerialSessionPty, BitFlipsInValuesAreAllRejectedAndCountedExactly) {
  run_corruption(/*hex_digits_only=*/true, 1234);
}

TEST(SerialSessionPty, BitFlipsAnywhereNeverYieldAWrongFrame) {
  for (std::uint32_t seed : {1u, 2u, 3u}) run_corruption(/*hex_digits_only=*/false, seed);
}

}  // namespace
}  // namespace ahrs::io
