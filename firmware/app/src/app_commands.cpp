// The command channel of the app (app.hpp, docs/protocol.md): lines from the UART receiver are
// parsed by common's parser (command.hpp) and answered with one reply each.
#include <algorithm>

#include "ahrs/calibration_record.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/checksum.hpp"
#include "ahrs/fw/app.hpp"

namespace ahrs::fw {
namespace {

constexpr std::size_t kRxBytesPerPoll = 256;  ///< bounds the work of one poll

std::span<const std::byte> text_bytes(std::string_view s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

}  // namespace

void App::service_uart_commands() {
  if (hal_.uart_rx == nullptr) return;
  std::size_t taken = 0;
  while (true) {
    // A reply still waiting for room holds the receiver: the next command waits (in rx_buf_
    // and then in the UART's RX ring).
    if (pending_reply_len_ != 0) {
      if (!send_reply({pending_reply_.data(), pending_reply_len_})) return;
      pending_reply_len_ = 0;
    }
    if (rx_pos_ == rx_len_) {
      if (taken >= kRxBytesPerPoll) return;  // bounded work per poll
      const Result<std::size_t> n = hal_.uart_rx->read(rx_buf_, 0);
      if (!n.ok() || *n == 0) return;
      taken += *n;
      tx_.uart_rx_bytes += static_cast<std::uint32_t>(*n);
      rx_pos_ = 0;
      rx_len_ = *n;
    }
    const LineAssembler::Event e = uart_line_.push(static_cast<char>(rx_buf_[rx_pos_++]));
    if (e == LineAssembler::Event::kNone) continue;
    const std::string_view reply =
        e == LineAssembler::Event::kLine
            ? handle_command_line(uart_line_.line())
            : run_command(ParsedCommand{.error = CommandError::kOversized});
    if (!reply.empty() && !send_reply(reply)) {
      std::copy(reply.begin(), reply.end(), pending_reply_.begin());
      pending_reply_len_ = reply.size();
    }
  }
}

void App::service_can_commands() {
  if (hal_.can == nullptr || !config_.can_enabled) return;
  send_can_reply_frames();
  const std::uint32_t command_id = ahrs::CanLayout{config_.can_base_id}.command_request_id();
  for (int i = 0; i < 4; ++i) {  // FIFO 0 holds 3; drain it every poll
    const Result<hal::CanFrame> f = hal_.can->receive(0);
    if (!f.ok()) break;
    if (!f->extended && !f->remote && f->id == command_id) {
      ++tx_.can_rx_commands;
      on_can_command_frame(*f);
    } else {
      ++tx_.can_rx_foreign;
    }
  }
  send_can_reply_frames();
}

void App::on_can_command_frame(const hal::CanFrame& f) {
  const ahrs::CanFrame p = hal::to_proto(f);
  const CanPushResult r = can_line_.push(p.dlc, p.data);
  if (r.dropped_previous) {
    queue_can_reply(run_command(ParsedCommand{.error = CommandError::kOutOfOrder}));
  }
  if (r.error != CommandError::kNone) {
    queue_can_reply(run_command(ParsedCommand{.error = r.error}));
  } else if (r.complete) {
    queue_can_reply(handle_command_line(can_line_.line()));
  }
}

void App::queue_can_reply(std::string_view reply) {
  if (reply.empty()) return;
  if (can_reply_len_ != 0) {  // the host sent again before our reply was out: it waits for none
    ++tx_.commands.replies_dropped;
    return;
  }
  std::copy(reply.begin(), reply.end(), can_reply_.begin());
  can_reply_len_ = reply.size();
  can_reply_next_ = 0;
  ++can_reply_counter_;
}

void App::send_can_reply_frames() {
  if (can_reply_len_ == 0) return;
  if (hal_.can->state() == hal::CanBusState::kListenOnly) {  // off the bus: no reply can go
    ++tx_.commands.replies_dropped;
    can_reply_len_ = 0;
    return;
  }
  std::array<CanSegment, kMaxCanSegments> seg{};
  const std::size_t n =
      segment_sentence({can_reply_.data(), can_reply_len_}, can_reply_counter_, seg);
  const std::uint32_t id = ahrs::CanLayout{config_.can_base_id}.command_response_id();
  // As many frames as the queue takes now; the rest on the next polls.
  while (can_reply_next_ < n && hal_.can->tx_space() > 0) {
    const ahrs::CanFrame f{id, seg[can_reply_next_].dlc, seg[can_reply_next_].data};
    if (!hal_.can->send(hal::to_hal(f)).ok()) {
      ++tx_.commands.replies_dropped;
      can_reply_len_ = 0;
      return;
    }
    ++tx_.can_frames_sent;
    ++can_reply_next_;
  }
  if (can_reply_next_ == n) can_reply_len_ = 0;
}

bool App::send_reply(std::string_view reply) {
  if (hal_.uart == nullptr) return true;
  if (hal_.uart->write_space() < reply.size()) return false;
  const Result<std::size_t> w = hal_.uart->write(text_bytes(reply));
  if (!w.ok() || *w != reply.size()) ++tx_.commands.replies_dropped;
  return true;
}

std::string_view App::handle_command_line(std::string_view line) {
  return run_command(parse_command(line));
}

void App::count_error(CommandError e) {
  CommandCounters& c = tx_.commands;
  switch (e) {
    case CommandError::kNone:
      ++c.accepted;
      break;
    case CommandError::kMalformed:
      ++c.malformed;
      break;
    case CommandError::kOversized:
      ++c.oversized;
      break;
    case CommandError::kOutOfOrder:
      ++c.out_of_order;
      break;
    case CommandError::kReplayed:
      ++c.replayed;
      break;
    default:
      ++c.refused;
      break;
  }
}

std::string_view App::run_command(const ParsedCommand& p) {
  const Command& c = p.command;
  reply_ = ReplyWriter(c.seq, p.has_seq, p.has_verb ? to_string(c.verb) : "?");
  CommandError e = p.error;
  if (e == CommandError::kNone) e = sequence_.check(c.seq, c.verb);
  if (e == CommandError::kNone) e = run_verb(c, reply_);
  count_error(e);
  return e == CommandError::kNone ? reply_.finish_ok() : reply_.finish_error(e);
}

CommandError App::run_verb(const Command& c, ReplyWriter& w) {
  switch (c.verb) {
    case CommandVerb::kInfo: {
      const char version[4] = {static_cast<char>('0' + kFirmwareVersionMajor), '.',
                               static_cast<char>('0' + kFirmwareVersionMinor), '\0'};
      w.field(version);
      w.field_hex32(config_.build_id);
      char uid[25] = {};
      for (std::size_t i = 0; i < 24; ++i) {
        uid[i] = hex_digit(config_.uid[i / 8] >> (28 - 4 * (i % 8)));
      }
      w.field(std::string_view(uid, 24));
      w.field_u32(static_cast<std::uint32_t>(cal_.state()));
      return CommandError::kNone;
    }
    case CommandVerb::kStatus: {
      const CommandCounters& k = tx_.commands;
      w.field_u32(config_.sample_rate_hz);
      w.field(config_.uart_form == UartForm::kPaper ? "PAPER" : "CHECKED");
      w.field(config_.uart_output ? "ON" : "OFF");
      w.field(config_.can_output ? "ON" : "OFF");
      w.field_u32(static_cast<std::uint32_t>(cal_.state()));
      // The counters wrap at 16 bits here (the sentence's length); app counters() has them all.
      for (std::uint32_t v :
           {k.accepted, k.malformed, k.oversized, k.out_of_order, k.replayed, k.refused}) {
        w.field_u32(v & 0xFFFFU);
      }
      return CommandError::kNone;
    }
    case CommandVerb::kRate:
      w.field_u32(c.value);
      return set_rate(c.value);
    case CommandVerb::kForm:
      if (config_.uart_form != UartForm::kOff || hal_.uart != nullptr) {
        config_.uart_form = c.value != 0 ? UartForm::kPaper : UartForm::kChecked;
      }
      w.field(c.value != 0 ? "PAPER" : "CHECKED");
      return CommandError::kNone;
    case CommandVerb::kUart:
      config_.uart_output = c.value != 0;
      w.field(c.value != 0 ? "ON" : "OFF");
      return CommandError::kNone;
    case CommandVerb::kCan:
      if (hal_.can == nullptr || !config_.can_enabled) return CommandError::kState;
      config_.can_output = c.value != 0;
      w.field(c.value != 0 ? "ON" : "OFF");
      return CommandError::kNone;
    case CommandVerb::kWriteBegin:
      if (c.value != kRecordSize) return CommandError::kRange;
      write_open_ = true;
      write_next_ = 0;
      write_crc_ = c.crc;
      w.field_u32(c.value);
      return CommandError::kNone;
    case CommandVerb::kWriteData:
      w.field_u32(c.value + c.data_len);
      return write_data(c);
    case CommandVerb::kWriteEnd:
      return write_end(w);
    case CommandVerb::kRead:
      return read_record(c, w);
    case CommandVerb::kReboot:
      reboot_requested_ = true;
      return CommandError::kNone;
  }
  return CommandError::kMalformed;
}

CommandError App::set_rate(std::uint32_t rate_hz) {
  if (rate_hz < kMinCommandRateHz || rate_hz > kMaxCommandRateHz) return CommandError::kRange;
  if (rate_hz == config_.sample_rate_hz) return CommandError::kNone;
  if (started_) {
    hal_.timer.stop();
    if (!hal_.timer.start(rate_hz, *this).ok()) {
      (void)hal_.timer.start(config_.sample_rate_hz, *this);
      return CommandError::kRange;
    }
  }
  config_.sample_rate_hz = rate_hz;
  return CommandError::kNone;
}

CommandError App::write_data(const Command& c) {
  if (!write_open_) return CommandError::kState;
  const std::span<const std::byte> chunk(c.data.data(), c.data_len);
  if (crc32(chunk) != c.crc) return CommandError::kCrc;
  if (c.value != write_next_) return CommandError::kOutOfOrder;
  if (c.value + c.data_len > kRecordSize) return CommandError::kRange;
  std::copy(chunk.begin(), chunk.end(), write_buf_.begin() + c.value);
  write_next_ += c.data_len;
  return CommandError::kNone;
}

CommandError App::write_end(ReplyWriter& w) {
  if (!write_open_ || write_next_ != kRecordSize) return CommandError::kState;
  write_open_ = false;
  if (crc32(std::span<const std::byte>(write_buf_)) != write_crc_) return CommandError::kCrc;
  if (!ahrs::deserialize(write_buf_).ok()) return CommandError::kRecord;
  // The only flash erase; the sampling stall it causes is reported as sample_gap.
  if (!store_record_bytes(write_buf_).ok()) return CommandError::kFlash;
  w.field_hex32(write_crc_);
  return CommandError::kNone;
}

CommandError App::read_record(const Command& c, ReplyWriter& w) {
  if (cal_.state() != CalibrationState::kValid) return CommandError::kNoRecord;
  if (c.value >= kRecordSize) return CommandError::kRange;
  const std::size_t n = std::min<std::size_t>(kRecordChunkBytes, kRecordSize - c.value);
  std::array<std::byte, kRecordChunkBytes> chunk{};
  const std::span<std::byte> bytes(chunk.data(), n);
  if (!hal_.flash.read(c.value, bytes).ok()) return CommandError::kFlash;
  w.field_u32(c.value);
  w.field_bytes(bytes);
  w.field_hex32(crc32(std::span<const std::byte>(bytes)));
  return CommandError::kNone;
}

}  // namespace ahrs::fw
