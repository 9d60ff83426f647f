// The configuration and the gains of a program that flies (lqdg/host/flight_setup.hpp).
#include "lqdg/host/flight_setup.hpp"

#include "lqdg/control/loop_instances.hpp"  // make_loop_setup, instantiated once
#include "lqdg/design/instances.hpp"        // design_rig, instantiated once
#include "lqdg/host/design_flags.hpp"

namespace lqdg::host {

Result<FlightSetup> load_flight_setup(const std::string& config_path) {
  Result<ConfigFile> file = load_config(config_path);
  if (!file) return file.error();
  FlightSetup s;
  s.file = std::move(*file);
  s.loop = make_loop_setup<double>(s.file.config);
  if (!s.loop.gains_ok) {
    return error(s.file.path + ": no valid gains: " + s.loop.reason.c_str());
  }
  s.warnings = design_flags(design_rig<double>(s.file.config, false), s.file.config);
  return s;
}

}  // namespace lqdg::host
