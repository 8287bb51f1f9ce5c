// `ahrs calibrate accel|mag|gyro --serial DEV | --can IFACE`: the guided calibration on the
// board's live stream (docs/calibration.md, "Guided calibration").
//
//  - accel: one position at a time ("point the X axis straight down and hold still"); a position
//    is taken when the accelerometer has been still for the hold time (window std below the
//    threshold, window means steady), checked (|a| within 20 % of g by the base file's max/min,
//    the expected axis dominant and within --max-tilt of it) and asked again when wrong.
//  - mag: the sphere coverage (coverage.hpp) shown while the board is turned; the session ends
//    at Enter (or after the script's seconds) and is refused below the coverage required.
//  - gyro: the null from a still period (the estimator of common/, as the recorded path).
// Without a terminal the steps come from --script FILE (one per line: "x-down [HOLD_S]" ...,
// "sweep SECONDS", "still"), or the command refuses. The file is written as by the recorded
// path, and with --write-board the board's record, read back and compared (io::BoardClient).
#include <poll.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "ahrs/cal/coverage.hpp"
#include "ahrs/calibration_record.hpp"
#include "ahrs/can_layout.hpp"
#include "ahrs/gpadc.hpp"
#include "ahrs/io/board_client.hpp"
#include "ahrs/io/source.hpp"
#include "cmd_calibrate.hpp"

namespace ahrs::app::calibrate {
namespace {

// ---------------------------------------------------------------------------------------------
// The script.

struct Step {
  std::string what;  ///< x-down .. z-up, sweep, still
  double seconds = 0;
  std::size_t line = 0;
};

constexpr const char* kPositionNames[] = {"x-down", "x-up", "y-down", "y-up", "z-down", "z-up"};

int position_index(const std::string& w) {
  for (int i = 0; i < 6; ++i) {
    if (w == kPositionNames[i]) return i;
  }
  return -1;
}

/// The steps of a session: the script's, or the default order on a terminal.
std::vector<Step> session_steps(const LiveOptions& o, const char* kind,
                                const std::vector<Step>& defaults) {
  if (o.script.empty()) {
    if (::isatty(STDIN_FILENO) == 0) {
      fail(2, std::string("no terminal to guide the ") + kind +
                  " calibration on: give --script FILE with the expected steps (docs/"
                  "calibration.md, \"Guided calibration\"), or run it on a terminal");
    }
    return defaults;
  }
  std::ifstream in(o.script);
  if (!in) fail(2, "--script " + o.script + ": cannot open");
  std::vector<Step> steps;
  std::string text;
  for (std::size_t line = 1; std::getline(in, text); ++line) {
    if (const auto h = text.find('#'); h != std::string::npos) text.resize(h);
    std::istringstream words(text);
    Step s;
    s.line = line;
    if (!(words >> s.what)) continue;
    std::string rest;
    if (words >> rest) {
      char* end = nullptr;
      s.seconds = std::strtod(rest.c_str(), &end);
      if (*end != '\0' || !(s.seconds > 0) || s.seconds > 3600) {
        fail(2, o.script + ":" + std::to_string(line) + ": \"" + rest +
                    "\" is not a time in seconds (0 < S <= 3600)");
      }
    }
    const bool known = position_index(s.what) >= 0 || s.what == "sweep" || s.what == "still";
    if (!known) {
      fail(2, o.script + ":" + std::to_string(line) + ": \"" + s.what +
                  "\" is not a step (x-down x-up y-down y-up z-down z-up, sweep SECONDS, still)");
    }
    steps.push_back(s);
  }
  return steps;
}

// ---------------------------------------------------------------------------------------------
// The live samples.

class LiveLink final : public io::ChunkHandler {
 public:
  explicit LiveLink(const LiveOptions& o) : layout_{o.can_base_id} {
    auto src = o.can.empty() ? io::open_serial_source(o.serial, o.baud, /*wait=*/false)
                             : io::open_can_source(o.can, o.can_base_id, /*wait=*/false);
    if (!src) fail(1, src.error());
    src_ = std::move(*src);
    std::printf("reading %s\n", src_->describe().c_str());
  }

  /// The next sample; exit 1 when none comes before `deadline`.
  RawSample next(std::chrono::steady_clock::time_point deadline, const std::string& step) {
    while (samples_.empty()) {
      if (std::chrono::steady_clock::now() > deadline) {
        fail(1, "timeout in the step \"" + step + "\" (--timeout)" +
                    (received_ == 0 ? ": no sample frames from the board" : ""));
      }
      if (auto s = src_->poll(*this, 50); !s) fail(1, s.error());
    }
    RawSample r = samples_.front();
    samples_.pop_front();
    return r;
  }
  [[nodiscard]] double rate_hz() const { return rate_hz_; }

  void on_bytes(std::int64_t /*t_us*/, std::span<const char> bytes) override {
    Message m;
    while (decoder_.poll(bytes, m)) {
      if (m.kind == MessageKind::kStatus) {
        if (m.status.sample_rate_hz > 0) rate_hz_ = m.status.sample_rate_hz;
      } else {
        push(m.frame.sample);
      }
    }
  }
  void on_can(std::int64_t /*t_us*/, const hal::CanFrame& frame, bool error_frame,
              std::string_view /*interface*/) override {
    if (error_frame || frame.extended || frame.remote || !is_ours(layout_, frame.id) ||
        is_command_id(layout_, frame.id)) {
      return;
    }
    const CanFrame f = hal::to_proto(frame);
    if (is_status_id(layout_, frame.id)) {
      if (unpack_status(layout_, f, status_).ok() && status_.sample_rate_hz > 0) {
        rate_hz_ = status_.sample_rate_hz;
      }
      return;
    }
    if (auto set = reassembler_.push(f)) push(set->sample);
  }
  void on_link(bool up, std::int64_t /*t_us*/, std::string_view message) override {
    std::printf("link %s: %.*s\n", up ? "back" : "lost", static_cast<int>(message.size()),
                message.data());
    if (!up) decoder_.reset();
  }

 private:
  void push(const RawSample& s) {
    ++received_;
    if (samples_.size() < 100000) samples_.push_back(s);
  }

  std::unique_ptr<io::FrameSource> src_;
  GpadcDecoder decoder_;
  CanLayout layout_;
  CanReassembler reassembler_{layout_};
  BoardStatus status_{};
  std::deque<RawSample> samples_;
  std::uint64_t received_ = 0;
  double rate_hz_ = 100.0;
};

std::chrono::steady_clock::time_point deadline_after(double seconds) {
  return std::chrono::steady_clock::now() +
         std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

// ---------------------------------------------------------------------------------------------
// Stillness in the stream: windows of half a second; a window is still when its largest accel
// axis std is within the threshold and its mean within kSteadyCodes of the previous window's.

constexpr double kSteadyCodes = 40.0;

struct Window {
  std::array<double, kChannelCount> mean{};
  double accel_std = 0;
};

class StillWatch {
 public:
  explicit StillWatch(double fixed_threshold) : fixed_(fixed_threshold) {}

  /// Adds a sample; true when it completed a window (then last() holds it).
  bool add(const RawSample& s, double rate_hz) {
    const auto n = static_cast<std::size_t>(std::max(2.0, std::round(rate_hz / 2)));
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      sum_[c] += s.codes[c];
      sumsq_[c] += static_cast<double>(s.codes[c]) * s.codes[c];
    }
    if (++count_ < n) return false;
    Window w;
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      w.mean[c] = sum_[c] / static_cast<double>(count_);
      if (c < 3) {
        const double var = sumsq_[c] / static_cast<double>(count_) - w.mean[c] * w.mean[c];
        w.accel_std = std::max(w.accel_std, std::sqrt(std::max(0.0, var)));
      }
    }
    sum_ = {};
    sumsq_ = {};
    count_ = 0;
    noise_ = std::min(noise_, w.accel_std);
    steady_ = have_last_;
    for (std::size_t c = 0; c < 3 && steady_; ++c) {
      steady_ = std::fabs(w.mean[c] - last_.mean[c]) <= kSteadyCodes;
    }
    last_ = w;
    have_last_ = true;
    return true;
  }
  [[nodiscard]] bool still() const { return steady_ && last_.accel_std <= threshold(); }
  [[nodiscard]] const Window& last() const { return last_; }
  [[nodiscard]] double threshold() const {
    return fixed_ > 0 ? fixed_ : cal::still_threshold_codes(noise_, 8.0);
  }
  [[nodiscard]] double noise() const { return noise_; }

 private:
  double fixed_;
  std::array<double, kChannelCount> sum_{}, sumsq_{};
  std::size_t count_ = 0;
  Window last_{};
  bool have_last_ = false;
  bool steady_ = false;
  double noise_ = 1e9;
};

// ---------------------------------------------------------------------------------------------
// accel

std::string prompt_for(int pos) {
  static const char* kAxisName[] = {"X", "Y", "Z"};
  return std::string("point the ") + kAxisName[pos / 2] + " axis straight " +
         ((pos % 2) == 0 ? "down" : "up") + " and hold still";
}

/// Why a held position is not the expected one ("" when it is).
std::string check_position(const cal::Vector3& codes, int pos, const cal::CalibrationFile& f,
                           double max_tilt_deg) {
  cal::Vector3 u{};
  double norm = 0;
  int dom = 0;
  for (int i = 0; i < 3; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const double centre = (static_cast<double>(f.accel_max[ui]) + f.accel_min[ui]) / 2.0;
    const double half = std::max(1.0, (static_cast<double>(f.accel_max[ui]) - f.accel_min[ui]) / 2);
    u[ui] = (codes[ui] - centre) / half;  // paper value in g: + = the axis points down
    norm += u[ui] * u[ui];
    if (std::fabs(u[ui]) > std::fabs(u[static_cast<std::size_t>(dom)])) dom = i;
  }
  norm = std::sqrt(norm);
  const double tilt_deg =
      std::acos(std::min(1.0, std::fabs(u[static_cast<std::size_t>(dom)]) / norm)) * 180 /
      3.14159265358979;
  const int held = dom * 2 + (u[static_cast<std::size_t>(dom)] > 0 ? 0 : 1);
  char buf[200];
  if (norm < 0.8 || norm > 1.2) {
    std::snprintf(buf, sizeof buf, "|a| is %.2f g, not near 1 g (is the board being moved?)", norm);
    return buf;
  }
  if (held != pos) {
    std::snprintf(buf, sizeof buf, "this is %s (%.0f deg off it), not %s", kPositionNames[held],
                  tilt_deg, kPositionNames[pos]);
    return buf;
  }
  if (tilt_deg > max_tilt_deg) {
    std::snprintf(buf, sizeof buf, "%s but tilted %.0f deg (at most --max-tilt %.0f)",
                  kPositionNames[pos], tilt_deg, max_tilt_deg);
    return buf;
  }
  return {};
}

/// Waits for the position `step` asks for, held still for its hold time; asks again on a wrong
/// one. The averaged accel codes.
cal::Vector3 take_position(LiveLink& link, StillWatch& watch, const Step& step,
                           const cal::CalibrationFile& f, const LiveOptions& o,
                           double max_tilt_deg) {
  const int pos = position_index(step.what);
  const double hold_s = step.seconds > 0 ? step.seconds : 2.0;
  std::printf("%s: %s\n", step.what.c_str(), prompt_for(pos).c_str());
  std::fflush(stdout);
  const auto deadline = deadline_after(o.timeout_s);
  cal::Vector3 sum{};
  std::size_t held = 0;
  bool moved = true;  // a new attempt needs a move after a refused one
  while (true) {
    if (!watch.add(link.next(deadline, step.what), link.rate_hz())) continue;
    if (!watch.still()) {
      held = 0;
      sum = {};
      moved = true;
      continue;
    }
    if (!moved) continue;
    for (std::size_t c = 0; c < 3; ++c) sum[c] += watch.last().mean[c];
    ++held;
    if (static_cast<double>(held) * 0.5 < hold_s) continue;
    const cal::Vector3 mean{sum[0] / held, sum[1] / held, sum[2] / held};
    const std::string why = check_position(mean, pos, f, max_tilt_deg);
    if (why.empty()) {
      std::printf(
          "%s: taken, accel codes %.1f %.1f %.1f (noise %.1f codes, still threshold %.1f)\n",
          step.what.c_str(), mean[0], mean[1], mean[2], watch.noise(), watch.threshold());
      return mean;
    }
    std::printf("%s: refused: %s; again: %s\n", step.what.c_str(), why.c_str(),
                prompt_for(pos).c_str());
    std::fflush(stdout);
    held = 0;
    sum = {};
    moved = false;
  }
}

std::vector<Step> default_positions() {
  std::vector<Step> s;
  for (const char* n : kPositionNames) s.push_back({n, 0, 0});
  return s;
}

}  // namespace

void run_live_accel(const InputOptions& in, const cal::StillSegmentConfig& still,
                    double max_tilt_deg, bool misalignment, bool paper_only) {
  std::vector<Step> steps = session_steps(in.live, "accelerometer", default_positions());
  std::erase_if(steps, [](const Step& s) { return position_index(s.what) < 0; });
  if (steps.empty()) fail(2, "--script " + in.live.script + ": no positions (x-down .. z-up)");
  cal::CalibrationFile f = load_base(in);
  auto link = std::make_unique<LiveLink>(in.live);
  StillWatch watch(still.max_std_codes);
  std::vector<cal::AccelPosition> positions;
  for (const Step& s : steps) {
    const int pos = position_index(s.what);
    positions.push_back(
        {take_position(*link, watch, s, f, in.live, max_tilt_deg), pos / 2, (pos % 2) == 0});
  }
  link.reset();  // the board client may need the device
  apply_accel(positions, misalignment, paper_only, f);
  save(in, f);
}

// ---------------------------------------------------------------------------------------------
// mag

namespace {

bool enter_pressed() {
  pollfd p{STDIN_FILENO, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0 || (p.revents & POLLIN) == 0) return false;
  char buf[64];
  return ::read(STDIN_FILENO, buf, sizeof buf) > 0;
}

void print_coverage(const cal::SphereCoverage& c, std::size_t samples, bool terminal) {
  std::printf("%scoverage %3.0f %% (%zu of %zu cells; %zu samples, %zu off the sphere)%s",
              terminal ? "\r" : "", 100.0 * c.fraction(), c.cells_covered(), cal::kCoverageCells,
              samples, c.off_sphere(), terminal ? "" : "\n");
  std::fflush(stdout);
}

}  // namespace

void run_live_mag(const InputOptions& in, bool paper_only, std::size_t min_points) {
  const std::vector<Step> steps = session_steps(in.live, "magnetometer", {{"sweep", 0, 0}});
  const auto sweep =
      std::find_if(steps.begin(), steps.end(), [](const Step& s) { return s.what == "sweep"; });
  if (sweep == steps.end()) fail(2, "--script " + in.live.script + ": no \"sweep SECONDS\" step");
  const bool scripted = !in.live.script.empty();
  if (scripted && !(sweep->seconds > 0)) {
    fail(2, in.live.script + ":" + std::to_string(sweep->line) + ": sweep needs its SECONDS");
  }
  cal::CalibrationFile f = load_base(in);
  cal::Vector3 centre{}, radius{};
  cal::expected_mag_sphere(f, centre, radius);
  cal::SphereCoverage coverage(centre, radius);
  auto link = std::make_unique<LiveLink>(in.live);
  std::printf(
      "sweep: turn the board slowly through all orientations (both ways up, about every "
      "axis); %s\n",
      scripted ? "following the script" : "press Enter to finish");
  const auto deadline = deadline_after(in.live.timeout_s);
  std::vector<cal::Vector3> pts;
  std::size_t n = 0;
  while (true) {
    const RawSample s = link->next(deadline, "sweep");
    ++n;
    const bool railed = std::any_of(s.codes.begin() + 6, s.codes.end(),
                                    [](std::uint16_t c) { return c == 0 || c == 0xFFFF; });
    if (!railed) {
      pts.push_back({double(s.codes[6]), double(s.codes[7]), double(s.codes[8])});
      coverage.add(pts.back());
    }
    const auto rate = static_cast<std::size_t>(std::max(1.0, link->rate_hz()));
    if (n % rate == 0) print_coverage(coverage, n, !scripted);
    if (scripted) {
      if (static_cast<double>(n) >= sweep->seconds * link->rate_hz()) break;
    } else if (enter_pressed()) {
      if (coverage.fraction() >= cal::kMinCoverage) break;
      std::printf("\ncoverage %.0f %% is below the %.0f %% required: keep turning\n",
                  100.0 * coverage.fraction(), 100.0 * cal::kMinCoverage);
    }
  }
  link.reset();  // the board client may need the device
  if (!scripted) std::printf("\n");
  std::printf("coverage map (bands from +z to -z, 8 sectors each; # covered):\n%s",
              coverage.map().c_str());
  if (coverage.fraction() < cal::kMinCoverage) {
    fail(1, cal::require_coverage(pts, centre, radius).error());
  }
  apply_mag(pts, paper_only, min_points, f);
  save(in, f);
}

// ---------------------------------------------------------------------------------------------
// gyro

void run_live_gyro(const InputOptions& in, const ahrs::GyroNullConfig& cfg) {
  (void)session_steps(in.live, "gyro", {{"still", 0, 0}});
  cal::CalibrationFile f = load_base(in);
  auto link = std::make_unique<LiveLink>(in.live);
  std::printf("still: keep the board still (%u samples)\n", cfg.samples);
  std::fflush(stdout);
  const auto deadline = deadline_after(in.live.timeout_s);
  ahrs::GyroNullEstimator est{cfg};
  std::size_t used = 0;
  while (true) {
    const auto st = est.add(link->next(deadline, "still"));
    ++used;
    if (st == ahrs::GyroNullEstimator::State::kDone) break;
    if (st != ahrs::GyroNullEstimator::State::kCollecting) {
      std::printf("still: refused (%s): keep the board still; starting again\n", to_string(st));
      std::fflush(stdout);
      est.reset();
      used = 0;
    }
  }
  link.reset();  // the board client may need the device
  apply_gyro_null(est, used, cfg.samples, f);
  save(in, f);
}

// ---------------------------------------------------------------------------------------------

void add_live_options(CLI::App* cmd, InputOptions& o,
                      std::initializer_list<CLI::Option*> recorded) {
  LiveOptions& l = o.live;
  auto* serial =
      cmd->add_option("--serial", l.serial, "live, guided: the board's serial port (tty or pty)");
  cmd->add_option("--baud", l.baud, "with --serial: baud rate")->capture_default_str();
  auto* can = cmd->add_option("--can", l.can, "live, guided: SocketCAN interface (e.g. can0)");
  cmd->add_option("--can-base-id", l.can_base_id, "the board's 11-bit CAN base identifier")
      ->check(CLI::Range(0, 0x7F6))
      ->capture_default_str();
  serial->excludes(can);
  for (CLI::Option* r : recorded) {
    serial->excludes(r);
    can->excludes(r);
  }
  cmd->add_flag("--write-board", l.write_board,
                "live: also write the board's calibration record, read back and compared");
  cmd->add_option("--script", l.script,
                  "live without a terminal: the expected steps, one per line (x-down [HOLD_S] .. "
                  "z-up, sweep SECONDS, still)");
  cmd->add_option("--timeout", l.timeout_s, "live: seconds a step may take")
      ->check(finite_range(1, 3600))
      ->capture_default_str();
}

void save(const InputOptions& o, const cal::CalibrationFile& f) {
  // The result must load: the fixed-point step accepts it.
  auto h = cal::HostCalibration::from_file(f, o.out);
  if (!h) fail(1, h.error());
  if (auto s = cal::save_calibration_file(o.out, f); !s) fail(3, s.error());
  std::printf("wrote %s\n", o.out.c_str());
  if (!o.live.write_board) return;
  const LiveOptions& l = o.live;
  auto c = l.can.empty() ? io::BoardClient::open_serial(l.serial, l.baud)
                         : io::BoardClient::open_can(l.can, l.can_base_id);
  if (!c) fail(1, c.error());
  if (auto w = (*c)->write_calibration(h->fixed()); !w) fail(1, w.error());
  std::printf(
      "wrote the board's calibration record and read it back: identical (CRC-32 0x%08X)%s\n",
      ahrs::make_record(h->fixed()).crc32,
      h->accel_correction() || h->mag_correction()
          ? "; note: the host-only corrections are not part of the board's record"
          : "");
}

}  // namespace ahrs::app::calibrate
