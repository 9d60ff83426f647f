// The report of `lqdg-design rig`: the three axes designed for the three controllers at the
// loop period, as JSON and as the human-readable table. The solvers are instantiated once, in
// lqdg::design_instances (design_rig_double), not in every program or test that reports.
#pragma once

#include <string>
#include <string_view>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/design/axis_design.hpp"
#include "lqdg/host/design_json.hpp"
#include "lqdg/host/robustness.hpp"

namespace lqdg::host {

/// lqdg::design_rig<double>(cfg, with_scale_min), compiled once in the design_report library
/// so that lqdg-design's main() and the tests that call it do not compile the solvers again
/// (an ASan build of each such file needs gigabytes).
[[nodiscard]] RigDesign<double> design_rig_double(const RigConfig& cfg, bool with_scale_min);

/// How many of the nine designs (3 axes x lqdg, lqir, lqr) failed.
[[nodiscard]] int failed_designs(const RigDesign<double>& d);

/// The smallest admissible R_d of axis `a`: rd_scale_min * rd (NaN when not computed).
[[nodiscard]] double rd_min_of(const RigDesign<double>& d, const RigConfig& cfg, int a);

/// {"config", "dt", "ok", "axes": {"roll": {"lqdg": .., "lqir": .., "lqr": .., "rd", "rd_min",
///  "rd_margin"}, ..}, "flags": [..]}; rd_min = rd_scale_min * rd (null when not computed),
/// rd_margin = rd / rd_min - 1; flags: design_flags() (design_flags.hpp).
/// With `rob`, each axis also gets "robustness": {"real": {"lqdg": {..}, ..}, "design": {..},
/// "bound", "certified"} and the top level "certified" and the loop models.
[[nodiscard]] design_json::Json rig_to_json(const RigDesign<double>& d, const RigConfig& cfg,
                                            std::string_view config_path,
                                            const RigRobustness* rob = nullptr);

/// make_loop_setup<double>(cfg) analysed by analyse_rig (the configuration's delays).
[[nodiscard]] RigRobustness rig_robustness(const RigConfig& cfg);

/// Every LQIR-DG certificate that fails, one line each ("" if all hold).
[[nodiscard]] std::string certificate_failures(const RigRobustness& rob);

/// The human-readable table of `lqdg-design rig`, with the design's flags at the end.
[[nodiscard]] std::string rig_table(const RigDesign<double>& d, const RigConfig& cfg,
                                    std::string_view config_path,
                                    const RigRobustness* rob = nullptr);

/// `s` made safe for one line of a report or a // comment: control characters become '?'.
[[nodiscard]] std::string one_line(std::string_view s);

}  // namespace lqdg::host
