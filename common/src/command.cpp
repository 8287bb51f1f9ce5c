// The command protocol's parser and encoders (command.hpp, docs/protocol.md).
#include "ahrs/command.hpp"

#include "ahrs/checksum.hpp"

namespace ahrs {
namespace {

constexpr std::array<const char*, kCommandVerbCount> kVerbNames{
    "INFO", "STATUS", "RATE", "FORM", "UART", "CAN", "WBEGIN", "WDATA", "WEND", "READ", "REBOOT"};

/// s[pos, pos + n) clamped to s: string_view::substr() may throw, which the board cannot link.
constexpr std::string_view sub(std::string_view s, std::size_t pos,
                               std::size_t n = std::string_view::npos) {
  if (pos > s.size()) pos = s.size();
  if (n > s.size() - pos) n = s.size() - pos;
  return {s.data() + pos, n};
}

/// Splits `s` at commas into `out`; returns the count, or out.size() + 1 when there are more.
std::size_t split_fields(std::string_view s, std::span<std::string_view> out) {
  std::size_t n = 0;
  while (true) {
    const std::size_t comma = s.find(',');
    if (n == out.size()) return out.size() + 1;
    out[n++] = sub(s, 0, comma);
    if (comma == std::string_view::npos) return n;
    s.remove_prefix(comma + 1);
  }
}

/// Checks "$<id>,...*HH" and returns the body between "$<id>," and '*'; false when malformed.
bool sentence_body(std::string_view line, std::string_view id, std::string_view& body) {
  if (line.size() < id.size() + 5 || line[0] != '$') return false;
  const std::size_t star = line.size() - 3;
  if (line[star] != '*') return false;
  const int hi = hex_value(line[star + 1]);
  const int lo = hex_value(line[star + 2]);
  if (hi < 0 || lo < 0) return false;
  const std::string_view inner = sub(line, 1, star - 1);
  if (nmea_checksum(inner) != static_cast<std::uint8_t>(hi * 16 + lo)) return false;
  if (sub(inner, 0, id.size()) != id || inner.size() <= id.size() || inner[id.size()] != ',') {
    return false;
  }
  body = sub(inner, id.size() + 1);
  return body.find('*') == std::string_view::npos && body.find('$') == std::string_view::npos;
}

bool find_verb(std::string_view s, CommandVerb& v) {
  for (std::size_t i = 0; i < kVerbNames.size(); ++i) {
    if (s == kVerbNames[i]) {
      v = static_cast<CommandVerb>(i);
      return true;
    }
  }
  return false;
}

bool parse_switch(std::string_view s, std::string_view one, std::string_view zero,
                  std::uint32_t& out) {
  if (s == one) {
    out = 1;
    return true;
  }
  if (s == zero) {
    out = 0;
    return true;
  }
  return false;
}

/// Arguments of `c.verb` from `args`; the error (kMalformed, kRange) or kNone.
CommandError parse_args(std::span<const std::string_view> args, Command& c) {
  const auto want = [&](std::size_t n) { return args.size() == n; };
  switch (c.verb) {
    case CommandVerb::kInfo:
    case CommandVerb::kStatus:
    case CommandVerb::kWriteEnd:
    case CommandVerb::kReboot:
      return want(0) ? CommandError::kNone : CommandError::kMalformed;
    case CommandVerb::kRate:
      if (!want(1) || !parse_decimal(args[0], 0xFFFFFFFFU, c.value))
        return CommandError::kMalformed;
      return c.value >= kMinCommandRateHz && c.value <= kMaxCommandRateHz ? CommandError::kNone
                                                                          : CommandError::kRange;
    case CommandVerb::kForm:
      return want(1) && parse_switch(args[0], "PAPER", "CHECKED", c.value)
                 ? CommandError::kNone
                 : CommandError::kMalformed;
    case CommandVerb::kUart:
    case CommandVerb::kCan:
      return want(1) && parse_switch(args[0], "ON", "OFF", c.value) ? CommandError::kNone
                                                                    : CommandError::kMalformed;
    case CommandVerb::kWriteBegin:
      return want(2) && parse_decimal(args[0], 0xFFFFFFFFU, c.value) && parse_hex32(args[1], c.crc)
                 ? CommandError::kNone
                 : CommandError::kMalformed;
    case CommandVerb::kWriteData: {
      std::size_t n = 0;
      if (!want(3) || !parse_decimal(args[0], 0xFFFFFFFFU, c.value) ||
          !parse_hex_bytes(args[1], c.data, n) || n == 0 || !parse_hex32(args[2], c.crc)) {
        return CommandError::kMalformed;
      }
      c.data_len = static_cast<std::uint8_t>(n);
      return CommandError::kNone;
    }
    case CommandVerb::kRead:
      return want(1) && parse_decimal(args[0], 0xFFFFFFFFU, c.value) ? CommandError::kNone
                                                                     : CommandError::kMalformed;
  }
  return CommandError::kMalformed;
}

/// Appends `s` at `pos` of `out`; false when it does not fit.
bool append(std::span<char> out, std::size_t& pos, std::string_view s) {
  if (pos + s.size() > out.size()) return false;
  for (char ch : s) out[pos++] = ch;
  return true;
}

/// Decimal text of v into buf (no terminator); returns the view.
std::string_view decimal(std::uint32_t v, std::array<char, 10>& buf) {
  std::size_t i = buf.size();
  do {
    buf[--i] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  return {buf.data() + i, buf.size() - i};
}

std::string_view hex32(std::uint32_t v, std::array<char, 10>& buf) {
  for (int i = 0; i < 8; ++i) buf[static_cast<std::size_t>(i)] = hex_digit(v >> (28 - 4 * i));
  return {buf.data(), 8};
}

/// "*HH\r\n" after the sentence in out[0..pos); false when it does not fit.
bool close_sentence(std::span<char> out, std::size_t& pos) {
  if (pos + 5 > out.size()) return false;
  const std::uint8_t sum = nmea_checksum(std::span<const char>(out.data() + 1, pos - 1));
  out[pos++] = '*';
  out[pos++] = hex_digit(sum >> 4U);
  out[pos++] = hex_digit(sum);
  out[pos++] = '\r';
  out[pos++] = '\n';
  return true;
}

}  // namespace

const char* to_string(CommandVerb v) {
  const auto i = static_cast<std::size_t>(v);
  return i < kVerbNames.size() ? kVerbNames[i] : "?";
}

const char* to_string(CommandError e) {
  switch (e) {
    case CommandError::kNone:
      return "none";
    case CommandError::kMalformed:
      return "syntax";
    case CommandError::kOversized:
      return "length";
    case CommandError::kOutOfOrder:
      return "order";
    case CommandError::kReplayed:
      return "replay";
    case CommandError::kRange:
      return "range";
    case CommandError::kState:
      return "state";
    case CommandError::kCrc:
      return "crc";
    case CommandError::kRecord:
      return "record";
    case CommandError::kFlash:
      return "flash";
    case CommandError::kNoRecord:
      return "norecord";
    case CommandError::kBusy:
      return "busy";
  }
  return "?";
}

bool parse_decimal(std::string_view s, std::uint32_t max, std::uint32_t& out) {
  if (s.empty() || s.size() > 10) return false;
  std::uint64_t v = 0;
  for (char ch : s) {
    if (ch < '0' || ch > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(ch - '0');
  }
  if (v > max) return false;
  out = static_cast<std::uint32_t>(v);
  return true;
}

bool parse_hex32(std::string_view s, std::uint32_t& out) {
  if (s.size() != 8) return false;
  std::uint32_t v = 0;
  for (char ch : s) {
    const int d = hex_value(ch);
    if (d < 0) return false;
    v = (v << 4U) | static_cast<std::uint32_t>(d);
  }
  out = v;
  return true;
}

bool parse_hex_bytes(std::string_view s, std::span<std::byte> out, std::size_t& n) {
  if (s.size() % 2 != 0 || s.size() / 2 > out.size()) return false;
  for (std::size_t i = 0; i < s.size(); i += 2) {
    const int hi = hex_value(s[i]);
    const int lo = hex_value(s[i + 1]);
    if (hi < 0 || lo < 0) return false;
    out[i / 2] = static_cast<std::byte>(hi * 16 + lo);
  }
  n = s.size() / 2;
  return true;
}

ParsedCommand parse_command(std::string_view line) {
  ParsedCommand p;
  p.error = CommandError::kMalformed;
  if (line.size() + 2 > kMaxSentenceLength) {
    p.error = CommandError::kOversized;
    return p;
  }
  std::string_view body;
  if (!sentence_body(line, "GPCMD", body)) return p;
  // seq, verb and at most 3 arguments.
  std::array<std::string_view, 5> f{};
  const std::size_t n = split_fields(body, f);
  if (n < 2 || n > f.size()) return p;
  std::uint32_t seq = 0;
  if (!parse_decimal(f[0], 0xFFFFU, seq)) return p;
  p.has_seq = true;
  p.command.seq = static_cast<std::uint16_t>(seq);
  if (!find_verb(f[1], p.command.verb)) return p;
  p.has_verb = true;
  p.error = parse_args(std::span<const std::string_view>(f.data() + 2, n - 2), p.command);
  return p;
}

std::size_t encode_command(const Command& c, std::span<char> out) {
  std::size_t pos = 0;
  std::array<char, 10> num{};
  bool ok = append(out, pos, "$GPCMD,") && append(out, pos, decimal(c.seq, num)) &&
            append(out, pos, ",") && append(out, pos, to_string(c.verb));
  const auto arg = [&](std::string_view s) {
    ok = ok && append(out, pos, ",") && append(out, pos, s);
  };
  switch (c.verb) {
    case CommandVerb::kRate:
    case CommandVerb::kRead:
      arg(decimal(c.value, num));
      break;
    case CommandVerb::kForm:
      arg(c.value != 0 ? "PAPER" : "CHECKED");
      break;
    case CommandVerb::kUart:
    case CommandVerb::kCan:
      arg(c.value != 0 ? "ON" : "OFF");
      break;
    case CommandVerb::kWriteBegin:
      arg(decimal(c.value, num));
      arg(hex32(c.crc, num));
      break;
    case CommandVerb::kWriteData: {
      arg(decimal(c.value, num));
      ok = ok && append(out, pos, ",");
      for (std::size_t i = 0; i < c.data_len && i < c.data.size(); ++i) {
        const auto b = static_cast<unsigned>(c.data[i]);
        const char hx[2] = {hex_digit(b >> 4U), hex_digit(b)};
        ok = ok && append(out, pos, std::string_view(hx, 2));
      }
      arg(hex32(c.crc, num));
      break;
    }
    default:
      break;
  }
  if (!ok || !close_sentence(out, pos)) return 0;
  return pos;
}

LineAssembler::Event LineAssembler::push(char c) {
  if (done_) {
    done_ = false;
    len_ = 0;
  }
  if (c == '\n') {
    if (skipping_) {
      skipping_ = false;
      len_ = 0;
      return Event::kNone;
    }
    if (len_ > 0 && buf_[len_ - 1] == '\r') --len_;
    if (len_ == 0) return Event::kNone;
    done_ = true;
    return Event::kLine;
  }
  if (skipping_) return Event::kNone;
  // A full buffer and no LF yet: longer than any sentence (parse_command() rejects the few
  // lines that fit the buffer but not kMaxSentenceLength with their CR LF).
  if (len_ == buf_.size()) {
    skipping_ = true;
    len_ = 0;
    return Event::kOversized;
  }
  buf_[len_++] = c;
  return Event::kNone;
}

CommandError SequenceWindow::check(std::uint16_t seq, CommandVerb verb) {
  if (!started_ || verb == CommandVerb::kInfo) {
    started_ = true;
    last_ = seq;
    return CommandError::kNone;
  }
  const auto ahead = static_cast<std::uint16_t>(seq - last_);
  if (ahead == 0) return CommandError::kReplayed;
  if (ahead > 0x7FFFU) return CommandError::kOutOfOrder;
  last_ = seq;
  return CommandError::kNone;
}

ReplyWriter::ReplyWriter(std::uint16_t seq, bool has_seq, std::string_view verb) {
  // "$GPRSP,<seq>,<verb>" then ",OK" and the fields; an error reply goes back to head_len_.
  std::array<char, 10> num{};
  overflow_ = !append(buf_, len_, "$GPRSP,") ||
              !append(buf_, len_, has_seq ? decimal(seq, num) : std::string_view("-")) ||
              !append(buf_, len_, ",") || !append(buf_, len_, verb);
  head_len_ = len_;
  overflow_ = overflow_ || !append(buf_, len_, ",OK");
}

void ReplyWriter::field(std::string_view text) {
  overflow_ = overflow_ || !append(buf_, len_, ",") || !append(buf_, len_, text);
}

void ReplyWriter::field_u32(std::uint32_t v) {
  std::array<char, 10> num{};
  field(decimal(v, num));
}

void ReplyWriter::field_hex32(std::uint32_t v) {
  std::array<char, 10> num{};
  field(hex32(v, num));
}

void ReplyWriter::field_bytes(std::span<const std::byte> bytes) {
  overflow_ = overflow_ || !append(buf_, len_, ",");
  for (std::byte b : bytes) {
    const auto u = static_cast<unsigned>(b);
    const char hx[2] = {hex_digit(u >> 4U), hex_digit(u)};
    overflow_ = overflow_ || !append(buf_, len_, std::string_view(hx, 2));
  }
}

std::string_view ReplyWriter::finish_ok() {
  // Room for "*HH\r\n" must remain: the sentence with them is at most kMaxSentenceLength.
  if (overflow_ || !close_sentence(buf_, len_)) return {};
  return {buf_.data(), len_};
}

std::string_view ReplyWriter::finish_error(CommandError e) {
  len_ = head_len_;
  if (!append(buf_, len_, ",ERR,") || !append(buf_, len_, to_string(e)) ||
      !close_sentence(buf_, len_)) {
    return {};
  }
  return {buf_.data(), len_};
}

std::size_t segment_sentence(std::string_view sentence, std::uint8_t counter,
                             std::span<CanSegment> out) {
  if (sentence.empty() || sentence.size() > kMaxSentenceLength) return 0;
  const std::size_t n = (sentence.size() + kCanSegmentBytes - 1) / kCanSegmentBytes;
  if (n > out.size()) return 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string_view part = sub(sentence, i * kCanSegmentBytes, kCanSegmentBytes);
    CanSegment& f = out[i];
    f.data = {};
    f.data[0] = static_cast<std::uint8_t>(((counter & 0xFU) << 4U) | (i & 0xFU));
    for (std::size_t k = 0; k < part.size(); ++k)
      f.data[1 + k] = static_cast<std::uint8_t>(part[k]);
    f.dlc = static_cast<std::uint8_t>(1 + part.size());
  }
  return n;
}

CanPushResult CanSentenceAssembler::push(std::uint8_t dlc, std::span<const std::uint8_t, 8> data) {
  CanPushResult r;
  if (dlc < 2 || dlc > 8) {
    active_ = false;
    r.error = CommandError::kMalformed;
    return r;
  }
  const std::uint8_t counter = data[0] >> 4U;
  const std::uint8_t index = data[0] & 0xFU;
  if (index == 0) {
    r.dropped_previous = active_;
    active_ = true;
    counter_ = counter;
    next_index_ = 0;
    len_ = 0;
  } else if (!active_ || counter != counter_ || index != next_index_) {
    active_ = false;
    r.error = CommandError::kOutOfOrder;
    return r;
  }
  ++next_index_;
  for (std::size_t k = 1; k < dlc; ++k) {
    const char c = static_cast<char>(data[k]);
    if (c == '\n') {
      active_ = false;
      if (len_ > 0 && buf_[len_ - 1] == '\r') --len_;
      r.complete = true;
      return r;
    }
    if (len_ == buf_.size()) {
      active_ = false;
      r.error = CommandError::kOversized;
      return r;
    }
    buf_[len_++] = c;
  }
  if (next_index_ >= kMaxCanSegments) {  // all frames a sentence may take, and no LF
    active_ = false;
    r.error = CommandError::kOversized;
  }
  return r;
}

ReplyView parse_reply(std::string_view line) {
  ReplyView r;
  std::string_view body;
  if (line.size() + 2 > kMaxSentenceLength || !sentence_body(line, "GPRSP", body)) return r;
  std::array<std::string_view, ReplyView::kMaxFields + 3> f{};
  const std::size_t n = split_fields(body, f);
  if (n < 3 || n > f.size()) return r;
  std::uint32_t seq = 0;
  if (f[0] == "-") {
    r.has_seq = false;
  } else if (parse_decimal(f[0], 0xFFFFU, seq)) {
    r.has_seq = true;
    r.seq = static_cast<std::uint16_t>(seq);
  } else {
    return r;
  }
  r.verb = f[1];
  if (f[2] == "OK") {
    r.ok = true;
    r.field_count = n - 3;
    for (std::size_t i = 0; i < r.field_count; ++i) r.fields[i] = f[i + 3];
  } else if (f[2] == "ERR" && n == 4) {
    r.error_token = f[3];
    r.error = CommandError::kMalformed;
    for (std::uint8_t e = 1; e <= static_cast<std::uint8_t>(CommandError::kBusy); ++e) {
      if (f[3] == to_string(static_cast<CommandError>(e))) r.error = static_cast<CommandError>(e);
    }
  } else {
    return r;
  }
  r.valid = true;
  return r;
}

}  // namespace ahrs
