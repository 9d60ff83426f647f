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
  /// The loop's slewed reference (rad); empty: taken to jump with the setpoint.
  std::vector<double> reference;
};

struct MetricOptions {
  double band_rel = 0.02;      ///< settling band: 2 % of the step ...
  double band_min_rad = 0.002; ///< ... but not tighter than this (0.11°; sensor noise)
  double min_step_rad = 0.0087;///< steps smaller than 0.5° have no settling time / overshoot
  /// The first disturbance on any axis: the peak deviation is measured from here on.
  double first_disturbance_s = std::numeric_limits<double>::infinity();
  /// The first disturbance on this axis: it ends the window of a step that precedes it.
  /// NaN: the same as first_disturbance_s.
  double axis_disturbance_s = std::numeric_limits<double>::quiet_NaN();
  /// Setpoint changes of the other axes (s, ascending): one that comes after a step's reference has
  /// arrived ends its window (that manoeuvre's coupling is a disturbance to this axis, not this
  /// step's response); one during the slew does not (the slew is no failure to settle).
  std::vector<double> other_steps_s;
  double steady_window_s = 1.0;///< steady-state error: mean over the run's last second
  bool wrap = false;           ///< yaw: errors wrapped to [-pi, pi]
};

inline double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a;
}

/// One setpoint step as the reference trajectory shows it (docs/sil.md, Metrics).
struct StepWindow {
  std::size_t start = 0;     ///< the step command (a setpoint change, or the release)
  std::size_t slew_end = 0;  ///< the first sample at which the reference has arrived
  std::size_t end = 0;       ///< exclusive: the next step on this axis, a disturbance on it, or the end
  double travel = 0.0;       ///< the reference's signed travel (rad, unwrapped)
  bool arrived = false;      ///< the reference reached the target inside the window
};

/// The steps of a trace: one at the start (the release, from the initial attitude) and one
/// at every setpoint change before `close_s` (a disturbance on this axis).
inline std::vector<StepWindow> step_windows(const AxisTrace& tr, const MetricOptions& o) {
  std::vector<StepWindow> out;
  const std::size_t n = tr.t.size();
  const bool have_ref = tr.reference.size() == n;
  const double close_s = std::isnan(o.axis_disturbance_s) ? o.first_disturbance_s : o.axis_disturbance_s;
  std::vector<std::size_t> starts{0};
  for (std::size_t i = 1; i < n && tr.t[i] < close_s; ++i)
    if (tr.setpoint[i] != tr.setpoint[i - 1]) starts.push_back(i);
  auto diff = [&](double a, double b) { return o.wrap ? wrap_pi(a - b) : a - b; };
  for (std::size_t k = 0; k < starts.size(); ++k) {
    StepWindow w;
    w.start = starts[k];
    w.end = k + 1 < starts.size() ? starts[k + 1] : n;
    for (std::size_t i = w.start; i < w.end; ++i) {
      if (tr.t[i] >= close_s) {
        w.end = i;
        break;
      }
    }
    if (!have_ref) {  // the reference jumps with the setpoint: the step is the initial error
      w.travel = diff(tr.setpoint[w.start], tr.angle[w.start]);
      w.slew_end = w.start;
      w.arrived = w.end > w.start;
      out.push_back(w);
      continue;
    }
    // The reference's travel, unwrapped step by step, until it stops moving.
    double travel = diff(tr.reference[w.start], tr.angle[w.start]);
    std::size_t i = w.start;
    while (i + 1 < w.end && tr.reference[i + 1] != tr.reference[i]) {
      travel += diff(tr.reference[i + 1], tr.reference[i]);
      ++i;
    }
    // Without wrapping the reference ends at the setpoint: the travel is exactly the initial
    // error (the same bits as the error the loop was judged on before the windows existed).
    w.travel = o.wrap ? travel : tr.setpoint[w.start] - tr.angle[w.start];
    w.slew_end = i;
    w.arrived = i + 1 < w.end;
    if (w.arrived) {
      for (const double ts : o.other_steps_s) {
        if (!(ts > tr.t[w.slew_end])) continue;
        std::size_t j = w.slew_end + 1;
        while (j < w.end && tr.t[j] < ts) ++j;
        w.end = j;
        break;
      }
    }
    out.push_back(w);
  }
  return out;
}

inline AxisMetrics compute_metrics(const AxisTrace& tr, const MetricOptions& o) {
  AxisMetrics m;
  const std::size_t n = tr.t.size();
  if (n < 2) return m;
  auto err = [&](std::size_t i) {
    const double e = tr.setpoint[i] - tr.angle[i];
    return o.wrap ? wrap_pi(e) : e;
  };
  const bool have_ref = tr.reference.size() == n;
  auto ref_err = [&](std::size_t i) {  // against what the loop tracks
    const double e = (have_ref ? tr.reference[i] : tr.setpoint[i]) - tr.angle[i];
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

  // Steps: judged against the target the reference reaches, on the angle unwrapped along the
  // way (a 180° yaw step then has a direction: the reference's). Settling: the time from the
  // step command until the angle stays inside the band for the rest of the window, counted
  // only once the reference has arrived (the slew itself is no failure to settle). The worst
  // step of the run is reported.
  bool any_step = false, all_settled = true;
  double worst_settle = 0.0, worst_over = 0.0;
  for (const StepWindow& w : step_windows(tr, o)) {
    const double step = std::abs(w.travel);
    if (step < o.min_step_rad || w.end <= w.start + 1) continue;
    any_step = true;
    const double band = std::max(o.band_rel * step, o.band_min_rad);
    const double dir = w.travel > 0 ? 1.0 : -1.0;
    // The remaining error to the target: yaw follows the angle's progress along the travel,
    // unwrapped from the start; the other axes need no unwrapping.
    double progress = 0.0, over = 0.0;
    std::size_t last_out = w.start;
    for (std::size_t i = w.start; i < w.end; ++i) {
      if (o.wrap && i > w.start) progress += wrap_pi(tr.angle[i] - tr.angle[i - 1]);
      const double e = o.wrap ? w.travel - progress : tr.setpoint[w.start] - tr.angle[i];
      over = std::max(over, -dir * e);
      if (std::abs(e) > band) last_out = i;
    }
    worst_over = std::max(worst_over, 100.0 * over / step);
    if (w.arrived && last_out + 1 < w.end) {
      worst_settle = std::max(worst_settle, tr.t[last_out + 1] - tr.t[w.start]);
    } else {
      all_settled = false;
    }
  }
  if (any_step) {
    m.overshoot_pct = worst_over;
    if (all_settled) {
      m.settled = true;
      m.settling_time_s = worst_settle;
    }
  }
  // Peak deviation from the reference after the first disturbance starts.
  if (std::isfinite(o.first_disturbance_s)) {
    double peak = 0.0;
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (tr.t[i] < o.first_disturbance_s) continue;
      peak = std::max(peak, std::abs(ref_err(i)));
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
