// `ahrs calibrate accel|mag|gyro|show|record`: calibrate a board from recorded raw codes and
// write the calibration file (schema v1) or the board's flash record (docs/calibration.md).
//
//   ahrs calibrate accel  (--codes FILE.csv | --gpadc CAPTURE) [--base cal.toml] --out cal.toml
//                         [--misalignment] [--window N] [--still-std CODES] [--max-tilt DEG]
//   ahrs calibrate mag    (--codes ... | --gpadc ...) [--base cal.toml] --out cal.toml
//                         [--paper-only]
//   ahrs calibrate gyro   (--codes ... | --gpadc ...) [--base cal.toml] --out cal.toml
//                         [--samples N] [--max-p2p CODES] [--max-variance CODES2]
//   ahrs calibrate show   --cal cal.toml
//   ahrs calibrate record --cal cal.toml --out record.bin
// accel, mag and gyro also run live, guided, on the board's link (cmd_calibrate_live.cpp):
//   ahrs calibrate accel|mag|gyro (--serial DEV | --can IFACE) --out cal.toml [--write-board]
//                                 [--script FILE] [--timeout S]
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/cal/code_csv.hpp"
#include "ahrs/cal/coverage.hpp"
#include "ahrs/cal/fits.hpp"
#include "ahrs/calibration.hpp"
#include "ahrs/calibration_record.hpp"
#include "ahrs/host/output_file.hpp"
#include "cmd_calibrate.hpp"

namespace ahrs::app {
namespace {

using calibrate::fail;
using calibrate::InputOptions;

void add_input_options(CLI::App* cmd, InputOptions& o) {
  auto* codes = cmd->add_option(
      "--codes", o.codes, "CSV of raw codes (header a_x..m_z or c0..c8; docs/calibration.md)");
  auto* gpadc = cmd->add_option("--gpadc", o.gpadc,
                                "raw capture of the board's $GPADC stream (paper or checked form)");
  codes->excludes(gpadc);
  calibrate::add_live_options(cmd, o, {codes, gpadc});
  cmd->add_option("--base", o.base,
                  "calibration file with the other sections (default: --out when it exists)");
  cmd->add_option("--out", o.out, "calibration file to write (schema v1)")->required();
}

std::vector<RawSample> load_samples(const InputOptions& o) {
  if (o.codes.empty() && o.gpadc.empty()) {
    fail(2,
         "give --codes FILE.csv or --gpadc CAPTURE (recorded), or --serial DEV / --can IFACE "
         "(live, guided)");
  }
  // --base may be --out (the default): it is read whole before --out is replaced.
  const host::FileUse files[] = {
      {"--codes", o.codes, false}, {"--gpadc", o.gpadc, false}, {"--out", o.out, true}};
  if (auto s = host::check_distinct_files(files); !s) fail(2, s.error());
  if (!o.codes.empty()) {
    auto r = cal::read_code_csv(std::filesystem::path(o.codes));
    if (!r) fail(1, r.error());
    return std::move(*r);
  }
  std::uint64_t rejected = 0;
  auto r = cal::read_gpadc_capture(std::filesystem::path(o.gpadc), &rejected);
  if (!r) fail(1, r.error());
  if (rejected > 0) {
    std::fprintf(stderr, "ahrs calibrate: %s: %llu rejected sentences skipped\n", o.gpadc.c_str(),
                 static_cast<unsigned long long>(rejected));
  }
  return std::move(*r);
}

}  // namespace

namespace calibrate {

cal::CalibrationFile load_base(const InputOptions& o) {
  if (o.live.write_board && !o.live.live()) {
    fail(2, "--write-board writes to the board on its link: give --serial DEV or --can IFACE");
  }
  std::string base = o.base;
  if (base.empty()) {
    if (!std::filesystem::exists(o.out)) {
      fail(2, "--out " + o.out +
                  " does not exist yet: pass --base FILE with the other sections (for example "
                  "from `ahrs-board-sim --write-calibration FILE` or a datasheet template)");
    }
    base = o.out;
  }
  auto f = cal::load_calibration_file(base);
  if (!f) fail(1, f.error());
  return *f;
}

namespace {

void print_split(const char* name, const cal::PaperSplit& s, bool with_correction) {
  std::printf("%s max = [%u, %u, %u]\n%s min = [%u, %u, %u]\n", name, s.max[0], s.max[1], s.max[2],
              name, s.min[0], s.min[1], s.min[2]);
  if (with_correction) {
    for (int i = 0; i < 3; ++i) {
      std::printf("%s correction row %d: [%+.6f %+.6f %+.6f]  offset %+.6f\n", name, i,
                  s.correction.matrix[i][0], s.correction.matrix[i][1], s.correction.matrix[i][2],
                  s.correction.offset[i]);
    }
  }
}

/// The fit's paper part into the file's max/min and, unless paper_only, its remainder as the
/// host correction; then printed.
void store_split(const char* name, const cal::PaperSplit& split, bool paper_only,
                 std::array<std::uint16_t, 3>& max, std::array<std::uint16_t, 3>& min,
                 std::optional<cal::AffineCorrection>& correction) {
  max = split.max;
  min = split.min;
  if (paper_only) {
    correction.reset();
  } else {
    correction = split.correction;
  }
  print_split(name, split, !paper_only);
}

}  // namespace

void apply_accel(const std::vector<cal::AccelPosition>& positions, bool misalignment,
                 bool paper_only, cal::CalibrationFile& f) {
  auto fit = cal::fit_accel_six_position(positions, f.g_mps2, misalignment);
  if (!fit) fail(1, fit.error());
  std::printf("six-position fit (%s): rms residual %.5f m/s^2 over %zu positions\n",
              misalignment ? "scale + misalignment" : "per-axis scale", fit->rms_residual,
              fit->points);
  auto split = cal::to_paper_and_correction(*fit, f.g_mps2, ahrs::Sensor::kAccel, f.mounting);
  if (!split) fail(1, split.error());
  store_split("accel", *split, paper_only, f.accel_max, f.accel_min, f.accel_correction);
}

void apply_mag(const std::vector<cal::Vector3>& codes, bool paper_only, std::size_t min_points,
               cal::CalibrationFile& f) {
  cal::EllipsoidFitConfig cfg;
  cfg.field_gauss = f.mag_field_gauss;
  cfg.min_points = min_points;
  auto fit = cal::fit_mag_ellipsoid(codes, cfg);
  if (!fit) fail(1, fit.error());
  std::printf("ellipsoid fit: %zu points, rms |b| residual %.5f gauss (field %.3f gauss)\n",
              fit->points, fit->rms_residual, f.mag_field_gauss);
  // Coverage about the fitted centre, at the radius the file's max/min give (not the fit's: a
  // fit to a still board's noise would map it onto a sphere of its own).
  cal::Vector3 centre{}, radius{};
  cal::expected_mag_sphere(f, centre, radius);
  auto cov = cal::require_coverage(codes, cal::zero_codes(*fit), radius);
  if (!cov) fail(1, cov.error());
  std::printf("sphere coverage %.0f %% (%zu of %zu cells)\n", 100.0 * cov->fraction(),
              cov->cells_covered(), cal::kCoverageCells);
  auto split =
      cal::to_paper_and_correction(*fit, f.mag_field_gauss, ahrs::Sensor::kMag, f.mounting);
  if (!split) fail(1, split.error());
  store_split("mag", *split, paper_only, f.mag_max, f.mag_min, f.mag_correction);
}

void apply_gyro_null(const ahrs::GyroNullEstimator& est, std::size_t used, std::uint32_t wanted,
                     cal::CalibrationFile& f) {
  const auto st = est.stats();
  std::printf(
      "gyro null: %u samples, peak-to-peak %u %u %u codes, variance %.2f %.2f %.2f codes^2\n",
      st.count, st.max_code[0] - st.min_code[0], st.max_code[1] - st.min_code[1],
      st.max_code[2] - st.min_code[2], st.variance_q8[0] / 256.0, st.variance_q8[1] / 256.0,
      st.variance_q8[2] / 256.0);
  auto null = est.null_q15();
  if (!null) {
    if (est.state() == ahrs::GyroNullEstimator::State::kCollecting) {
      fail(1, "only " + std::to_string(used) + " samples, --samples asks for " +
                  std::to_string(wanted));
    }
    fail(1, std::string("the start-up is not usable: ") + to_string(est.state()) +
                " (keep the board still; check --max-p2p / --max-variance)");
  }
  f.gyro_null_codes =
      cal::Vector3{(*null)[0] / 32768.0, (*null)[1] / 32768.0, (*null)[2] / 32768.0};
  std::printf("gyro null = [%.5f, %.5f, %.5f] codes\n", (*f.gyro_null_codes)[0],
              (*f.gyro_null_codes)[1], (*f.gyro_null_codes)[2]);
}

}  // namespace calibrate

namespace {

// --------------------------------------------------------------------------------------------

struct AccelOptions {
  InputOptions in;
  bool misalignment = false;
  bool paper_only = false;
  cal::StillSegmentConfig still{};
  double max_tilt_deg = 20.0;
  const CLI::Option* still_std_flag = nullptr;  ///< given: the threshold is the user's
};

// The still threshold: the user's --still-std, or adapted to the measured noise. Prints both.
void choose_still_threshold(const std::vector<RawSample>& samples, AccelOptions& o) {
  const double noise = cal::accel_noise_codes(samples, o.still.window);
  const bool given = o.still_std_flag != nullptr && o.still_std_flag->count() > 0;
  if (!given) o.still.max_std_codes = cal::still_threshold_codes(noise, o.still.max_std_codes);
  std::printf(
      "accel noise %.1f codes (std, quietest quarter of the %zu-sample windows); still "
      "threshold %.1f codes (%s)\n",
      noise, o.still.window, o.still.max_std_codes,
      given ? "--still-std" : "3 x the noise, at least the default 8; --still-std sets it");
  if (given && noise > o.still.max_std_codes) {
    std::printf(
        "note: the noise is above --still-std %.1f: no window can be still; try "
        "--still-std %.0f\n",
        o.still.max_std_codes, std::ceil(cal::still_threshold_codes(noise, o.still.max_std_codes)));
  }
}

void run_accel(AccelOptions o) {
  if (o.in.live.live()) {
    const bool given = o.still_std_flag != nullptr && o.still_std_flag->count() > 0;
    if (!given) o.still.max_std_codes = 0;  // adapt to the measured noise
    calibrate::run_live_accel(o.in, o.still, o.max_tilt_deg, o.misalignment, o.paper_only);
    return;
  }
  const auto samples = load_samples(o.in);
  cal::CalibrationFile f = calibrate::load_base(o.in);
  choose_still_threshold(samples, o);
  const auto segs = cal::find_still_segments(samples, o.still);
  std::printf("%zu samples, %zu still positions\n", samples.size(), segs.size());
  std::vector<cal::Vector3> means;
  for (const auto& s : segs) {
    std::printf("  samples %zu..%zu: accel codes %.1f %.1f %.1f\n", s.begin, s.end, s.mean[0],
                s.mean[1], s.mean[2]);
    means.push_back({s.mean[0], s.mean[1], s.mean[2]});
  }
  auto labelled = cal::label_positions(means, o.max_tilt_deg);
  if (!labelled) fail(1, labelled.error());
  calibrate::apply_accel(*labelled, o.misalignment, o.paper_only, f);
  calibrate::save(o.in, f);
}

struct MagOptions {
  InputOptions in;
  bool paper_only = false;
  std::size_t min_points = 200;
};

void run_mag(const MagOptions& o) {
  if (o.in.live.live()) {
    calibrate::run_live_mag(o.in, o.paper_only, o.min_points);
    return;
  }
  const auto samples = load_samples(o.in);
  cal::CalibrationFile f = calibrate::load_base(o.in);
  std::vector<cal::Vector3> pts;
  std::size_t railed = 0;
  for (const auto& s : samples) {
    bool rail = false;
    for (std::size_t i = 6; i < 9; ++i) rail = rail || s.codes[i] == 0 || s.codes[i] == 0xFFFF;
    if (rail) {
      ++railed;
      continue;
    }
    pts.push_back({static_cast<double>(s.codes[6]), static_cast<double>(s.codes[7]),
                   static_cast<double>(s.codes[8])});
  }
  if (railed > 0) std::printf("%zu samples with a railed magnetometer code skipped\n", railed);
  calibrate::apply_mag(pts, o.paper_only, o.min_points, f);
  calibrate::save(o.in, f);
}

struct GyroOptions {
  InputOptions in;
  ahrs::GyroNullConfig cfg{};
  std::size_t skip = 0;
};

void run_gyro(const GyroOptions& o) {
  if (o.in.live.live()) {
    calibrate::run_live_gyro(o.in, o.cfg);
    return;
  }
  const auto samples = load_samples(o.in);
  cal::CalibrationFile f = calibrate::load_base(o.in);
  ahrs::GyroNullEstimator est{o.cfg};
  std::size_t used = 0;
  for (std::size_t k = o.skip; k < samples.size(); ++k) {
    if (est.add(samples[k]) != ahrs::GyroNullEstimator::State::kCollecting) break;
    ++used;
  }
  calibrate::apply_gyro_null(est, used, o.cfg.samples, f);
  calibrate::save(o.in, f);
}
void run_show(const std::string& path) {
  auto h = cal::HostCalibration::load(path);
  if (!h) fail(1, h.error());
  const ahrs::Calibration& c = h->fixed();
  static const char* kNames[] = {"accel x", "accel y", "accel z", "gyro x", "gyro y",
                                 "gyro z",  "mag x",   "mag y",   "mag z"};
  static const char* kUnits[] = {"m/s^2", "rad/s", "gauss"};
  std::printf("%s: valid; fixed point: null Q16.15 codes, scale = mant * 2^-shift (Q12.20 out)\n",
              path.c_str());
  for (std::size_t i = 0; i < kChannelCount; ++i) {
    const auto& p = c.channel[i];
    std::printf("  %-8s null %11d (%10.4f codes)  mant %10d shift %2u  = %.9e %s/code\n", kNames[i],
                p.null_q15, p.null_codes(), p.scale_mant, p.scale_shift, p.scale_per_code(),
                kUnits[i / 3]);
  }
  std::printf("  gyro null: %s\n", c.gyro_null_valid ? "from the file" : "measured at start-up");
  std::printf("  accel correction: %s, mag correction: %s\n", h->accel_correction() ? "yes" : "no",
              h->mag_correction() ? "yes" : "no");
  std::printf("  flash record: %zu bytes, CRC-32 0x%08X\n", ahrs::kRecordSize,
              ahrs::make_record(c).crc32);
}

void run_record(const std::string& cal_path, const std::string& out) {
  auto h = cal::HostCalibration::load(cal_path);
  if (!h) fail(1, h.error());
  std::array<std::byte, ahrs::kRecordSize> bytes{};
  auto n = ahrs::serialize(h->fixed(), bytes);
  if (!n) fail(1, std::string("serialize: ") + n.status().str());
  const host::FileUse files[] = {{"--cal", cal_path, false}, {"--out", out, true}};
  if (auto s = host::check_distinct_files(files); !s) fail(2, s.error());
  host::OutputFile f;
  if (auto s = f.open(out, host::WriteMode::kReplace); !s) fail(3, s.error());
  if (auto s = f.write({reinterpret_cast<const char*>(bytes.data()), *n}); !s) fail(3, s.error());
  if (auto s = f.commit(); !s) fail(3, s.error());
  std::printf("wrote %s (%zu bytes, CRC-32 0x%08X)%s\n", out.c_str(), *n,
              ahrs::make_record(h->fixed()).crc32,
              h->accel_correction() || h->mag_correction()
                  ? "; note: the host-only corrections are not part of the board's record"
                  : "");
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "calibrate", "Calibrate a board from recorded raw codes; write the calibration file");
  cmd->require_subcommand(1);

  static AccelOptions accel;
  auto* a = cmd->add_subcommand(
      "accel", "Six-position least-squares accelerometer fit (each axis held down and up)");
  add_input_options(a, accel.in);
  a->add_flag("--misalignment", accel.misalignment,
              "fit a full 3x3 matrix (scale, misalignment, cross-axis), not only per-axis scale");
  a->add_flag("--paper-only", accel.paper_only,
              "write only max/min (the paper's model), no [accel.correction]");
  a->add_option("--window", accel.still.window, "samples per stillness window")
      ->capture_default_str();
  accel.still_std_flag =
      a->add_option("--still-std", accel.still.max_std_codes,
                    "a window is still when each accel axis std is at most this (codes; default: "
                    "3 x the measured noise, at least 8)")
          ->capture_default_str();
  a->add_option("--max-tilt", accel.max_tilt_deg, "largest angle of a position from its axis (deg)")
      ->capture_default_str();
  a->callback([] { run_accel(accel); });

  static MagOptions mag;
  auto* m = cmd->add_subcommand(
      "mag",
      "Magnetometer ellipsoid fit (hard and soft iron) from a sweep through all orientations");
  add_input_options(m, mag.in);
  m->add_flag("--paper-only", mag.paper_only,
              "write only max/min (centre and diagonal scale), no [mag.correction]");
  m->add_option("--min-points", mag.min_points, "fewest samples accepted")->capture_default_str();
  m->callback([] { run_mag(mag); });

  static GyroOptions gyro;
  auto* g = cmd->add_subcommand("gyro", "Gyro null from a still recording (writes gyro.null)");
  add_input_options(g, gyro.in);
  g->add_option("--samples", gyro.cfg.samples, "samples to average")->capture_default_str();
  g->add_option("--skip", gyro.skip, "samples to skip at the start")->capture_default_str();
  g->add_option("--max-p2p", gyro.cfg.max_peak_to_peak_codes, "largest peak-to-peak (codes)")
      ->capture_default_str();
  g->add_option("--max-variance", gyro.cfg.max_variance_codes2, "largest variance (codes^2)")
      ->capture_default_str();
  gyro.cfg.max_accel_mag_peak_to_peak_codes = 2000;
  g->add_option("--max-accel-mag-p2p", gyro.cfg.max_accel_mag_peak_to_peak_codes,
                "largest accel/mag peak-to-peak (codes; catches a constant-rate turn; 0 = off)")
      ->capture_default_str();
  g->callback([] { run_gyro(gyro); });

  static std::string show_path;
  auto* s = cmd->add_subcommand("show", "Check a calibration file and print its fixed-point form");
  s->add_option("--cal", show_path, "calibration file")->required();
  s->callback([] { run_show(show_path); });

  static std::string record_cal, record_out;
  auto* r = cmd->add_subcommand("record", "Write the board's flash calibration record (108 bytes)");
  r->add_option("--cal", record_cal, "calibration file")->required();
  r->add_option("--out", record_out, "record file (binary)")->required();
  r->callback([] { run_record(record_cal, record_out); });
}

}  // namespace ahrs::app
