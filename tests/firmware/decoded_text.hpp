// Decodes a board's UART output with the common decoder: frames, status sentences, counters.
// Shared by the app tests (memory UART) and the simulated-board tests (process output).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "ahrs/gpadc.hpp"

namespace ahrs::test {

struct Decoded {
  std::vector<ahrs::DecodedFrame> frames;
  std::vector<ahrs::BoardStatus> status;
  ahrs::DecoderCounters counters;
};

inline Decoded decode(const std::string& text) {
  Decoded d;
  ahrs::GpadcDecoder dec;
  dec.feed(std::span<const char>(text.data(), text.size()), [&](const ahrs::Message& m) {
    if (m.kind == ahrs::MessageKind::kFrame)
      d.frames.push_back(m.frame);
    else
      d.status.push_back(m.status);
  });
  d.counters = dec.counters();
  return d;
}

}  // namespace ahrs::test
