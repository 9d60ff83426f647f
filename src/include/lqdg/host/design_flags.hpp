// What a design that validates and solves may still do badly on the rig, said before a flight:
// `lqdg-design rig` prints these flags (table and JSON), lqdg-sil and lqdg-fw print them as
// warnings when they start. They are not refusals: the gains exist and are what the weights
// ask for, but the weights may not be what was meant.
#pragma once

#include <string>
#include <vector>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/design/axis_design.hpp"

namespace lqdg::host {

/// A closed-loop mode slower than this time constant is flagged (its error takes 4x as long to
/// settle to 2 %).
inline constexpr double kSlowModeTimeConstantS = 5.0;

/// One sentence per problem, each naming the axis and the controller:
///  * saturated: a 1 deg angle error alone demands more torque (K_angle x 1 deg) than the rotors
///    can give (lqdg::axis_torque_authority): the loop runs saturated for any step, and its
///    linear design says little about how it flies;
///  * slow: a closed-loop mode of A - BK with a time constant over kSlowModeTimeConstantS;
///  * fast: a closed-loop mode faster than one loop period (|ln z| > 1): the design relies on a
///    loop without delay and rotors without lag, which the rig does not have.
/// Designs that failed are not flagged (their failure is the report).
[[nodiscard]] std::vector<std::string> design_flags(const RigDesign<double>& d,
                                                    const RigConfig& cfg);

}  // namespace lqdg::host
