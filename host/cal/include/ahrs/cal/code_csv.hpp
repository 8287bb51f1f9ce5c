// Raw ADC codes from a CSV file: the input of `ahrs calibrate` until it reads recorded logs.
//
// Format: '#' lines and blank lines are ignored; the first other line is a header; then one row
// per sample set. The nine channels are found by name, either
//     a_x,a_y,a_z,g_x,g_y,g_z,m_x,m_y,m_z     (also ax..mz without underscore)
// or  c0,c1,...,c8                            (RawSample order: accel, gyro, mag)
// Other columns (t, counter, ...) are ignored. Values are decimal (0..65535) or hex with 0x
// (0x0000..0xFFFF, as in the $GPADC frame). Every row must have as many fields as the header.
//
//   # board 17, six positions
//   t,a_x,a_y,a_z,g_x,g_y,g_z,m_x,m_y,m_z
//   0.00,32000,32010,40000,32768,32770,32766,30600,33000,33100
#pragma once

#include <cstdint>
#include <filesystem>
#include <istream>
#include <string_view>
#include <vector>

#include "ahrs/host/expected.hpp"
#include "ahrs/sample.hpp"

namespace ahrs::cal {

/// Reads all rows. Errors name the source, line and column ("codes.csv:12: m_y: ...").
host::Expected<std::vector<RawSample>> read_code_csv(std::istream& in,
                                                     std::string_view source_name = "codes.csv");
host::Expected<std::vector<RawSample>> read_code_csv(const std::filesystem::path& path);

/// The sample sets of a raw capture of the board's $GPADC text stream (paper or checked form,
/// e.g. `ahrs-board-sim --out FILE` or a serial capture), decoded with common's GpadcDecoder.
/// Rejected sentences are skipped and counted in `rejected` (when given); status sentences are
/// ignored. An error when the file cannot be read or holds no frame at all.
host::Expected<std::vector<RawSample>> read_gpadc_capture(std::istream& in,
                                                          std::string_view source_name = "capture",
                                                          std::uint64_t* rejected = nullptr);
host::Expected<std::vector<RawSample>> read_gpadc_capture(const std::filesystem::path& path,
                                                          std::uint64_t* rejected = nullptr);

}  // namespace ahrs::cal
