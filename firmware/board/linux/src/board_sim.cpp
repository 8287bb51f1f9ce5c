// The simulated board's wiring and run loop (see board_sim.hpp).
#include "board_sim.hpp"

#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "ahrs/calibration.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/fw/calibration_store.hpp"
#include "ahrs/hal/posix/fd_writer.hpp"
#include "ahrs/hal/posix/serial_port.hpp"
#include "ahrs/hal/posix/socketcan.hpp"

namespace ahrs::board {
namespace {

// Points `link` at `target` atomically (a new symlink renamed over the old one), so a reader
// never sees the name missing or half made. A regular file or directory there is not replaced.
host::Expected<void> make_link(const std::string& link, const std::string& target) {
  struct stat st {};
  if (::lstat(link.c_str(), &st) == 0 && !S_ISLNK(st.st_mode)) {
    return host::Error{"--link " + link + ": exists and is not a symlink; not replacing it"};
  }
  const std::string tmp = link + ".tmp." + std::to_string(::getpid());
  ::unlink(tmp.c_str());
  if (::symlink(target.c_str(), tmp.c_str()) != 0 || ::rename(tmp.c_str(), link.c_str()) != 0) {
    host::Error e{StatusCode::kUnavailable, "--link " + link + ": " + std::strerror(errno)};
    ::unlink(tmp.c_str());
    return e;
  }
  return {};
}

// Removes `link` if it still points at `target` (a newer board may have taken the name over).
void remove_link(const std::string& link, const std::string& target) {
  char buf[4096];
  const ssize_t n = ::readlink(link.c_str(), buf, sizeof buf - 1);
  if (n < 0) return;
  buf[n] = '\0';
  if (target == buf) ::unlink(link.c_str());
}

/// Commands from a file descriptor (stdin when the output is stdout or a file): never waits.
class FdReader final : public hal::ByteReader {
 public:
  explicit FdReader(int fd) : fd_(fd) {}

 private:
  Result<std::size_t> DoRead(std::span<std::byte> out, std::uint32_t /*timeout_ms*/) override {
    if (eof_) return StatusCode::kOutOfRange;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0) return StatusCode::kDeadlineExceeded;
    const ssize_t n = ::read(fd_, out.data(), out.size());
    if (n <= 0) {
      eof_ = true;  // a closed stdin sends no more commands; the board runs on
      return StatusCode::kOutOfRange;
    }
    return static_cast<std::size_t>(n);
  }
  int fd_;
  bool eof_ = false;
};

bool is_char_device(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
}

Result<ahrs::Calibration> nominal_calibration_record(const SimOptions& opt) {
  const sim::SensorModel model(opt.sensors, opt.rate_hz, opt.scenario.g_mps2);
  const sim::NominalCalibration n = model.nominal_calibration(opt.scenario.field.strength_gauss);
  ahrs::CalibrationInput in;
  in.gravity_umps2 = static_cast<std::uint32_t>(std::lround(n.g_mps2 * 1e6));
  in.field_ugauss = static_cast<std::uint32_t>(std::lround(n.mag_field_gauss * 1e6));
  in.accel_max = n.accel_max;
  in.accel_min = n.accel_min;
  in.mag_max = n.mag_max;
  in.mag_min = n.mag_min;
  for (std::size_t i = 0; i < 3; ++i) {
    in.gyro_sensitivity_nv_per_dps[i] =
        static_cast<std::uint32_t>(std::lround(n.gyro_sensitivity_mv_per_dps[i] * 1e6));
  }
  for (std::size_t r = 0; r < 3; ++r) {
    for (std::size_t c = 0; c < 3; ++c) {
      in.mounting.matrix[r][c] = static_cast<std::int8_t>(opt.sensors.mounting[r][c]);
    }
  }
  return ahrs::compute_calibration(in);
}

}  // namespace

BoardSim::BoardSim(const SimOptions& options)
    : opt_(options),
      scenario_(options.scenario),
      model_(options.sensors, options.rate_hz, options.scenario.g_mps2),
      spi_(options.spi_clock_hz),
      adc0_(options.sensors.vref_v, options.sensors.seed + 11),
      adc1_(options.sensors.vref_v, options.sensors.seed + 12) {
  spi_.attach(0, adc0_);
  spi_.attach(1, adc1_);
}

BoardSim::~BoardSim() {
  // The name goes before the device (as udev removes /dev/serial/by-id/... on unplug): the pty
  // closes with sink_, after this body.
  if (pty_ != nullptr && !opt_.pty_link.empty()) remove_link(opt_.pty_link, pty_->slave_path());
  if (truth_ != nullptr) std::fclose(truth_);
}

host::Expected<void> BoardSim::open_pty() {
  auto pty = std::make_unique<hal::posix::PtyMaster>();
  if (Status s = pty->open(/*hold_slave_open=*/opt_.pty_hold); !s.ok()) {
    return host::Error{s.code(), "cannot create a pty: " + pty->error_text()};
  }
  if (!opt_.pty_link.empty()) {
    if (auto s = make_link(opt_.pty_link, pty->slave_path()); !s) return s;
  }
  std::fprintf(stderr, "pty: %s\n", pty->slave_path().c_str());
  if (!opt_.pty_link.empty()) {
    std::fprintf(stderr, "link: %s -> %s\n", opt_.pty_link.c_str(), pty->slave_path().c_str());
  }
  std::fflush(stderr);
  pty_ = pty.get();
  rx_ = pty.get();
  sink_ = std::move(pty);
  return {};
}

host::Expected<void> BoardSim::open_uart() {
  if (opt_.out.empty()) return {};
  if (opt_.out == "pty") {
    if (auto s = open_pty(); !s) return s;
  } else if (opt_.out == "stdout" || opt_.out == "-") {
    // --fast: the reader sets the pace (blocking); real time: never wait for the reader.
    sink_ = std::make_unique<hal::posix::FdWriter>(1, opt_.fast);
    stdin_ = std::make_unique<FdReader>(0);
    rx_ = stdin_.get();
  } else if (is_char_device(opt_.out)) {
    auto port = std::make_unique<hal::posix::SerialPort>();
    hal::posix::SerialOptions so;
    so.baud = opt_.baud != 0 ? opt_.baud : 115200;
    so.flush_input = true;
    if (Status s = port->open(opt_.out, so); !s.ok()) {
      return host::Error{s.code(), port->error_text()};
    }
    rx_ = port.get();
    sink_ = std::move(port);
  } else {
    auto file = std::make_unique<hal::posix::FdWriter>();
    if (Status s = file->open_file(opt_.out); !s.ok()) {
      return host::Error{s.code(), file->error_text()};
    }
    sink_ = std::move(file);
  }
  line_ = std::make_unique<sim::UartLine>(*sink_, clock_, opt_.baud, opt_.uart_fifo_bytes);
  return {};
}

host::Expected<void> BoardSim::open_can() {
  if (opt_.can_iface.empty()) return {};
  can_ = std::make_unique<hal::posix::SocketCan>();
  hal::posix::SocketCanOptions co;
  co.error_frames = false;
  // As the board's filter bank 0: only the command request ID reaches the app.
  co.filters = {{.id = ahrs::CanLayout{opt_.can_base_id}.command_request_id()}};
  if (Status s = can_->open(opt_.can_iface, co); !s.ok()) {
    return host::Error{s.code(),
                       "cannot open CAN interface " + opt_.can_iface + ": " + can_->error_text()};
  }
  return {};
}

host::Expected<void> BoardSim::open_flash() {
  if (!opt_.flash_path.empty()) {
    if (Status s = flash_.open(opt_.flash_path); !s.ok()) {
      return host::Error{s.code(), flash_.error_text()};
    }
  }
  if (!opt_.calibration_in_flash) return {};
  const Result<ahrs::Calibration> c = nominal_calibration_record(opt_);
  if (!c.ok()) {
    return host::Error{c.status().code(), std::string("nominal calibration: ") + c.status().str()};
  }
  fw::CalibrationStore store;
  if (Status s = store.store(flash_, *c); !s.ok()) {
    return host::Error{s.code(), std::string("writing the calibration record: ") + s.str()};
  }
  return {};
}

host::Expected<void> BoardSim::open_truth() {
  if (opt_.truth_path.empty()) return {};
  truth_ = std::fopen(opt_.truth_path.c_str(), "w");
  if (truth_ == nullptr) {
    return host::Error{StatusCode::kNotFound, opt_.truth_path + ": cannot create"};
  }
  std::fprintf(truth_, "counter,t,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg\n");
  return {};
}

host::Expected<void> BoardSim::setup() {
  if (auto s = open_uart()
                   .and_then([&] { return open_can(); })
                   .and_then([&] { return open_flash(); })
                   .and_then([&] { return open_truth(); });
      !s) {
    return s;
  }
  clock_.set_us(0);
  return start_app();
}

host::Expected<void> BoardSim::start_app() {
  fw::AppConfig cfg;
  cfg.sample_rate_hz = opt_.rate_hz;
  cfg.uart_form = line_ ? opt_.form : fw::UartForm::kOff;
  cfg.uart_status = opt_.status_on_uart;
  cfg.can_enabled = can_ != nullptr;
  cfg.can_base_id = opt_.can_base_id;
  cfg.build_id = kSimBuildId;
  cfg.uid = {0x53494D00U, static_cast<std::uint32_t>(opt_.sensors.seed >> 32U),
             static_cast<std::uint32_t>(opt_.sensors.seed)};  // "SIM", the sensor seed
  app_.reset();
  app_ = std::make_unique<fw::App>(fw::AppHal{spi_, clock_, timer_, watchdog_, flash_, line_.get(),
                                              can_.get(), line_ ? rx_ : nullptr},
                                   cfg);
  if (Status s = app_->start(); !s.ok()) {
    return host::Error{s.code(), std::string("firmware start failed: ") + s.str()};
  }
  return {};
}

void BoardSim::apply_fault(double t_s) {
  const FaultSpec& f = opt_.fault;
  if (fault_applied_ || f.kind == FaultSpec::Kind::kNone || t_s < f.at_s) return;
  fault_applied_ = true;
  sim::Ads8344Emulator& chip = f.chip == 0 ? adc0_ : adc1_;
  const auto& e = fw::kBoardChannelMap.entries[static_cast<std::size_t>(f.channel)];
  sim::Ads8344Emulator& owner = e.chip == 0 ? adc0_ : adc1_;
  switch (f.kind) {
    case FaultSpec::Kind::kNone:
      break;
    case FaultSpec::Kind::kMisoStuckLow:
      chip.set_miso_fault(sim::MisoFault::kStuckLow);
      break;
    case FaultSpec::Kind::kMisoStuckHigh:
      chip.set_miso_fault(sim::MisoFault::kStuckHigh);
      break;
    case FaultSpec::Kind::kMisoFloating:
      chip.set_miso_fault(sim::MisoFault::kFloating);
      break;
    case FaultSpec::Kind::kDead:
      owner.set_dead_channel(e.input);
      break;
    case FaultSpec::Kind::kSaturated:
      owner.set_saturated_channel(e.input);
      break;
  }
}

bool BoardSim::pty_peer_gone() {
  if (pty_ == nullptr || opt_.pty_hold) return false;
  pollfd p{pty_->fd(), 0, 0};
  if (::poll(&p, 1, 0) < 0) return false;
  const bool hup = (p.revents & POLLHUP) != 0;  // no slave open
  if (!hup) pty_peer_seen_ = true;
  return pty_peer_seen_ && hup;
}

void BoardSim::write_truth(std::uint64_t counter, const sim::Truth& t) {
  if (truth_ == nullptr) return;
  std::fprintf(truth_, "%llu,%.6f,%.9f,%.9f,%.9f,%.9f,%.6f,%.6f,%.6f\n",
               static_cast<unsigned long long>(counter), t.t_s, t.q[0], t.q[1], t.q[2], t.q[3],
               t.roll_deg, t.pitch_deg, t.yaw_deg);
}

SimReport BoardSim::run(const volatile std::sig_atomic_t& stop) {
  SimReport rep;
  const double duration = opt_.duration_s.value_or(scenario_.duration_s());
  const std::uint64_t wall0 = wall_.now_us();
  std::uint64_t k = 0;       // ticks fired
  std::uint64_t seg_k = 0;   // the first tick at the current rate (RATE may change it)
  std::uint64_t seg_us = 0;  // and its time
  std::uint32_t rate = opt_.rate_hz;
  rep.stop_reason = "duration reached";
  std::array<sim::Ads8344Emulator*, 2> chips{&adc0_, &adc1_};
  while (true) {
    if (stop != 0) {
      rep.stop_reason = "signal";
      break;
    }
    // Tick k samples at seg_us + (k - seg_k) / rate; the run ends with the last whole period.
    const std::uint64_t t_us = seg_us + ((k - seg_k) * 1'000'000ULL) / rate;
    if (duration > 0 && static_cast<double>(t_us) + 1e6 / rate > duration * 1e6 + 1e-3) break;
    if (!opt_.fast && !wall_.sleep_until_us(wall0 + t_us)) continue;  // EINTR: re-check stop
    ++k;
    const double t_s = static_cast<double>(t_us) * 1e-6;
    const sim::Truth truth = scenario_.at(t_s);
    const std::array<double, kChannelCount> v = model_.volts(truth);
    for (std::size_t ch = 0; ch < kChannelCount; ++ch) {
      const auto& e = fw::kBoardChannelMap.entries[ch];
      chips[e.chip]->set_input(e.input, v[ch]);
    }
    apply_fault(t_s);
    clock_.set_us(t_us);
    const std::uint32_t counter = app_->counters().ticks;
    timer_.fire();  // the sample-timer interrupt
    if (line_ && !line_->service().ok()) {
      rep.stop_reason = "output closed by the reader";
      break;
    }
    app_->poll();  // the main loop's turn
    (void)watchdog_.check();
    write_truth(counter, truth);
    if (app_->reboot_requested()) {
      // The REBOOT command: the reply is on the line; the app starts again from its flash.
      if (line_) (void)line_->flush();
      ++rep.reboots;
      if (auto s = start_app(); !s) {
        rep.stop_reason = "reboot failed: " + s.message();
        break;
      }
    }
    if (const std::uint32_t r = timer_.rate_hz(); r != rate && r != 0) {
      seg_k = k;
      seg_us = t_us + 1'000'000ULL / r;
      rate = r;
    }
    if (pty_peer_gone()) {
      rep.stop_reason = "pty peer closed";
      break;
    }
  }
  if (line_ && !line_->sink_gone()) {
    if (opt_.fast || pty_ == nullptr) (void)line_->flush();  // what the line would still send
    if (pty_ != nullptr) (void)pty_->flush(200);
  }
  if (truth_ != nullptr) std::fflush(truth_);
  rep.app = app_->counters();
  rep.calibration = app_->calibration_state();
  rep.ticks = k;
  rep.sim_time_s = static_cast<double>(seg_us) * 1e-6 + static_cast<double>(k - seg_k) / rate;
  rep.wall_time_s = static_cast<double>(wall_.now_us() - wall0) * 1e-6;
  if (line_) {
    rep.uart_bytes_accepted = line_->bytes_accepted();
    rep.uart_bytes_sent = line_->bytes_sent();
    rep.uart_bytes_lost = line_->bytes_lost();
  }
  rep.watchdog_expiries = watchdog_.expiries();
  rep.spi_bytes = spi_.bytes_clocked();
  return rep;
}

}  // namespace ahrs::board
