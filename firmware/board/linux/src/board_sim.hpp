// The simulated board: the firmware app (firmware/app) on the Linux backends, two emulated
// ADS8344 behind a simulated SPI bus fed by the sensor model, a baud-limited UART line, and the
// run loop that paces ticks in real time or as fast as possible.
#pragma once

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "ahrs/fw/app.hpp"
#include "ahrs/hal/posix/file_flash.hpp"
#include "ahrs/hal/posix/monotonic_clock.hpp"
#include "ahrs/host/expected.hpp"
#include "ahrs/sim/ads8344_emulator.hpp"
#include "ahrs/sim/scenario.hpp"
#include "ahrs/sim/sensor_model.hpp"
#include "ahrs/sim/sim_time.hpp"
#include "ahrs/sim/spi_slave.hpp"
#include "ahrs/sim/uart_line.hpp"
#include "sim_config.hpp"

namespace ahrs::hal::posix {
class PtyMaster;
class SocketCan;
}  // namespace ahrs::hal::posix

namespace ahrs::board {

struct SimReport {
  fw::AppCounters app{};
  ahrs::CalibrationState calibration = ahrs::CalibrationState::kMissing;
  std::uint64_t ticks = 0;
  double sim_time_s = 0;
  double wall_time_s = 0;
  std::uint64_t uart_bytes_accepted = 0;
  std::uint64_t uart_bytes_sent = 0;
  std::uint64_t uart_bytes_lost = 0;  ///< sent on the line, not taken by the sink
  std::uint32_t watchdog_expiries = 0;
  std::uint64_t spi_bytes = 0;
  std::uint32_t reboots = 0;  ///< REBOOT commands carried out
  std::string stop_reason;
};

/// The build id the simulated board reports in INFO.
inline constexpr std::uint32_t kSimBuildId = 0x51D0B0A2;

class BoardSim {
 public:
  explicit BoardSim(const SimOptions& options);
  ~BoardSim();
  BoardSim(const BoardSim&) = delete;
  BoardSim& operator=(const BoardSim&) = delete;

  /// Opens the outputs, the truth file and the flash; starts the app. On a pty, prints
  /// "pty: /dev/pts/N" on stderr. Errors name the device or file.
  host::Expected<void> setup();

  /// Runs until the duration ends, `stop` becomes non-zero, or the output goes away.
  SimReport run(const volatile std::sig_atomic_t& stop);

  [[nodiscard]] const sim::Scenario& scenario() const { return scenario_; }

 private:
  host::Expected<void> open_uart();
  host::Expected<void> open_pty();
  host::Expected<void> open_can();
  host::Expected<void> open_flash();
  host::Expected<void> open_truth();
  host::Expected<void> start_app();
  void apply_fault(double t_s);
  bool pty_peer_gone();
  void write_truth(std::uint64_t counter, const sim::Truth& t);

  SimOptions opt_;
  sim::Scenario scenario_;
  sim::SensorModel model_;
  sim::SimClock clock_;
  sim::LoopTimer timer_;
  sim::SoftWatchdog watchdog_{clock_};
  hal::posix::FileFlash flash_;
  hal::posix::MonotonicClock wall_;
  sim::SimulatedSpiBus spi_;
  sim::Ads8344Emulator adc0_;
  sim::Ads8344Emulator adc1_;

  std::unique_ptr<hal::ByteWriter> sink_;
  std::unique_ptr<hal::ByteReader> stdin_;
  hal::ByteReader* rx_ = nullptr;         ///< where commands come from (the pty, the tty, stdin)
  hal::posix::PtyMaster* pty_ = nullptr;  // == sink_ when the output is a pty
  std::unique_ptr<sim::UartLine> line_;
  std::unique_ptr<hal::posix::SocketCan> can_;
  std::unique_ptr<fw::App> app_;
  std::FILE* truth_ = nullptr;
  bool fault_applied_ = false;
  bool pty_peer_seen_ = false;
};

}  // namespace ahrs::board
