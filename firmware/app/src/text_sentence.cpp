// NMEA text sentences (grammar in text_sentence.hpp).
#include "ahrs/fw/text_sentence.hpp"

#include "ahrs/checksum.hpp"

namespace ahrs::fw {
namespace {

constexpr std::string_view kPrefix = "$GPTXT,01,01,0";  // + severity digit
static_assert(kPrefix.size() + 2 + kMaxText + 5 == kMaxTextSentenceLength,
              "prefix, severity digit and comma, text, *HH CR LF");
static_assert(kMaxTextSentenceLength == 82, "the NMEA-0183 sentence limit");

char safe(char c) { return c == '$' || c == '*' || c == ',' || c < ' ' || c > '~' ? '_' : c; }

}  // namespace

std::size_t encode_text_sentence(TextSeverity severity, std::string_view text,
                                 std::span<char> out) {
  if (text.size() > kMaxText) text = text.substr(0, kMaxText);
  const std::size_t n = kPrefix.size() + 2 + text.size() + 5;
  if (out.size() < n) return 0;
  std::size_t at = 0;
  for (const char c : kPrefix) out[at++] = c;
  out[at++] = static_cast<char>('0' + (static_cast<unsigned>(severity) % 10));
  out[at++] = ',';
  for (const char c : text) out[at++] = safe(c);
  const std::uint8_t sum = nmea_checksum(std::span<const char>(out.data() + 1, at - 1));
  out[at++] = '*';
  out[at++] = hex_digit(sum >> 4);
  out[at++] = hex_digit(sum);
  out[at++] = '\r';
  out[at++] = '\n';
  return at;
}

void TextLine::put(char c) {
  if (size_ < text_.size()) {
    text_[size_++] = c;
  } else {
    clipped_ = true;
  }
}

TextLine& TextLine::str(std::string_view s) {
  for (const char c : s) put(c);
  return *this;
}

TextLine& TextLine::str(const char* s) {
  while (*s != '\0') put(*s++);
  return *this;
}

TextLine& TextLine::num(std::uint32_t v) {
  std::array<char, 10> digits{};  // 4294967295 has 10
  std::size_t n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  while (n > 0) put(digits[--n]);
  return *this;
}

TextLine& TextLine::hex(std::uint32_t v) {
  str("0x");
  for (int shift = 28; shift >= 0; shift -= 4) put(hex_digit((v >> shift) & 0xFU));
  return *this;
}

}  // namespace ahrs::fw
