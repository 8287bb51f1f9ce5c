// libFuzzer target for whole recorded logs as `ahrs replay` reads them (host/io
// open_log_source): format detection, line splitting and buffering, gzip, raw and candump lines,
// "#link-down" marks.
//
// The input is the file. The source is polled to its end (bounded: a poll that neither delivers
// nor ends is a hang). Then, by the detected format:
//   - plain bytes (input not gzip): the bytes delivered are the file, in order;
//   - raw log: what was delivered, written again with RawLogWriter (chunks and link-down marks)
//     and read back, is delivered the same (bytes per receive time, link marks in place);
//   - candump log: every frame delivered, written again with format_candump_line and read back,
//     is delivered the same.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ahrs/io/candump_log.hpp"
#include "ahrs/io/raw_log.hpp"
#include "ahrs/io/source.hpp"
#include "fuzz_support.hpp"

namespace {

using ahrs::io::SourceKind;

constexpr std::string_view kRecorded = "recorded: ";

// What a source delivered, with consecutive byte chunks of the same time merged (the writer
// splits long chunks over several lines with one time).
struct Event {
  enum class Kind { kBytes, kCan, kLink } kind;
  std::int64_t t_us;
  std::string bytes;  // kBytes: the data; kLink: the message; kCan: the interface
  ahrs::hal::CanFrame frame{};
  bool error_frame = false;
  bool up = false;

  bool operator==(const Event& o) const {
    return kind == o.kind && t_us == o.t_us && bytes == o.bytes && frame == o.frame &&
           error_frame == o.error_frame && up == o.up;
  }
};

class Collector final : public ahrs::io::ChunkHandler {
 public:
  void on_bytes(std::int64_t t_us, std::span<const char> bytes) override {
    if (!events.empty() && events.back().kind == Event::Kind::kBytes &&
        events.back().t_us == t_us) {
      events.back().bytes.append(bytes.data(), bytes.size());
      return;
    }
    events.push_back({Event::Kind::kBytes, t_us, std::string(bytes.data(), bytes.size())});
  }
  void on_can(std::int64_t t_us, const ahrs::hal::CanFrame& frame, bool error_frame,
              std::string_view interface) override {
    events.push_back({Event::Kind::kCan, t_us, std::string(interface), frame, error_frame});
  }
  void on_link(bool up, std::int64_t t_us, std::string_view message) override {
    events.push_back({Event::Kind::kLink, t_us, std::string(message), {}, false, up});
  }
  std::vector<Event> events;
};

struct Replay {
  SourceKind kind = SourceKind::kPlainBytes;
  bool complete = false;  // read to the end without a read error
  std::vector<Event> events;
};

Replay replay(const std::string& path, std::size_t file_size) {
  Replay r;
  ahrs::host::Expected<std::unique_ptr<ahrs::io::FrameSource>> opened =
      ahrs::io::open_log_source(path, ahrs::io::LogOptions{});
  if (!opened) return r;
  const std::unique_ptr<ahrs::io::FrameSource> src = std::move(*opened);
  r.kind = src->kind();
  Collector c;
  // Every poll consumes at least one line or block; more polls than bytes (+ slack) is a hang.
  for (std::size_t polls = 0; polls < file_size + 16; ++polls) {
    const ahrs::host::Expected<void> s = src->poll(c, 0);
    if (s.code() == ahrs::StatusCode::kOutOfRange) {
      r.complete = true;
      r.events = std::move(c.events);
      return r;
    }
    if (!s.ok()) return r;  // a read error (a corrupt gzip stream): nothing to compare
  }
  FUZZ_CHECK(false, "the log source did not reach the end of a " + std::to_string(file_size) +
                        "-byte file");
  return r;
}

void check_ok(const ahrs::host::Expected<void>& r) { FUZZ_CHECK(r.ok(), r.message()); }

std::string rewrite_raw(const std::vector<Event>& events, const std::string& path) {
  ahrs::io::RawLogWriter w;
  check_ok(w.open(path, "source=fuzz"));
  for (const Event& e : events) {
    if (e.kind == Event::Kind::kBytes) {
      check_ok(w.write(e.t_us, std::span<const char>(e.bytes.data(), e.bytes.size())));
    } else {
      FUZZ_CHECK(e.kind == Event::Kind::kLink && !e.up && e.bytes.starts_with(kRecorded),
                 "a raw log delivered an unexpected event: " + e.bytes);
      check_ok(w.write_link_down(e.t_us, std::string_view(e.bytes).substr(kRecorded.size())));
    }
  }
  check_ok(w.flush());
  check_ok(w.close());
  return path;
}

void rewrite_candump(const std::vector<Event>& events, ahrs::fuzz::MemFile& out) {
  std::string text;
  for (const Event& e : events) {
    FUZZ_CHECK(e.kind == Event::Kind::kCan, "a candump log delivered a non-CAN event");
    ahrs::io::format_candump_line(e.t_us, e.bytes, e.frame, e.error_frame, text);
  }
  out.set(text);
}

std::string describe(const Event& e) {
  return "event kind " + std::to_string(static_cast<int>(e.kind)) + " t " + std::to_string(e.t_us) +
         " '" + e.bytes.substr(0, 60) + "'";
}

void check_same(const std::vector<Event>& a, const std::vector<Event>& b) {
  FUZZ_CHECK(a.size() == b.size(), "events: " + std::to_string(a.size()) + " read, " +
                                       std::to_string(b.size()) + " after the rewrite");
  for (std::size_t i = 0; i < a.size(); ++i) {
    FUZZ_CHECK(a[i] == b[i],
               "event " + std::to_string(i) + ": " + describe(a[i]) + " vs " + describe(b[i]));
  }
}

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static ahrs::fuzz::MemFile in("fuzz-log-in");
  static ahrs::fuzz::MemFile out("fuzz-log-out");
  const std::string_view text = ahrs::fuzz::as_text(data, size);
  in.set(text);
  const Replay first = replay(in.path(), size);
  if (!first.complete) return 0;
  const bool gzip = size >= 2 && data[0] == 0x1F && data[1] == 0x8B;
  switch (first.kind) {
    case SourceKind::kPlainBytes: {
      if (gzip) break;
      std::string all;
      for (const Event& e : first.events) {
        FUZZ_CHECK(e.kind == Event::Kind::kBytes && e.t_us == 0, describe(e));
        all += e.bytes;
      }
      FUZZ_CHECK(all == text, "plain bytes delivered differ from the file");
      break;
    }
    case SourceKind::kRawLog: {
      rewrite_raw(first.events, out.path());
      const Replay second = replay(out.path(), out.get().size());
      FUZZ_CHECK(second.complete && second.kind == SourceKind::kRawLog, "rewritten raw log");
      check_same(first.events, second.events);
      break;
    }
    case SourceKind::kCandumpLog: {
      rewrite_candump(first.events, out);
      if (first.events.empty()) break;  // nothing written: an empty file is plain bytes
      const Replay second = replay(out.path(), out.get().size());
      FUZZ_CHECK(second.complete && second.kind == SourceKind::kCandumpLog, "rewritten candump");
      check_same(first.events, second.events);
      break;
    }
    default:
      FUZZ_CHECK(false, "a log source of a live kind");
  }
  return 0;
}
