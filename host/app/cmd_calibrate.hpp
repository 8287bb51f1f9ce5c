// What `ahrs calibrate`'s recorded (cmd_calibrate.cpp) and live, guided (cmd_calibrate_live.cpp)
// paths share: the options, the base file, the fits into the file, the save.
#pragma once

#include <string>
#include <vector>

#include "ahrs/cal/calibration_file.hpp"
#include "ahrs/cal/fits.hpp"
#include "ahrs/calibration.hpp"
#include "commands.hpp"

namespace ahrs::app::calibrate {

inline constexpr Failure fail{"calibrate"};

/// The live link and the guided session (cmd_calibrate_live.cpp).
struct LiveOptions {
  std::string serial;
  std::uint32_t baud = 115200;
  std::string can;
  std::uint16_t can_base_id = 0x100;
  bool write_board = false;
  std::string script;      ///< expected positions, for a session without a terminal
  double timeout_s = 120;  ///< per step
  [[nodiscard]] bool live() const { return !serial.empty() || !can.empty(); }
};

struct InputOptions {
  std::string codes;
  std::string gpadc;
  std::string base;
  std::string out;
  LiveOptions live;
};

/// --serial, --baud, --can, --can-base-id, --write-board, --script, --timeout; the link excludes
/// the recorded inputs `recorded`.
void add_live_options(CLI::App* cmd, InputOptions& o, std::initializer_list<CLI::Option*> recorded);

/// The file with the other sections: --base, or --out when it exists (exit 2 otherwise).
cal::CalibrationFile load_base(const InputOptions& o);
/// Checks that the result loads, writes --out (exit 1 / 3), and with --write-board writes the
/// board's record and reads it back (exit 1).
void save(const InputOptions& o, const cal::CalibrationFile& f);

/// The six-position fit of labelled positions into `f` (printed); exit 1 when it fails.
void apply_accel(const std::vector<cal::AccelPosition>& positions, bool misalignment,
                 bool paper_only, cal::CalibrationFile& f);
/// The ellipsoid fit of magnetometer codes into `f`, refused below the sphere coverage
/// (coverage.hpp); exit 1 when it fails.
void apply_mag(const std::vector<cal::Vector3>& codes, bool paper_only, std::size_t min_points,
               cal::CalibrationFile& f);
/// Prints the estimator's statistics and installs its null into `f`; exit 1 when it has none
/// (`used` samples were fed).
void apply_gyro_null(const ahrs::GyroNullEstimator& est, std::size_t used, std::uint32_t wanted,
                     cal::CalibrationFile& f);

/// The guided sessions on the live link.
void run_live_accel(const InputOptions& in, const cal::StillSegmentConfig& still,
                    double max_tilt_deg, bool misalignment, bool paper_only);
void run_live_mag(const InputOptions& in, bool paper_only, std::size_t min_points);
void run_live_gyro(const InputOptions& in, const ahrs::GyroNullConfig& cfg);

}  // namespace ahrs::app::calibrate
