// Rig configuration from TOML (host/Linux only; the firmware uses lqdg::default_rig_config()).
//
// The loader is strict: every key of config/rig.toml is required, unknown keys are refused,
// types and array lengths are checked, and the result must pass lqdg::validate(). Nothing
// throws out of these functions: a failure is reported in ConfigResult::error as
//   "<file>:<line>:<col>: <dotted.key>: <reason>"   (or "<file>: <key>: <reason>" when the
//                                                     key has no location, e.g. it is missing)
#pragma once

#include <string>
#include <string_view>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/config/validate.hpp"

namespace lqdg::host {

struct ConfigResult {
  bool ok = false;
  RigConfig config{};  ///< meaningful only when ok
  std::string error;   ///< empty when ok
};

/// Reads and parses the file at `path` (the path is named in every error message).
[[nodiscard]] ConfigResult load_config_file(const std::string& path);

/// Parses TOML text; `source_name` stands for the file name in error messages.
[[nodiscard]] ConfigResult load_config_string(std::string_view toml_text,
                                              std::string_view source_name = "<string>");

/// Absolute path of the shipped config/rig.toml (LQDG_DEFAULT_CONFIG, set by CMake).
[[nodiscard]] const char* default_config_path();

/// Writes `cfg` as TOML in the layout of config/rig.toml (without its comments). Numbers are
/// written in shortest round-trip form, so load_config_string(to_toml(c)) gives back c exactly
/// (for any c that passes validate()). Only the q entries in use are written.
[[nodiscard]] std::string to_toml(const RigConfig& cfg);

}  // namespace lqdg::host
