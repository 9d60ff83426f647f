// Step-response and disturbance-rejection figures of one axis of a SIL run (docs/sil.md
// defines them; metrics.json carries them per controller and axis).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "lqdg/base/units.hpp"

namespace lqdg::sil {

struct AxisMetrics {
  std::optional<double> settling_time_s;        ///< null: no step, or it did not settle
  std::optional<double> overshoot_pct;          ///< null: no step
  std::optional<double> steady_state_error_rad; ///< mean error over the run's last stretch
  std::optional<double> peak_deviation_rad;     ///< null: no disturbance
  double iae_rad_s = 0.0;                       ///< ∫|e| dt over the run
  double control_effort = 0.0;                  ///< ∫u² dt (N² m² s) of the axis torque
  double saturation_fraction = 0.0;             ///< share of steps the mixer saturated the axis
  bool settled = false;                         ///< a step settled inside its window
};

/// One axis of a recorded run, sampled once per control step from t = 0.
struct AxisTrace {
  std::vector<double> t;          ///< s
  std::vector<double> angle;      ///< true angle (rad)
  std::vector<double> setpoint;   ///< rad
  std::vector<double> torque;     ///< allocated torque (N m)
  std::vector<std::uint8_t> saturated;
};

struct MetricOptions {
  double band_rel = 0.02;      ///< settling band: 2 % of the step ...
  double band_min_rad = 0.002; ///< ... but not tighter than this (0.11°; sensor noise)
  double min_step_rad = 0.0087;///< steps smaller than 0.5° have no settling time / overshoot
  double first_disturbance_s = std::numeric_limits<double>::infinity();
  double steady_window_s = 1.0;///< steady-state error: mean over the run's last second
  bool wrap = false;           ///< yaw: errors wrapped to [-pi, pi]
};

inline double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a;
}

inline AxisMetrics compute_metrics(const AxisTrace& tr, const MetricOptions& o) {
  AxisMetrics m;
  const std::size_t n = tr.t.size();
  if (n < 2) return m;
  auto err = [&](std::size_t i) {
    const double e = tr.setpoint[i] - tr.angle[i];
    return o.wrap ? wrap_pi(e) : e;
  };
  // Integrals (trapezoid) and saturation share over the whole run.
  std::size_t sat = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sat += tr.saturated[i] != 0 ? 1U : 0U;
    if (i == 0) continue;
    const double dt = tr.t[i] - tr.t[i - 1];
    m.iae_rad_s += 0.5 * (std::abs(err(i)) + std::abs(err(i - 1))) * dt;
    m.control_effort += 0.5 * (tr.torque[i] * tr.torque[i] + tr.torque[i - 1] * tr.torque[i - 1]) * dt;
  }
  m.saturation_fraction = static_cast<double>(sat) / static_cast<double>(n);

  // The step: from the last setpoint change before the first disturbance (or t = 0) to the
  // first disturbance (or the end).
  std::size_t start = 0;
  for (std::size_t i = 1; i < n && tr.t[i] < o.first_disturbance_s; ++i) {
    if (tr.setpoint[i] != tr.setpoint[i - 1]) start = i;
  }
  std::size_t end = n;  // exclusive
  for (std::size_t i = start; i < n; ++i) {
    if (tr.t[i] >= o.first_disturbance_s) {
      end = i;
      break;
    }
  }
  const double e0 = err(start);
  const double step = std::abs(e0);
  if (step >= o.min_step_rad && end > start + 1) {
    const double band = std::max(o.band_rel * step, o.band_min_rad);
    const double dir = e0 > 0 ? 1.0 : -1.0;  // the error starts on this side of zero
    double over = 0.0;
    std::size_t last_out = start;
    for (std::size_t i = start; i < end; ++i) {
      const double e = err(i);
      over = std::max(over, -dir * e);  // beyond the setpoint
      if (std::abs(e) > band) last_out = i;
    }
    m.overshoot_pct = 100.0 * over / step;
    if (last_out + 1 < end) {
      m.settled = true;
      m.settling_time_s = tr.t[last_out + 1] - tr.t[start];
    }
  }
  // Peak deviation after the first disturbance starts.
  if (std::isfinite(o.first_disturbance_s)) {
    double peak = 0.0;
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (tr.t[i] < o.first_disturbance_s) continue;
      peak = std::max(peak, std::abs(err(i)));
      any = true;
    }
    if (any) m.peak_deviation_rad = peak;
  }
  // Steady-state error: the mean (signed) error over the last window of the run.
  const double t_end = tr.t[n - 1];
  double sum = 0.0;
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (tr.t[i] >= t_end - o.steady_window_s) {
      sum += err(i);
      ++k;
    }
  }
  if (k > 0 && t_end - tr.t[0] >= 2.0 * o.steady_window_s) {
    m.steady_state_error_rad = sum / static_cast<double>(k);
  }
  return m;
}

}  // namespace lqdg::sil
