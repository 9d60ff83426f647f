// The rig configuration file (TOML): reading it strictly into a validated lqdg::RigConfig, and
// writing one back. Host only; a microcontroller uses lqdg::default_rig_config().
//
// Every key of config/rig.toml is required, unknown keys are refused, types and array lengths
// are checked (the shared strict reader, toml_reader.hpp), and the result must pass
// lqdg::validate(). Nothing throws; a refusal is an Error whose message is
//   "<file>:<line>:<col>: <dotted.key>: <reason>"   (or "<file>: <key>: <reason>" when the key
//                                                     has no position, e.g. a missing table)
// The default file is found next to the program (install_paths.hpp: default_config_path()).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/host/install_paths.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host {

/// A config file larger than this is refused before it is read (the shipped one is 12 KiB).
inline constexpr std::size_t kMaxConfigBytes = 1024 * 1024;

/// Reads, parses and validates the file at `path` (named in every error message).
[[nodiscard]] Result<RigConfig> load_config_file(const std::string& path);

/// Parses and validates TOML text; `source_name` stands for the file name in error messages.
[[nodiscard]] Result<RigConfig> load_config_string(std::string_view toml_text,
                                                   std::string_view source_name = "<string>");

/// A configuration and the file it came from.
struct ConfigFile {
  std::string path;
  RigConfig config{};
};
/// The programs' --config: the file at `path`, or the default file (default_config_path())
/// when `path` is empty.
[[nodiscard]] Result<ConfigFile> load_config(const std::string& path);

/// Writes `cfg` as TOML in the layout of config/rig.toml (without its comments). Numbers are
/// written in shortest round-trip form, so load_config_string(to_toml(c)) gives back c exactly
/// (for any c that passes validate()). Only the q entries in use are written.
[[nodiscard]] std::string to_toml(const RigConfig& cfg);

}  // namespace lqdg::host
