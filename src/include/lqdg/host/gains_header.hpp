// The gains header of `lqdg-design rig --emit-header`: the designed gains as constexpr arrays
// (namespace lqdg::generated) for a target that cannot run the solvers at start-up.
#pragma once

#include <string>
#include <string_view>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/design/axis_design.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host {

/// The header's text; the reason instead when any design failed (then nothing may be written).
[[nodiscard]] Result<std::string> rig_gains_header(const RigDesign<double>& d,
                                                   const RigConfig& cfg,
                                                   std::string_view config_path);

}  // namespace lqdg::host
