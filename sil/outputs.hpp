// What lqdg-sil writes: a CSV per controller, metrics.json, the comparison table, the plots.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lqdg/host/result.hpp"
#include "sil/metrics.hpp"
#include "sil/scenario.hpp"
#include "sil/simulation.hpp"

namespace lqdg::sil {

/// The CSV columns, in order (docs/sil.md explains each).
std::vector<std::string> csv_columns();

host::Result<void> write_csv(const std::string& path, const RunResult& r);

/// The metrics of one axis of one run (definitions in metrics.hpp / docs/sil.md).
AxisMetrics axis_metrics(const Scenario& sc, const RunResult& r, int axis);

/// {"<controller>": {"<axis>": {"settling_time_s", "overshoot_pct", "steady_state_error_rad",
///  "peak_deviation_rad", "iae_rad_s", "control_effort", "saturation_fraction"}}}, null where a
/// metric does not apply.
nlohmann::ordered_json metrics_json(const Scenario& sc, const std::vector<RunResult>& runs);

/// run.json: the scenario, and per controller whether it flew, its speed (real-time factor),
/// the AHRS samples accepted/refused and the CAN frames.
nlohmann::ordered_json run_json(const Scenario& sc, const std::vector<RunResult>& runs);

/// The human comparison table.
std::string comparison_table(const Scenario& sc, const std::vector<RunResult>& runs,
                             const nlohmann::ordered_json& metrics);

/// Runs plot_sil.py (tools/python/, installed in share/lqdg/; matplotlib) on `dir`: what it
/// printed, or why it could not.
host::Result<std::string> make_plots(const std::string& dir, const Scenario& sc);

}  // namespace lqdg::sil
