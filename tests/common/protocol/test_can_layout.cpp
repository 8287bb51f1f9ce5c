// CAN layout: packing, status frames, reassembly with loss, reordering, duplication and wrap.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "ahrs/can_layout.hpp"

namespace ahrs {
namespace {

constexpr RawSample kPaperCodes{
    {0x7C9B, 0x9298, 0x748C, 0x778F, 0x298A, 0x791B, 0x6E48, 0x7F50, 0x9101}};

RawSample random_sample(std::mt19937& rng) {
  RawSample s;
  for (auto& c : s.codes) {
    c = static_cast<std::uint16_t>(rng());
  }
  return s;
}

std::vector<SampleSet> push_all(CanReassembler& r, const std::vector<CanFrame>& frames) {
  std::vector<SampleSet> out;
  for (const CanFrame& f : frames) {
    if (auto s = r.push(f)) {
      out.push_back(*s);
    }
  }
  return out;
}

std::vector<CanFrame> frames_of(const CanLayout& l, const RawSample& s, std::uint16_t counter) {
  const auto a = pack_sample(l, s, counter);
  return {a.begin(), a.end()};
}

TEST(CanLayout, WorkedExampleOfTheHeader) {
  const auto f = pack_sample(CanLayout{}, kPaperCodes, 0x002A);
  EXPECT_EQ(f[0].id, 0x100u);
  EXPECT_EQ(f[1].id, 0x101u);
  EXPECT_EQ(f[2].id, 0x102u);
  for (const CanFrame& fr : f) {
    EXPECT_EQ(fr.dlc, 8);
  }
  EXPECT_EQ(f[0].data,
            (std::array<std::uint8_t, 8>{0x2A, 0x00, 0x9B, 0x7C, 0x98, 0x92, 0x8C, 0x74}));
  EXPECT_EQ(f[1].data,
            (std::array<std::uint8_t, 8>{0x2A, 0x00, 0x8F, 0x77, 0x8A, 0x29, 0x1B, 0x79}));
  EXPECT_EQ(f[2].data,
            (std::array<std::uint8_t, 8>{0x2A, 0x00, 0x48, 0x6E, 0x50, 0x7F, 0x01, 0x91}));
}

TEST(CanLayout, IdsAndFilters) {
  const CanLayout l{0x200};
  EXPECT_EQ(l.sample_id(0), 0x200u);
  EXPECT_EQ(l.status_id(0), 0x203u);
  EXPECT_EQ(l.status_id(2), 0x205u);
  EXPECT_EQ(l.command_request_id(), 0x206u);  // reserved: the command channel
  EXPECT_EQ(l.command_response_id(), 0x207u);
  EXPECT_EQ(l.status_id(3), 0x208u);
  EXPECT_EQ(l.status_id(4), 0x209u);
  EXPECT_FALSE(is_ours(l, 0x1FF));
  EXPECT_TRUE(is_ours(l, 0x200));
  EXPECT_TRUE(is_ours(l, 0x209));
  EXPECT_FALSE(is_ours(l, 0x20A));
  EXPECT_FALSE(is_ours(l, 0x200 | kCanEffFlag));
  EXPECT_FALSE(is_ours(l, 0x200 | kCanRtrFlag));
  EXPECT_TRUE(is_sample_id(l, 0x202));
  EXPECT_FALSE(is_sample_id(l, 0x203));
  for (std::uint32_t id : {0x203u, 0x204u, 0x205u, 0x208u, 0x209u}) {
    EXPECT_TRUE(is_status_id(l, id)) << id;
    EXPECT_EQ(l.status_id(status_index(l, id)), id);
  }
  for (std::uint32_t id : {0x206u, 0x207u}) {
    EXPECT_TRUE(is_command_id(l, id));
    EXPECT_FALSE(is_status_id(l, id));
    EXPECT_FALSE(is_sample_id(l, id));
  }
  EXPECT_FALSE(is_command_id(l, 0x205));
  EXPECT_FALSE(is_status_id(l, 0x20A));
  EXPECT_TRUE(CanLayout{0x7F6}.validate().ok());
  EXPECT_EQ(CanLayout{0x7F7}.validate().code(), StatusCode::kOutOfRange);
  EXPECT_TRUE(CanLayout{0}.validate().ok());
}

TEST(CanLayout, RandomRoundTripsInOrder) {
  std::mt19937 rng(1);
  for (std::uint16_t base : {0x000, 0x100, 0x3F0, 0x7F6}) {
    CanReassembler r(CanLayout{base});
    auto c = static_cast<std::uint16_t>(rng());  // consecutive counters from a random start
    for (int i = 0; i < 3000; ++i, ++c) {
      const RawSample s = random_sample(rng);
      const auto out = push_all(r, frames_of(r.layout(), s, c));
      ASSERT_EQ(out.size(), 1u);
      EXPECT_EQ(out[0].sample, s);
      EXPECT_EQ(out[0].counter, c);
    }
    EXPECT_EQ(r.counters().sets_completed, 3000u);
    EXPECT_EQ(r.counters().sets_incomplete + r.counters().duplicate_frames +
                  r.counters().late_frames + r.counters().sets_conflicting,
              0u);
  }
}

TEST(CanLayout, EveryOrderWithinASet) {
  std::vector<CanFrame> f = frames_of(CanLayout{}, kPaperCodes, 5);
  std::sort(f.begin(), f.end(), [](const CanFrame& a, const CanFrame& b) { return a.id < b.id; });
  int perms = 0;
  do {
    CanReassembler r;
    const auto out = push_all(r, f);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].sample, kPaperCodes);
    ++perms;
  } while (std::next_permutation(f.begin(), f.end(),
                                 [](const CanFrame& a, const CanFrame& b) { return a.id < b.id; }));
  EXPECT_EQ(perms, 6);
}

TEST(CanLayout, InterleavedSetsReassemble) {
  std::mt19937 rng(2);
  CanReassembler r;
  // Sets n and n+1 interleaved: a0 b0 a1 b1 a2 b2 ... with random order inside each pair.
  std::vector<RawSample> samples;
  std::vector<CanFrame> frames;
  for (std::uint16_t c = 0; c < 200; c += 2) {
    const RawSample a = random_sample(rng), b = random_sample(rng);
    samples.push_back(a);
    samples.push_back(b);
    auto fa = frames_of(r.layout(), a, c), fb = frames_of(r.layout(), b, c + 1);
    for (int i = 0; i < 3; ++i) {
      if (rng() % 2) {
        frames.push_back(fa[i]);
        frames.push_back(fb[i]);
      } else {
        frames.push_back(fb[i]);
        frames.push_back(fa[i]);
      }
    }
  }
  const auto out = push_all(r, frames);
  ASSERT_EQ(out.size(), samples.size());
  for (const SampleSet& s : out) {
    EXPECT_EQ(s.sample, samples[s.counter]);
  }
  EXPECT_EQ(r.counters().sets_incomplete, 0u);
}

TEST(CanLayout, LostFramesDropTheSetAndAreCounted) {
  std::mt19937 rng(3);
  CanReassembler r;
  std::vector<CanFrame> frames;
  std::vector<std::uint16_t> lost;
  for (std::uint16_t c = 0; c < 1000; ++c) {
    auto f = frames_of(r.layout(), random_sample(rng), c);
    if (c % 10 == 3) {
      f.erase(f.begin() + static_cast<long>(rng() % 3));
      lost.push_back(c);
    }
    frames.insert(frames.end(), f.begin(), f.end());
  }
  const auto out = push_all(r, frames);
  EXPECT_EQ(out.size(), 1000u - lost.size());
  for (const SampleSet& s : out) {
    EXPECT_NE(s.counter % 10, 3);
  }
  // The last lost set may still be pending; flush reports it.
  r.flush();
  EXPECT_EQ(r.counters().sets_incomplete, lost.size());
  EXPECT_EQ(r.counters().sets_completed, out.size());
}

TEST(CanLayout, DuplicatesAreIgnoredAndCounted) {
  CanReassembler r;
  auto f = frames_of(r.layout(), kPaperCodes, 9);
  const std::vector<CanFrame> in = {f[0], f[0], f[1], f[2], f[2], f[1]};
  const auto out = push_all(r, in);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].sample, kPaperCodes);
  EXPECT_EQ(r.counters().duplicate_frames, 1u);  // f[0] twice before completion
  EXPECT_EQ(r.counters().late_frames, 2u);       // f[2], f[1] after completion
  EXPECT_EQ(r.counters().sets_incomplete, 0u);
  r.flush();
  EXPECT_EQ(r.counters().sets_incomplete, 0u);
}

TEST(CanLayout, MixedSetsAreDropped) {
  // Two sources with the same counter (or a corrupted frame): the set is dropped, not mixed.
  CanReassembler r;
  RawSample other = kPaperCodes;
  other.codes[4] ^= 0x0100;
  auto a = frames_of(r.layout(), kPaperCodes, 4);
  auto b = frames_of(r.layout(), other, 4);
  const auto out = push_all(r, {a[0], a[1], b[1], a[2]});
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(r.counters().sets_conflicting, 1u);
  EXPECT_EQ(r.counters().late_frames, 1u);  // a[2] belongs to the dropped set
  // The next set is fine.
  const auto next = push_all(r, frames_of(r.layout(), kPaperCodes, 5));
  ASSERT_EQ(next.size(), 1u);
}

TEST(CanLayout, ForeignAndMalformedFramesAreCounted) {
  CanReassembler r;
  auto f = frames_of(r.layout(), kPaperCodes, 1);
  CanFrame ext = f[0];
  ext.id |= kCanEffFlag;
  CanFrame rtr = f[1];
  rtr.id |= kCanRtrFlag;
  CanFrame shortf = f[2];
  shortf.dlc = 6;
  CanFrame other = f[0];
  other.id = 0x0FF;
  const auto status = pack_status(r.layout(), BoardStatus{});
  std::vector<CanFrame> in{ext, rtr, shortf, other};
  in.insert(in.end(), status.begin(), status.end());
  CanFrame command = f[0];
  command.id = r.layout().command_request_id();
  in.push_back(command);
  const auto out = push_all(r, in);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(r.counters().foreign_id, 4u + kStatusFrameCount);
  EXPECT_EQ(r.counters().bad_dlc, 1u);
  EXPECT_EQ(r.counters().frames, 5u + kStatusFrameCount);
  EXPECT_EQ(push_all(r, {f[0], f[1], f[2]}).size(), 1u);
}

TEST(CanLayout, CounterWrapWithReordering) {
  std::mt19937 rng(4);
  CanReassembler r;
  std::vector<CanFrame> frames;
  std::vector<std::uint16_t> want;
  for (std::uint32_t c = 65530; c < 65545; ++c) {
    const auto cc = static_cast<std::uint16_t>(c);
    want.push_back(cc);
    auto f = frames_of(r.layout(), kPaperCodes, cc);
    std::shuffle(f.begin(), f.end(), rng);
    frames.insert(frames.end(), f.begin(), f.end());
  }
  // Swap neighbouring frames across set boundaries too.
  for (std::size_t i = 2; i + 1 < frames.size(); i += 3) {
    std::swap(frames[i], frames[i + 1]);
  }
  std::vector<std::uint16_t> got;
  for (const SampleSet& s : push_all(r, frames)) {
    got.push_back(s.counter);
  }
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  EXPECT_EQ(got, want);
  EXPECT_EQ(r.counters().sets_incomplete, 0u);
}

TEST(CanLayout, StaleSetsAreDroppedPromptly) {
  CanReassembler r;
  auto f = frames_of(r.layout(), kPaperCodes, 100);
  push_all(r, {f[0], f[1]});  // frame 2 of set 100 lost
  for (std::uint16_t c = 101; c <= 100 + CanReassembler::kSlots; ++c) {
    push_all(r, frames_of(r.layout(), kPaperCodes, c));
  }
  EXPECT_EQ(r.counters().sets_incomplete, 0u);  // still within the window
  push_all(r, frames_of(r.layout(), kPaperCodes, 101 + CanReassembler::kSlots));
  EXPECT_EQ(r.counters().sets_incomplete, 1u);
  // The lost frame arriving now is late, not the start of a new set.
  push_all(r, {f[2]});
  EXPECT_EQ(r.counters().late_frames, 1u);
  r.flush();
  EXPECT_EQ(r.counters().sets_incomplete, 1u);
}

TEST(CanLayout, StatusRoundTrip) {
  std::mt19937 rng(5);
  const CanLayout l{0x321};
  for (int i = 0; i < 2000; ++i) {
    BoardStatus s;
    s.uptime_s = static_cast<std::uint32_t>(rng());
    s.samples = static_cast<std::uint32_t>(rng());
    s.uart_frames_dropped = static_cast<std::uint32_t>(rng());
    s.spi_faults = static_cast<std::uint32_t>(rng());
    s.firmware_version = static_cast<std::uint16_t>(rng());
    s.watchdog_resets = static_cast<std::uint16_t>(rng());
    s.sample_rate_hz = static_cast<std::uint16_t>(rng());
    s.calibration_state = static_cast<CalibrationState>(rng() % kCalibrationStateCount);
    s.clock_fallback = rng() % 2;
    s.sample_gap = rng() % 2;
    s.can_state = static_cast<CanState>(rng() % kCanStateCount);
    s.can_sets_dropped = static_cast<std::uint32_t>(rng());
    s.can_tx_aborted = static_cast<std::uint16_t>(rng());
    s.can_bus_off = static_cast<std::uint8_t>(rng());
    s.can_rx_overruns = static_cast<std::uint8_t>(rng());
    s.uart_rx_bytes = static_cast<std::uint32_t>(rng());
    s.uart_rx_overruns = static_cast<std::uint32_t>(rng());
    BoardStatus got;
    for (const CanFrame& f : pack_status(l, s)) {
      EXPECT_EQ(f.dlc, 8);
      EXPECT_TRUE(is_status_id(l, f.id));
      EXPECT_TRUE(unpack_status(l, f, got).ok());
    }
    EXPECT_EQ(got, s);
  }
}

TEST(CanLayout, StatusFrameBytes) {
  BoardStatus s;
  s.uptime_s = 0x01020304;
  s.samples = 0x0A0B0C0D;
  s.uart_frames_dropped = 7;
  s.spi_faults = 0x100;
  s.firmware_version = make_firmware_version(1, 2);
  s.watchdog_resets = 3;
  s.sample_rate_hz = 1000;
  s.calibration_state = CalibrationState::kBadCrc;
  s.clock_fallback = true;
  s.sample_gap = true;
  s.can_state = CanState::kListenOnly;
  s.can_sets_dropped = 0x01020304;
  s.can_tx_aborted = 0x0506;
  s.can_bus_off = 7;
  s.can_rx_overruns = 8;
  s.uart_rx_bytes = 0x11223344;
  s.uart_rx_overruns = 9;
  const auto f = pack_status(CanLayout{}, s);
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f[0].id, 0x103u);
  EXPECT_EQ(f[0].data, (std::array<std::uint8_t, 8>{4, 3, 2, 1, 0x0D, 0x0C, 0x0B, 0x0A}));
  EXPECT_EQ(f[1].data, (std::array<std::uint8_t, 8>{7, 0, 0, 0, 0, 1, 0, 0}));
  // flags: clock_fallback (bit 0), sample_gap (bit 1), can_state 4 in bits 4-6.
  EXPECT_EQ(f[2].data, (std::array<std::uint8_t, 8>{2, 1, 3, 0, 0xE8, 0x03, 2, 0x43}));
  EXPECT_EQ(f[3].id, 0x108u);
  EXPECT_EQ(f[3].data, (std::array<std::uint8_t, 8>{4, 3, 2, 1, 6, 5, 7, 8}));
  EXPECT_EQ(f[4].id, 0x109u);
  EXPECT_EQ(f[4].data, (std::array<std::uint8_t, 8>{0x44, 0x33, 0x22, 0x11, 9, 0, 0, 0}));
}

TEST(CanLayout, StatusRejectsBadFrames) {
  const CanLayout l;
  BoardStatus s;
  auto f = pack_status(l, s);
  BoardStatus into;
  CanFrame sample = pack_sample(l, kPaperCodes, 0)[0];
  EXPECT_EQ(unpack_status(l, sample, into).code(), StatusCode::kNotFound);
  CanFrame shortf = f[0];
  shortf.dlc = 4;
  EXPECT_EQ(unpack_status(l, shortf, into).code(), StatusCode::kInvalidArgument);
  CanFrame badcal = f[2];
  badcal.data[6] = 4;
  EXPECT_EQ(unpack_status(l, badcal, into).code(), StatusCode::kOutOfRange);
  for (std::uint8_t flags : {0x04, 0x08, 0x80, 0x50, 0x60, 0x70}) {  // undefined bit, state 5-7
    CanFrame badflags = f[2];
    badflags.data[7] = flags;
    EXPECT_EQ(unpack_status(l, badflags, into).code(), StatusCode::kOutOfRange) << int{flags};
  }
  CanFrame command = f[0];
  command.id = l.command_request_id();
  EXPECT_EQ(unpack_status(l, command, into).code(), StatusCode::kNotFound);
  EXPECT_EQ(into, BoardStatus{});  // nothing written by rejected frames
}

}  // namespace
}  // namespace ahrs
