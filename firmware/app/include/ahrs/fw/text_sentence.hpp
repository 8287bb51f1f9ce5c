// Boot and event messages of the board as NMEA-0183 text sentences, so that frame decoders skip
// them as well-formed unknown sentences instead of counting garbage bytes:
//
//   "$GPTXT,01,01," SS "," text "*" HH CR LF
//
//   SS    severity, two digits: 00 error, 01 warning, 02 notice
//   text  printable ASCII; '$', '*', ',' and anything outside ' '..'~' become '_'; at most
//         kMaxText characters (longer text is clipped)
//   HH    XOR of the bytes between '$' and '*' (checksum.hpp)
//
// The longest sentence, with a full 61-character text, is exactly the NMEA limit of 82 bytes
// (CR LF included): kMaxTextSentenceLength, checked by a static_assert in text_sentence.cpp.
//
// Worked example (the boot banner of a board whose crystal did not start):
//   TextLine line;
//   line.str("clock=hsi-pll fallback=").num(1).str(" sysclk=").num(168000000)
//       .str(" fault=hse-not-ready");                      // 61 characters
//   std::array<char, kMaxTextSentenceLength> buf;
//   std::size_t n = encode_text_sentence(TextSeverity::kWarning, line.text(), buf);  // n == 82
//   -> "$GPTXT,01,01,01,clock=hsi-pll fallback=1 sysclk=168000000 fault=hse-not-ready*3C\r\n"
//
// No printf (it would pull newlib's stdio into the image) and no heap: every write is checked
// against the size of its buffer.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace ahrs::fw {

/// NMEA-0183 TXT severity.
enum class TextSeverity : std::uint8_t { kError = 0, kWarning = 1, kNotice = 2 };

/// Text characters a sentence carries at most (NMEA: 82 bytes per sentence, CR LF included).
inline constexpr std::size_t kMaxText = 61;
/// "$GPTXT,01,01," + "SS," + text + "*HH" + CR LF.
inline constexpr std::size_t kMaxTextSentenceLength = 13 + 3 + kMaxText + 3 + 2;

/// Writes the sentence for `text` (clipped to kMaxText characters, unsafe characters replaced)
/// into `out`. Returns the bytes written, or 0 when `out` cannot hold the sentence (nothing
/// usable is written then). kMaxTextSentenceLength bytes are always enough.
std::size_t encode_text_sentence(TextSeverity severity, std::string_view text, std::span<char> out);

/// Builds one text line from pieces, clipping at kMaxText characters.
class TextLine {
 public:
  TextLine& str(std::string_view s);
  TextLine& str(const char* s);    ///< NUL-terminated (no strlen: it would be linked for this)
  TextLine& num(std::uint32_t v);  ///< unsigned decimal
  TextLine& hex(std::uint32_t v);  ///< "0x" + 8 upper-case hex digits
  [[nodiscard]] std::string_view text() const { return {text_.data(), size_}; }
  /// True when pieces were cut off at kMaxText.
  [[nodiscard]] bool clipped() const { return clipped_; }
  void clear() {
    size_ = 0;
    clipped_ = false;
  }

 private:
  void put(char c);
  std::array<char, kMaxText> text_{};
  std::size_t size_ = 0;
  bool clipped_ = false;
};

}  // namespace ahrs::fw
