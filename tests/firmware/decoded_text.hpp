// Decodes a board's UART output with the common decoder: frames, status sentences, counters.
// Shared by the app tests (memory UART) and the simulated-board tests (process output).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "ahrs/common/gpadc.hpp"

namespace ahrs::test {

struct Decoded {
  std::vector<proto::DecodedFrame> frames;
  std::vector<proto::BoardStatus> status;
  proto::DecoderCounters counters;
};

inline Decoded decode(const std::string& text) {
  Decoded d;
  proto::GpadcDecoder dec;
  dec.feed(std::span<const char>(text.data(), text.size()), [&](const proto::Message& m) {
    if (m.kind == proto::MessageKind::kFrame)
      d.frames.push_back(m.frame);
    else
      d.status.push_back(m.status);
  });
  d.counters = dec.counters();
  return d;
}

}  // namespace ahrs::test
