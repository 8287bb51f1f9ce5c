// The host's configuration file (TOML) for `ahrs run|record|replay`, and the session it asks for.
//
// Every key is optional; command-line flags override the file. The keys, their defaults, ranges
// and meaning come from the option table (options.hpp); config_reference() prints them and
// docs/host.md holds that text. Unknown keys, wrong types and bad values are errors that name
// the file, the line and the key (ahrs/host/toml_reader.hpp), e.g.
//   ahrs.toml:12: output.format: expected "csv" or "jsonl", got "xml"
#pragma once

#include <string>
#include <string_view>

#include "ahrs/host/expected.hpp"
#include "ahrs/io/options.hpp"
#include "ahrs/io/session.hpp"

namespace ahrs::io {

/// Applies the TOML `text` onto `opts`, all or nothing. `source_name` starts every message;
/// `base_dir` resolves relative paths (calibration.file).
host::Expected<void> apply_config_text(std::string_view text, std::string_view source_name,
                                       const std::string& base_dir, RunOptions& opts);

/// Reads `path` and applies it (relative paths inside resolve against its folder).
host::Expected<void> load_config_file(const std::string& path, RunOptions& opts);

/// The session of `ahrs run` and `ahrs record`: the input from opts.serial or opts.can (one of
/// them must be given), the calibration file loaded (required unless `calibration_optional`).
host::Expected<SessionConfig> live_session_config(const RunOptions& opts,
                                                  bool calibration_optional);

/// The session reading input `kind` from `device` (e.g. InputKind::kLog and the replayed file).
host::Expected<SessionConfig> make_session_config(const RunOptions& opts, InputKind kind,
                                                  const std::string& device,
                                                  bool calibration_optional);

}  // namespace ahrs::io
