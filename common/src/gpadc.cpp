// $GPADC encoder and the streaming decoder (grammar in gpadc.hpp).
#include "ahrs/gpadc.hpp"

#include <array>

#include "ahrs/checksum.hpp"

namespace ahrs {
namespace {

constexpr char kGpadcId[] = "GPADC";
constexpr char kGpstsId[] = "GPSTS";
constexpr std::size_t kIdLength = 5;
// buf_ index of the first value: "$GPADC," is 7 bytes.
constexpr std::size_t kFirstValue = 1 + kIdLength + 1;
static_assert(kMaxStatusLength - 6 <= kMaxBodyLength,
              "the longest status sentence ('$' + body + \"*hh\\r\\n\") fits the decoder");

// Bytes that end the fast path of the body loop.
constexpr std::array<bool, 256> make_special() {
  std::array<bool, 256> t{};
  t[static_cast<unsigned char>('$')] = true;
  t[static_cast<unsigned char>('*')] = true;
  t[static_cast<unsigned char>('\r')] = true;
  t[static_cast<unsigned char>('\n')] = true;
  t[static_cast<unsigned char>('N')] = true;
  return t;
}
constexpr std::array<bool, 256> kSpecial = make_special();

// Hex digit values, 0xFF for anything else.
constexpr std::array<std::uint8_t, 256> make_hex() {
  std::array<std::uint8_t, 256> t{};
  for (auto& v : t) {
    v = 0xFF;
  }
  for (int c = 0; c < 256; ++c) {
    const int h = hex_value(static_cast<char>(c));
    if (h >= 0) {
      t[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(h);
    }
  }
  return t;
}
constexpr std::array<std::uint8_t, 256> kHex = make_hex();

constexpr std::uint8_t hexv(char c) { return kHex[static_cast<unsigned char>(c)]; }

char* put_value(char* p, std::uint16_t v) {
  *p++ = '0';
  *p++ = 'x';
  *p++ = hex_digit(v >> 12);
  *p++ = hex_digit(v >> 8);
  *p++ = hex_digit(v >> 4);
  *p++ = hex_digit(v);
  *p++ = ',';
  return p;
}

bool same_id(const char* a, const char* id) {
  for (std::size_t i = 0; i < kIdLength; ++i) {
    if (a[i] != id[i]) {
      return false;
    }
  }
  return true;
}

}  // namespace

std::size_t encode_frame(const ahrs::RawSample& sample, FrameForm form, std::uint16_t counter,
                         std::span<char> out) {
  const bool checked = form == FrameForm::kChecked;
  const std::size_t n = checked ? kCheckedFrameLength : kPaperFrameLength;
  if (out.size() < n) {
    return 0;
  }
  char* const begin = out.data();
  char* p = begin;
  *p++ = '$';
  for (std::size_t i = 0; i < kIdLength; ++i) {
    *p++ = kGpadcId[i];
  }
  *p++ = ',';
  for (std::uint16_t code : sample.codes) {
    p = put_value(p, code);
  }
  if (checked) {
    p = put_value(p, counter);
  }
  *p++ = 'N';
  if (checked) {
    const std::uint8_t sum =
        nmea_checksum(std::span<const char>(begin + 1, static_cast<std::size_t>(p - begin - 1)));
    *p++ = '*';
    *p++ = hex_digit(sum >> 4);
    *p++ = hex_digit(sum);
    *p++ = '\r';
    *p++ = '\n';
  }
  return static_cast<std::size_t>(p - begin);
}

void GpadcDecoder::reset() {
  state_ = State::kIdle;
  len_ = 0;
  last_len_ = 0;
}

void GpadcDecoder::reject(std::uint64_t DecoderCounters::*which) {
  ++(counters_.*which);
  state_ = State::kSkip;
}

void GpadcDecoder::start_sentence() {
  ++counters_.sentences_started;
  state_ = State::kId;
  kind_ = Kind::kUnknown;
  buf_[0] = '$';
  len_ = 1;
  sum_ = 0;
  sum_rx_ = 0;
}

std::size_t GpadcDecoder::scan_values() {
  // buf_[kFirstValue, n_pos_) holds the values, each followed by a ','. One pass: count them,
  // keep the first kChannelCount + 1, remember the first malformed one.
  value_error_ = nullptr;
  std::size_t count = 0;
  std::size_t i = kFirstValue;
  const std::size_t end = n_pos_;
  while (i < end) {
    std::uint64_t DecoderCounters::*error = nullptr;
    std::uint32_t v = 0;
    if (buf_[i] != '0' || buf_[i + 1] != 'x') {
      error = &DecoderCounters::missing_hex_prefix;
    } else {
      i += 2;
      const std::size_t first = i;
      // The common case: exactly four hex digits.
      if (i + 4 < end && buf_[i + 4] == ',') {
        const std::uint32_t d0 = hexv(buf_[i]), d1 = hexv(buf_[i + 1]), d2 = hexv(buf_[i + 2]),
                            d3 = hexv(buf_[i + 3]);
        if ((d0 | d1 | d2 | d3) != 0xFF && ((d0 | d1 | d2 | d3) & 0xF0) == 0) {
          v = (d0 << 12) | (d1 << 8) | (d2 << 4) | d3;
          i += 4;
        }
      }
      for (; buf_[i] != ','; ++i) {
        const std::uint8_t h = hexv(buf_[i]);
        if (h == 0xFF) {
          error = &DecoderCounters::non_hex_digit;
          break;
        }
        v = (v << 4) | h;
        if (v > 0xFFFFu) {
          error = &DecoderCounters::value_out_of_range;
          break;
        }
      }
      if (error == nullptr && i == first) {
        error = &DecoderCounters::non_hex_digit;
      }
    }
    if (error != nullptr && value_error_ == nullptr) {
      value_error_ = error;
    }
    while (buf_[i] != ',') {
      ++i;  // the ',' ending this value (there is one before n_pos_)
    }
    ++i;
    if (count < values_.size()) {
      values_[count] = static_cast<std::uint16_t>(v);
    }
    ++count;
  }
  return count;
}

bool GpadcDecoder::finish_body_gpadc(Message& out) {
  n_pos_ = len_ - 1;  // buf_[n_pos_] is the 'N' of ",N"
  const std::size_t count = scan_values();
  if (count == ahrs::kChannelCount) {
    if (value_error_ != nullptr) {
      reject(value_error_);
      return false;
    }
    out.kind = MessageKind::kFrame;
    DecodedFrame& f = out.frame;
    for (std::size_t k = 0; k < ahrs::kChannelCount; ++k) {
      f.sample.codes[k] = values_[k];
    }
    f.form = FrameForm::kPaper;
    f.has_counter = false;
    f.counter = 0;
    ++counters_.accepted_paper;
    last_len_ = len_;
    state_ = State::kIdle;
    return true;
  }
  if (count == ahrs::kChannelCount + 1) {
    state_ = State::kStar;  // the checksum decides first; the values at the end of the line
    return false;
  }
  reject(&DecoderCounters::bad_field_count);
  return false;
}

bool GpadcDecoder::finish_line(Message& out) {
  if (kind_ == Kind::kGpadc) {
    if (value_error_ != nullptr) {
      reject(value_error_);
      state_ = State::kIdle;  // the line is over
      return false;
    }
    out.kind = MessageKind::kFrame;
    DecodedFrame& f = out.frame;
    for (std::size_t k = 0; k < ahrs::kChannelCount; ++k) {
      f.sample.codes[k] = values_[k];
    }
    f.form = FrameForm::kChecked;
    f.has_counter = true;
    f.counter = values_[ahrs::kChannelCount];
    ++counters_.accepted_checked;
  } else {
    const std::optional<BoardStatus> s =
        parse_status_fields(std::span<const char>(buf_ + kFirstValue, body_end_ - kFirstValue));
    if (!s) {
      reject(&DecoderCounters::bad_status_field);
      state_ = State::kIdle;  // the line is over
      return false;
    }
    out.kind = MessageKind::kStatus;
    out.status = *s;
    ++counters_.accepted_status;
  }
  last_len_ = len_;
  state_ = State::kIdle;
  return true;
}

// ---- One handler per state. Each consumes the byte `c`; true when it completed a message.

void GpadcDecoder::on_idle(char c) {
  if (c == '$') {
    start_sentence();
  } else if (c != '\r' && c != '\n') {
    ++counters_.garbage_bytes;
  }
}

void GpadcDecoder::on_skip(char c) {
  if (c == '$') {
    start_sentence();
  } else if (c == '\n') {
    state_ = State::kIdle;
  }
}

void GpadcDecoder::on_id(char c) {
  if (c == ',') {
    buf_[len_++] = c;
    sum_ ^= static_cast<std::uint8_t>(c);
    if (len_ == kFirstValue && same_id(buf_ + 1, kGpadcId)) {
      kind_ = Kind::kGpadc;
      state_ = State::kBody;
    } else if (len_ == kFirstValue && same_id(buf_ + 1, kGpstsId)) {
      kind_ = Kind::kGpsts;
      state_ = State::kBody;
    } else {
      reject(&DecoderCounters::unknown_sentence);
    }
  } else if (c == '$') {
    ++counters_.truncated;
    start_sentence();
  } else if (c == '*' || c == '\r' || c == '\n' || len_ >= kFirstValue) {
    reject(&DecoderCounters::unknown_sentence);
    if (c == '\n') {
      state_ = State::kIdle;
    }
  } else {
    buf_[len_++] = c;
    sum_ ^= static_cast<std::uint8_t>(c);
  }
}

const char* GpadcDecoder::copy_body_run(const char* p, const char* end) {
  // Copy and XOR the run of ordinary bytes, up to a special byte, the end of the input or the end
  // of the buffer.
  const std::size_t room = kBodyCapacity - len_;
  const char* const limit = static_cast<std::size_t>(end - p) < room ? end : p + room;
  char* dst = buf_ + len_;
  std::uint8_t sum = sum_;
  while (p != limit) {
    const char ch = *p;
    if (kSpecial[static_cast<unsigned char>(ch)]) {
      break;
    }
    *dst++ = ch;
    sum ^= static_cast<std::uint8_t>(ch);
    ++p;
  }
  len_ = static_cast<std::size_t>(dst - buf_);
  sum_ = sum;
  return p;
}

bool GpadcDecoder::on_body_stop(char c, Message& out) {
  if (c == '$') {
    ++counters_.truncated;
    start_sentence();
  } else if (c == '*' && kind_ == Kind::kGpsts) {
    body_end_ = len_;
    buf_[len_++] = c;
    state_ = State::kSum1;
  } else if (len_ >= kBodyCapacity) {
    reject(&DecoderCounters::too_long);
    if (c == '\n') {
      state_ = State::kIdle;
    }
  } else if (c == 'N') {
    buf_[len_++] = c;
    sum_ ^= static_cast<std::uint8_t>(c);
    // ",N" ends a $GPADC field list; any other 'N' is rejected when the values are parsed.
    if (kind_ == Kind::kGpadc && buf_[len_ - 2] == ',') {
      return finish_body_gpadc(out);
    }
  } else {  // '*', CR or LF before the end of the body
    reject(kind_ == Kind::kGpadc ? &DecoderCounters::missing_terminator
                                 : &DecoderCounters::missing_checksum);
    if (c == '\n') {
      state_ = State::kIdle;
    }
  }
  return false;
}

void GpadcDecoder::on_star(char c) {
  if (c == '*') {
    body_end_ = len_;
    buf_[len_++] = c;
    state_ = State::kSum1;
    return;
  }
  reject(&DecoderCounters::missing_checksum);
  if (c == '$') {
    start_sentence();
  }
  if (c == '\n') {
    state_ = State::kIdle;
  }
}

void GpadcDecoder::on_checksum_digit(char c) {
  const std::uint8_t h = hexv(c);
  if (h == 0xFF) {
    if (c == '$') {
      ++counters_.truncated;
      start_sentence();
    } else {
      reject(&DecoderCounters::bad_checksum);
      if (c == '\n') {
        state_ = State::kIdle;
      }
    }
    return;
  }
  buf_[len_++] = c;
  sum_rx_ = static_cast<std::uint8_t>((sum_rx_ << 4) | h);
  if (state_ == State::kSum1) {
    state_ = State::kSum2;
  } else if (sum_rx_ != sum_) {
    reject(&DecoderCounters::bad_checksum);
  } else {
    state_ = State::kCr;
  }
}

bool GpadcDecoder::on_line_end(char c, Message& out) {
  if (c == (state_ == State::kCr ? '\r' : '\n')) {
    buf_[len_++] = c;
    if (state_ == State::kCr) {
      state_ = State::kLf;
      return false;
    }
    return finish_line(out);
  }
  reject(&DecoderCounters::missing_line_end);
  if (c == '$') {
    start_sentence();
  }
  if (c == '\n') {
    state_ = State::kIdle;
  }
  return false;
}

bool GpadcDecoder::on_byte(char c, Message& out) {
  switch (state_) {
    case State::kIdle:
      on_idle(c);
      return false;
    case State::kSkip:
      on_skip(c);
      return false;
    case State::kId:
      on_id(c);
      return false;
    case State::kBody:
      return on_body_stop(c, out);
    case State::kStar:
      on_star(c);
      return false;
    case State::kSum1:
    case State::kSum2:
      on_checksum_digit(c);
      return false;
    case State::kCr:
    case State::kLf:
      return on_line_end(c, out);
  }
  return false;
}

bool GpadcDecoder::poll(std::span<const char>& in, Message& out) {
  const char* p = in.data();
  const char* const end = p + in.size();
  bool done = false;
  while (p != end && !done) {
    if (state_ == State::kBody) {
      // Fast path: the ordinary bytes of a body in one run; then the byte that stopped it.
      p = copy_body_run(p, end);
      if (p == end) {
        break;
      }
    }
    done = on_byte(*p++, out);
  }
  counters_.bytes += static_cast<std::uint64_t>(p - in.data());
  in = in.subspan(static_cast<std::size_t>(p - in.data()));
  return done;
}

}  // namespace ahrs
