// The sensor-board application: timer-driven sampling of the nine ADC channels, frames out over
// UART ($GPADC, paper or checked form) and/or CAN, a status message every second, the calibration
// record in flash, and the watchdog. The same code runs on the STM32F405 and in ahrs-board-sim.
//
// Wiring (the board is the only place that knows the concrete backends):
//
//   ahrs::fw::AppConfig cfg;                 // 100 Hz, checked UART frames, no CAN
//   ahrs::fw::App app(ahrs::fw::AppHal{.spi = spi, .clock = clock, .timer = timer,
//                                     .watchdog = wdg, .flash = flash, .uart = &uart,
//                                     .can = nullptr}, cfg);
//   if (!app.start().ok()) { ... }            // loads calibration, starts watchdog and timer
//   for (;;) app.poll();                      // main loop; the timer ISR calls app.on_tick()
//
// Concurrency: on_tick() (interrupt) only samples the ADC and pushes the RawSample into a
// single-producer single-consumer queue; poll() (main loop) encodes and transmits. A full sample
// queue or a full TX queue drops whole frames and counts them; nothing ever waits for TX. UART and
// CAN have their own counters. A status that does not fit its link's TX queue now is retried on
// the next polls until the next status replaces it (then it counts as dropped).
//
// Receive side: the command channel (docs/protocol.md, app_commands.cpp). poll() takes at most
// 256 bytes the UART received (AppHal::uart_rx) and what CAN FIFO 0 holds (the board's filter
// passes only the command request ID, can_layout.hpp), runs the commands they complete and
// answers each on the link it came from. Settings changed by commands last until reset.
//
// Flash: store_calibration() is the only path to a flash erase, and the board calls it only on an
// explicit command. The erase stalls the chip for up to 0.5 s; the sample timer is stopped for it,
// the ticks that did not happen are skipped in the sample counter (the next frame's counter jumps
// by them, at the right time on the board's clock) and the next status says sample_gap = 1.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "ahrs/board_status.hpp"
#include "ahrs/command.hpp"
#include "ahrs/fw/ads8344.hpp"
#include "ahrs/fw/calibration_store.hpp"
#include "ahrs/hal/byte_stream.hpp"
#include "ahrs/hal/can.hpp"
#include "ahrs/hal/clock.hpp"
#include "ahrs/hal/flash.hpp"
#include "ahrs/hal/spi.hpp"
#include "ahrs/hal/watchdog.hpp"
#include "ahrs/sample.hpp"
#include "ahrs/status.hpp"

namespace ahrs::fw {

/// Firmware version reported in the status message (major.minor).
inline constexpr std::uint8_t kFirmwareVersionMajor = 0;
inline constexpr std::uint8_t kFirmwareVersionMinor = 3;  ///< 0.3: the command channel

/// Form of the UART sample frames.
enum class UartForm : std::uint8_t {
  kOff,      ///< no sample frames on the UART (status sentences still go out if a UART is given)
  kChecked,  ///< "$GPADC,<counter>,...*hh\r\n" (default; grammar in ahrs/gpadc.hpp)
  kPaper,    ///< the paper's frame byte for byte, "$GPADC,0x....,...,N"
};

/// Run-time configuration (from the board: compile-time defaults or a config record).
struct AppConfig {
  std::uint32_t sample_rate_hz = 100;  ///< 1..1000
  UartForm uart_form = UartForm::kChecked;
  bool uart_status = true;                ///< send the $GPSTS sentence on the UART every second
  bool can_enabled = false;               ///< send sample and status frames on CAN
  std::uint16_t can_base_id = 0x100;      ///< 11-bit base identifier (can_layout.hpp)
  std::uint32_t status_period_ms = 1000;  ///< status message cadence
  std::uint32_t watchdog_timeout_ms = 500;
  std::uint32_t watchdog_kick_ms = 100;  ///< kick cadence (only while ticks keep coming)
  std::uint16_t watchdog_resets = 0;     ///< resets by the watchdog so far (board keeps it)
  bool uart_output = true;     ///< sample frames and status on the UART (command UART,ON|OFF)
  bool can_output = true;      ///< sample frames and status on CAN when can_enabled (CAN,ON|OFF)
  std::uint32_t build_id = 0;  ///< reported by INFO (the board's build, e.g. a git hash)
  std::array<std::uint32_t, 3> uid{};  ///< the board's unique id (the STM32's 96-bit UID)
};

/// Counters of the command channel (both links together).
struct CommandCounters {
  std::uint32_t accepted = 0;         ///< commands run and answered OK
  std::uint32_t malformed = 0;        ///< "syntax": bad sentence, checksum, verb or arguments
  std::uint32_t oversized = 0;        ///< "length"
  std::uint32_t out_of_order = 0;     ///< "order": seq behind, WDATA offset not the next
  std::uint32_t replayed = 0;         ///< "replay"
  std::uint32_t refused = 0;          ///< range, state, crc, record, flash, norecord, busy
  std::uint32_t replies_dropped = 0;  ///< a reply that found no room on its link
  friend constexpr bool operator==(const CommandCounters&, const CommandCounters&) = default;
};

/// The HAL objects the app runs on. uart, uart_rx and can may be null (not present).
struct AppHal {
  hal::SpiBus& spi;
  hal::Clock& clock;
  hal::SampleTimer& timer;
  hal::Watchdog& watchdog;
  hal::FlashPage& flash;
  hal::ByteWriter* uart = nullptr;
  hal::CanBus* can = nullptr;
  hal::ByteReader* uart_rx = nullptr;  ///< the UART's receive side (commands)
};

/// Counters since start (wrap at 2^32).
struct AppCounters {
  std::uint32_t ticks = 0;            ///< timer ticks seen by on_tick(), plus the ticks skipped
                                      ///< for a flash erase (the next sample counter)
  std::uint32_t samples = 0;          ///< sample sets taken (the frame counter)
  std::uint32_t sample_overruns = 0;  ///< sample sets lost because poll() fell behind
  std::uint32_t spi_faults = 0;       ///< ADC bursts that failed (bus error or bad reply)
  std::uint32_t railed_samples = 0;   ///< sample sets with a channel at 0 or 65535
  std::uint32_t samples_skipped = 0;  ///< ticks skipped while the flash stalled the chip
  std::uint32_t uart_frames_sent = 0;
  std::uint32_t uart_frames_dropped = 0;  ///< TX queue full: the whole frame was dropped
  std::uint32_t uart_write_errors = 0;    ///< the UART reported the link gone (kUnavailable)
  std::uint32_t uart_rx_bytes = 0;        ///< bytes taken from the UART receiver
  std::uint32_t can_frames_sent = 0;      ///< CAN frames (not sample sets) sent
  std::uint32_t can_sets_dropped = 0;     ///< sample sets not (completely) sent: no room, or the
                                          ///< controller refused a frame
  std::uint32_t can_rx_commands = 0;      ///< command request frames received
  std::uint32_t can_rx_foreign = 0;       ///< other frames received (a filter let them pass)
  std::uint32_t status_sent = 0;          ///< status messages sent, per link
  std::uint32_t status_dropped = 0;       ///< status messages given up, per link: replaced by the
                                          ///< next one before their link had room, or refused
  std::uint32_t watchdog_kicks = 0;
  CommandCounters commands{};
};

class App final : public hal::TickHandler, private AdcReadHandler {
 public:
  /// Capacity of the queue between on_tick() and poll(), in sample sets (power of two).
  static constexpr std::uint32_t kSampleQueueDepth = 16;
  static constexpr std::uint32_t kMaxSampleRateHz = 1000;

  App(const AppHal& hal, const AppConfig& config);

  /// Reads the calibration record, starts the watchdog and the sample timer.
  /// kInvalidArgument for a bad rate; timer or watchdog errors as they come.
  Status start();

  /// Timer interrupt: starts reading the nine channels; the sample set is queued when the read
  /// ends (at once on a bus without DMA, in the DMA interrupt otherwise). Never blocks. A read
  /// still running from the last tick is given up and counted as an SPI fault.
  void on_tick() override;

  /// Main loop: transmits queued samples, emits the status message, takes received bytes and
  /// frames, kicks the watchdog. Returns the number of sample sets handled.
  std::size_t poll();

  /// Writes a new calibration record to flash (erase, program, read back) and adopts it. The only
  /// path to a flash erase: call it for an explicit command only. Sampling stops for the erase
  /// and the ticks it takes are skipped in the sample counter and reported (sample_gap).
  Status store_calibration(const ahrs::Calibration& calibration);

  [[nodiscard]] ahrs::CalibrationState calibration_state() const { return cal_.state(); }
  [[nodiscard]] const CalibrationStore& calibration() const { return cal_; }

  /// Snapshot of the counters (consistent enough for reporting; no lock needed).
  [[nodiscard]] AppCounters counters() const;

  /// The status message as it would be sent now.
  [[nodiscard]] ahrs::BoardStatus board_status() const;

  /// The last sample set taken (for bring-up and tests).
  [[nodiscard]] RawSample last_sample() const { return last_sample_; }

  [[nodiscard]] const AppConfig& config() const { return config_; }

  /// Runs one command line (without CR LF) as if it had arrived on the UART and returns the
  /// reply sentence (valid until the next command). poll() calls it for every received line.
  std::string_view handle_command_line(std::string_view line);

  /// A REBOOT command was answered: the board should reset once its reply has gone out.
  [[nodiscard]] bool reboot_requested() const { return reboot_requested_; }

 private:
  struct Queued {
    RawSample sample;
    std::uint32_t counter;
  };

  void on_adc_read(const AdcReadReport& report, const RawSample& sample) override;

  void send_sample(const Queued& q);
  void send_uart_sample(const Queued& q);
  void send_can_sample(const Queued& q);
  [[nodiscard]] bool can_sending() const;
  [[nodiscard]] ahrs::CanState can_state() const;
  void take_status();
  void send_pending_status();
  [[nodiscard]] bool send_uart_status();
  [[nodiscard]] bool send_can_status();
  void service_receive();
  void kick_watchdog(std::uint64_t now_us);
  void skip_ticks();
  void service_uart_commands();
  void service_can_commands();
  void on_can_command_frame(const hal::CanFrame& f);
  void queue_can_reply(std::string_view reply);
  void send_can_reply_frames();
  std::string_view run_command(const ParsedCommand& p);
  CommandError run_verb(const Command& c, ReplyWriter& w);
  CommandError set_rate(std::uint32_t rate_hz);
  CommandError write_data(const Command& c);
  CommandError write_end(ReplyWriter& w);
  CommandError read_record(const Command& c, ReplyWriter& w);
  void count_error(CommandError e);
  bool send_reply(std::string_view reply);
  Status store_record_bytes(std::span<const std::byte> record);

  AppHal hal_;
  AppConfig config_;
  AdcPair adc_;
  CalibrationStore cal_;

  // SPSC queue: on_tick() writes head_, poll() writes tail_.
  std::array<Queued, kSampleQueueDepth> queue_{};
  std::atomic<std::uint32_t> head_{0};
  std::atomic<std::uint32_t> tail_{0};

  // Written by on_tick() only.
  std::atomic<std::uint32_t> ticks_{0};
  std::atomic<std::uint32_t> samples_{0};
  std::atomic<std::uint32_t> overruns_{0};
  std::atomic<std::uint32_t> spi_faults_{0};
  std::atomic<std::uint32_t> railed_{0};
  std::uint32_t reading_counter_ = 0;  ///< the tick whose sample set is being read
  /// Time of the last tick, low 32 bits of the microseconds (no 64-bit atomics on the M4; the
  /// differences taken from it are short).
  std::atomic<std::uint32_t> last_tick_us32_{0};
  RawSample last_sample_{};

  // Written by poll() only.
  AppCounters tx_{};
  ahrs::BoardStatus status_{};  ///< the status being sent (taken at its period)
  bool uart_status_pending_ = false;
  bool can_status_pending_ = false;
  bool gap_pending_ = false;  ///< ticks were skipped and no status said so yet
  std::uint64_t start_us_ = 0;
  std::uint64_t next_status_us_ = 0;
  std::uint64_t last_kick_us_ = 0;
  std::uint32_t ticks_at_last_kick_ = 0;
  bool started_ = false;

  // Command channel (poll() only).
  LineAssembler uart_line_;
  std::array<std::byte, 64> rx_buf_{};  ///< bytes read from the UART, not yet assembled
  std::size_t rx_pos_ = 0;
  std::size_t rx_len_ = 0;
  SequenceWindow sequence_;
  std::array<std::byte, kRecordSize> write_buf_{};
  std::uint32_t write_next_ = 0;  ///< next WDATA offset
  std::uint32_t write_crc_ = 0;   ///< WBEGIN's CRC of the whole record
  bool write_open_ = false;
  ReplyWriter reply_{0, false, ""};
  std::array<char, kMaxSentenceLength> pending_reply_{};  ///< a reply waiting for UART room
  std::size_t pending_reply_len_ = 0;
  bool reboot_requested_ = false;
  CanSentenceAssembler can_line_;
  std::array<char, kMaxSentenceLength> can_reply_{};  ///< the reply being sent on CAN
  std::size_t can_reply_len_ = 0;
  std::size_t can_reply_next_ = 0;  ///< its next frame
  std::uint8_t can_reply_counter_ = 0;
};

}  // namespace ahrs::fw
