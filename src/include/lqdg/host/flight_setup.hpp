// What a program that flies needs before its loop starts: the rig configuration (--config, or
// the default found next to the program) and the gains designed from it at its loop period.
// lqdg-fw and lqdg-sil start the same way, with the same refusals.
#pragma once

#include <string>
#include <vector>

#include "lqdg/control/loop.hpp"
#include "lqdg/host/config_toml.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host {

struct FlightSetup {
  ConfigFile file;          ///< the configuration and the path it came from
  LoopSetup<double> loop;   ///< gains_ok is true
  /// The design's flags (design_flags.hpp): printed as warnings before the loop starts.
  std::vector<std::string> warnings;
};

/// Loads `config_path` (the default file when empty) and designs the loop's gains; the reason
/// instead: the loader's, or `path: no valid gains: <why>` when the design has no solution.
[[nodiscard]] Result<FlightSetup> load_flight_setup(const std::string& config_path);

}  // namespace lqdg::host
