// The host side of the command channel (board_client.hpp).
#include "ahrs/io/board_client.hpp"

#include <algorithm>
#include <chrono>
#include <random>

#include "ahrs/calibration_record.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/checksum.hpp"
#include "ahrs/hal/posix/serial_port.hpp"
#include "ahrs/hal/posix/socketcan.hpp"

namespace ahrs::io {
namespace {

constexpr std::string_view kReplyStart = "$GPRSP";

using Clock = std::chrono::steady_clock;

CalibrationState record_state(std::string_view s) {
  std::uint32_t v = 0;
  if (!parse_decimal(s, kCalibrationStateCount - 1, v)) return CalibrationState::kBadCrc;
  return static_cast<CalibrationState>(v);
}

}  // namespace

std::string_view explain(CommandError e) {
  switch (e) {
    case CommandError::kNone:
      return "no error";
    case CommandError::kMalformed:
      return "the board could not read the command (corrupted on the line?)";
    case CommandError::kOversized:
      return "the command was longer than a sentence may be";
    case CommandError::kOutOfOrder:
      return "a command or chunk arrived out of order";
    case CommandError::kReplayed:
      return "the board saw this command's sequence number already";
    case CommandError::kRange:
      return "an argument is outside its range";
    case CommandError::kState:
      return "the board is not in a state that allows it";
    case CommandError::kCrc:
      return "the data did not match its CRC-32";
    case CommandError::kRecord:
      return "the record failed the board's checks (magic, version, ranges)";
    case CommandError::kFlash:
      return "the board's flash failed to erase, program or read";
    case CommandError::kNoRecord:
      return "the board has no valid calibration record";
    case CommandError::kBusy:
      return "the board's reply link was busy";
  }
  return "unknown reason";
}

BoardClient::BoardClient(hal::CanBus& bus, std::uint16_t base_id, std::string name)
    : BoardClient(std::move(name)) {
  bus_ = &bus;
  base_id_ = base_id;
}

BoardClient::BoardClient(hal::ByteStream& link, std::string name) : BoardClient(std::move(name)) {
  link_ = &link;
}

BoardClient::BoardClient(std::string name) : name_(std::move(name)) {
  // A fresh start of the sequence: INFO (sent first by open_serial) resets the board's window,
  // and a random start keeps two runs of the host apart on a board that saw the first.
  std::random_device rd;
  seq_ = static_cast<std::uint16_t>(rd());
}

BoardClient::~BoardClient() = default;

host::Expected<std::unique_ptr<BoardClient>> BoardClient::open_serial(const std::string& path,
                                                                      std::uint32_t baud) {
  auto port = std::make_unique<hal::posix::SerialPort>();
  hal::posix::SerialOptions so;
  so.baud = baud;
  if (Status s = port->open(path, so); !s.ok()) return host::Error{s.code(), port->error_text()};
  auto client = std::make_unique<BoardClient>(*port, path);
  client->owned_ = std::move(port);
  return client;
}

host::Expected<std::unique_ptr<BoardClient>> BoardClient::open_can(const std::string& interface,
                                                                   std::uint16_t base_id) {
  auto can = std::make_unique<hal::posix::SocketCan>();
  hal::posix::SocketCanOptions co;
  co.error_frames = false;
  co.filters = {{.id = CanLayout{base_id}.command_response_id()}};
  if (Status s = can->open(interface, co); !s.ok()) {
    return host::Error{s.code(),
                       "cannot open CAN interface " + interface + ": " + can->error_text()};
  }
  auto client = std::make_unique<BoardClient>(*can, base_id, interface);
  client->owned_bus_ = std::move(can);
  return client;
}

host::Expected<void> BoardClient::send_sentence(std::span<const char> sentence) {
  if (bus_ != nullptr) {
    std::array<CanSegment, kMaxCanSegments> seg{};
    const std::size_t n = segment_sentence({sentence.data(), sentence.size()}, ++can_counter_, seg);
    for (std::size_t i = 0; i < n; ++i) {
      const ahrs::CanFrame f{CanLayout{base_id_}.command_request_id(), seg[i].dlc, seg[i].data};
      if (!bus_->send(hal::to_hal(f)).ok()) {
        return host::Error{StatusCode::kUnavailable, name_ + ": cannot send to the board"};
      }
    }
    return {};
  }
  std::span<const std::byte> bytes = std::as_bytes(sentence);
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms_);
  while (!bytes.empty()) {
    const Result<std::size_t> w = link_->write(bytes);
    if (!w.ok()) return host::Error{StatusCode::kUnavailable, name_ + ": cannot send to the board"};
    bytes = bytes.subspan(*w);
    if (!bytes.empty() && Clock::now() > deadline) {
      return host::Error{StatusCode::kDeadlineExceeded, name_ + ": the link does not take data"};
    }
  }
  if (auto* port = dynamic_cast<hal::posix::SerialPort*>(link_)) (void)port->flush(timeout_ms_);
  return {};
}

host::Expected<void> BoardClient::receive(std::uint32_t timeout_ms,
                                          std::vector<std::string>& replies) {
  if (bus_ != nullptr) {
    const Result<hal::CanFrame> f = bus_->receive(timeout_ms);
    if (f.ok()) {
      const ahrs::CanFrame p = hal::to_proto(*f);
      if (p.id == CanLayout{base_id_}.command_response_id() &&
          can_rx_.push(p.dlc, std::span<const std::uint8_t, 8>(p.data)).complete) {
        replies.emplace_back(can_rx_.line());
      }
    } else if (f.status().code() != StatusCode::kDeadlineExceeded) {
      return host::Error{StatusCode::kUnavailable, name_ + ": the CAN interface went away"};
    }
    return {};
  }
  std::array<std::byte, 512> buf{};
  const Result<std::size_t> n = link_->read(buf, timeout_ms);
  if (n.ok()) {
    take_bytes(std::span<const std::byte>(buf.data(), *n), replies);
  } else if (n.status().code() != StatusCode::kDeadlineExceeded) {
    return host::Error{StatusCode::kUnavailable, name_ + ": the link went away"};
  }
  return {};
}

void BoardClient::take_bytes(std::span<const std::byte> bytes, std::vector<std::string>& replies) {
  std::size_t pass_from = 0;  // bytes[pass_from, i) go to the sink
  const auto pass = [&](std::size_t end) {
    if (on_other_bytes_ && end > pass_from)
      on_other_bytes_(bytes.subspan(pass_from, end - pass_from));
    pass_from = end;
  };
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const char c = static_cast<char>(bytes[i]);
    if (in_reply_) {
      pass_from = i + 1;
      if (c == '$') {  // a new sentence inside the reply: the reply was cut
        in_reply_ = false;
        reply_.clear();
      } else if (c == '\n') {
        in_reply_ = false;
        if (!reply_.empty() && reply_.back() == '\r') reply_.pop_back();
        replies.push_back(std::move(reply_));
        reply_.clear();
        continue;
      } else {
        if (reply_.size() < kMaxSentenceLength) reply_ += c;
        continue;
      }
    }
    if (!head_.empty() || c == '$') {
      if (head_.empty()) pass(i);
      head_ += c;
      pass_from = i + 1;
      if (kReplyStart.substr(0, head_.size()) != head_) {
        if (on_other_bytes_) on_other_bytes_(std::as_bytes(std::span(head_.data(), head_.size())));
        head_.clear();
      } else if (head_.size() == kReplyStart.size()) {
        in_reply_ = true;
        reply_ = head_;
        head_.clear();
      }
    }
  }
  if (!in_reply_ && head_.empty()) pass(bytes.size());
}

host::Expected<std::string> BoardClient::await_reply(std::uint16_t seq, std::string_view verb) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms_);
  std::vector<std::string> replies;
  while (true) {
    for (std::string& line : replies) {
      const ReplyView r = parse_reply(line);
      if (r.valid && ((r.has_seq && r.seq == seq && r.verb == verb) || !r.has_seq)) {
        return std::move(line);
      }
    }
    replies.clear();
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    if (auto r = receive(static_cast<std::uint32_t>(left.count()), replies); !r) {
      return host::Error{r.error().code,
                         r.error().message + " while waiting for " + std::string(verb)};
    }
  }
  return host::Error{StatusCode::kDeadlineExceeded,
                     name_ + ": the board did not answer " + std::string(verb) + " within " +
                         std::to_string(timeout_ms_) + " ms (is it an ahrs board, on this " +
                         "port, at this baud rate, with firmware 0.3 or later?)"};
}

host::Expected<std::vector<std::string>> BoardClient::transact(Command c) {
  if (!synced_ && c.verb != CommandVerb::kInfo) {
    // The board's sequence window may still hold a previous host's numbers: INFO restarts it.
    if (auto i = transact({.verb = CommandVerb::kInfo}); !i) return i.error();
  }
  c.seq = ++seq_;
  std::array<char, kMaxSentenceLength> out{};
  const std::size_t n = encode_command(c, out);
  if (n == 0) return host::Error{StatusCode::kInternal, "command does not fit a sentence"};
  if (auto sent = send_sentence(std::span<const char>(out.data(), n)); !sent) return sent.error();
  const std::string verb = to_string(c.verb);
  host::Expected<std::string> line = await_reply(c.seq, verb);
  if (!line) return line.error();
  const ReplyView r = parse_reply(*line);
  if (!r.ok) {
    return host::Error{StatusCode::kFailedPrecondition,
                       name_ + ": the board refused " + verb + ": " + std::string(r.error_token) +
                           " (" + std::string(explain(r.error)) + ")"};
  }
  if (c.verb == CommandVerb::kInfo) synced_ = true;
  std::vector<std::string> fields;
  for (std::size_t i = 0; i < r.field_count; ++i) fields.emplace_back(r.fields[i]);
  return fields;
}

host::Expected<BoardInfo> BoardClient::info() {
  auto f = transact({.verb = CommandVerb::kInfo});
  if (!f) return f.error();
  if (f->size() != 4) return host::Error{StatusCode::kDataLoss, name_ + ": INFO reply malformed"};
  return BoardInfo{(*f)[0], (*f)[1], (*f)[2], record_state((*f)[3])};
}

host::Expected<BoardSettings> BoardClient::status() {
  auto f = transact({.verb = CommandVerb::kStatus});
  if (!f) return f.error();
  BoardSettings s;
  if (f->size() != 11 || !parse_decimal((*f)[0], kMaxCommandRateHz, s.rate_hz)) {
    return host::Error{StatusCode::kDataLoss, name_ + ": STATUS reply malformed"};
  }
  s.form = (*f)[1] == "PAPER" ? FrameForm::kPaper : FrameForm::kChecked;
  s.uart_output = (*f)[2] == "ON";
  s.can_output = (*f)[3] == "ON";
  s.record = record_state((*f)[4]);
  for (std::size_t i = 0; i < s.counters.size(); ++i) {
    (void)parse_decimal((*f)[5 + i], 0xFFFFU, s.counters[i]);
  }
  return s;
}

host::Expected<void> BoardClient::set_rate(std::uint32_t rate_hz) {
  auto f = transact({.verb = CommandVerb::kRate, .value = rate_hz});
  if (!f) return f.error();
  return {};
}

host::Expected<void> BoardClient::set_form(FrameForm form) {
  auto f = transact({.verb = CommandVerb::kForm, .value = form == FrameForm::kPaper ? 1U : 0U});
  if (!f) return f.error();
  return {};
}

host::Expected<void> BoardClient::set_uart_output(bool on) {
  auto f = transact({.verb = CommandVerb::kUart, .value = on ? 1U : 0U});
  if (!f) return f.error();
  return {};
}

host::Expected<void> BoardClient::set_can_output(bool on) {
  auto f = transact({.verb = CommandVerb::kCan, .value = on ? 1U : 0U});
  if (!f) return f.error();
  return {};
}

host::Expected<void> BoardClient::write_calibration(const Calibration& cal) {
  std::array<std::byte, kRecordSize> rec{};
  if (Status s = cal.validate(); !s.ok()) {
    return host::Error{s.code(), "the calibration is not valid: " + std::string(s.str())};
  }
  if (!serialize(cal, rec).ok()) return host::Error{StatusCode::kInternal, "serialize failed"};
  auto b = transact({.verb = CommandVerb::kWriteBegin,
                     .value = kRecordSize,
                     .crc = crc32(std::span<const std::byte>(rec))});
  if (!b) return b.error();
  for (std::size_t off = 0; off < rec.size(); off += kRecordChunkBytes) {
    Command c{.verb = CommandVerb::kWriteData, .value = static_cast<std::uint32_t>(off)};
    c.data_len = static_cast<std::uint8_t>(std::min(kRecordChunkBytes, rec.size() - off));
    std::copy_n(rec.begin() + static_cast<std::ptrdiff_t>(off), c.data_len, c.data.begin());
    c.crc = crc32(std::span<const std::byte>(c.data.data(), c.data_len));
    auto d = transact(c);
    if (!d) return d.error();
  }
  // The erase takes up to 0.5 s on the chip.
  const std::uint32_t t = timeout_ms_;
  timeout_ms_ = std::max<std::uint32_t>(t, 3000);
  auto e = transact({.verb = CommandVerb::kWriteEnd});
  timeout_ms_ = t;
  if (!e) return e.error();
  auto back = read_record();
  if (!back) return back.error();
  if (!std::equal(back->begin(), back->end(), rec.begin(), rec.end())) {
    return host::Error{StatusCode::kDataLoss,
                       name_ + ": the record read back differs from the one written"};
  }
  return {};
}

host::Expected<std::vector<std::byte>> BoardClient::read_record() {
  std::vector<std::byte> out;
  for (std::uint32_t off = 0; off < kRecordSize; off += kRecordChunkBytes) {
    auto f = transact({.verb = CommandVerb::kRead, .value = off});
    if (!f) {
      if (f.error().message.find(": norecord ") != std::string::npos) {
        return host::Error{StatusCode::kNotFound, name_ + ": the board has no calibration record"};
      }
      return f.error();
    }
    std::array<std::byte, kRecordChunkBytes> chunk{};
    std::size_t n = 0;
    std::uint32_t got_off = 0;
    std::uint32_t crc = 0;
    if (f->size() != 3 || !parse_decimal((*f)[0], kRecordSize, got_off) || got_off != off ||
        !parse_hex_bytes((*f)[1], chunk, n) || !parse_hex32((*f)[2], crc) ||
        crc32(std::span<const std::byte>(chunk.data(), n)) != crc ||
        n != std::min<std::size_t>(kRecordChunkBytes, kRecordSize - off)) {
      return host::Error{StatusCode::kDataLoss, name_ + ": READ " + std::to_string(off) +
                                                    ": reply malformed or corrupted"};
    }
    out.insert(out.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
  }
  return out;
}

host::Expected<Calibration> BoardClient::read_calibration() {
  auto rec = read_record();
  if (!rec) return rec.error();
  const Result<Calibration> c = deserialize(*rec);
  if (!c.ok()) {
    return host::Error{StatusCode::kDataLoss,
                       name_ + ": the board's record does not decode: " + c.status().str()};
  }
  return *c;
}

host::Expected<void> BoardClient::reboot() {
  auto f = transact({.verb = CommandVerb::kReboot});
  if (!f) return f.error();
  return {};
}

}  // namespace ahrs::io
