// The delay-aware per-axis design model: the axis as the loop really has it, with the rotor lag
// and the loop's delay, in discrete time (docs/design-math.md §9).
//
// Continuous plant of one axis (torque T is what the rotors deliver, u what the loop commands):
//   rate' = (T + d)/I,  angle' = rate,  z' = −angle (z = ∫(ref − angle), integrating designs),
//   T' = (u(t − T_d) − T)/τ                       (first-order rotor lag, time constant τ)
// with the whole loop delay T_d = one control period (the command computed at step k acts from
// step k + 1: computation and transport) + the AHRS latency, put at the plant input. For the
// loop transfer function and for the attenuation from d to the performance output it does not
// matter where in the loop a common delay sits (docs/design-math.md §9 shows why).
//
// Discretized exactly (zero-order hold of the delayed input, Åström & Wittenmark,
// Computer-Controlled Systems, 3rd ed., §2.3 "Systems with time delay"): with
// T_d = (m − 1)·dt + s, s ∈ (0, dt], the input during [t_k, t_k + s) is u_{k−m} and during
// [t_k + s, t_{k+1}) is u_{k−m+1}, so
//   x+ = Φ x + Γ_a u_{k−m+1} + Γ_b u_{k−m} + Γ_d d,
//   Γ_a = ∫_0^{dt−s} e^{Aσ} dσ B,  Γ_b = e^{A(dt−s)} ∫_0^{s} e^{Aσ} dσ B.
// The state is x = [rate, angle, z, T, h_1, ..., h_m] (h_i = u_{k−i}, the loop's own command
// history; z only for the integrating designs), m = ceil(T_d/dt) ≤ kMaxDelaySteps. With
// T_d = dt (no AHRS latency) this is the 5-state model [rate, angle, ∫err, T, u_{k−1}].
// The game's disturbance enters the rate directly (E = ZOH of [1/I, 0, 0, 0]'), not through
// the rotor lag: a torque on the gimbal does not wait for the rotors.
// Weights: Q = diag(q_rate, q_angle, q_z, 0, 0, ...) — the torque and the history are not
// penalised (their modes are stable: e^{−dt/τ} and 0, so (Q, A) stays detectable); R, R_d as
// in the double-integrator design.
//
// What the controller feeds back (controller.hpp): the rate and angle it measures, its
// integrator, and T and h from what it knows — its own allocated commands (h) and the torque
// estimate T̂ propagated with the model's torque row:
//   T̂+ = a T̂ + b_recent u_{k−m+1} + b_old u_{k−m},  a = e^{−dt/τ},
//   b_recent = 1 − e^{−(dt−s)/τ},  b_old = e^{−(dt−s)/τ} (1 − e^{−s/τ}).
// Design time only: bounded storage, no heap, no exceptions.
#pragma once

#include <cmath>
#include <cstddef>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/design/riccati.hpp"

namespace lqdg {

/// Largest loop delay in control periods the delay-aware model carries (4 + 8 = 12 states).
inline constexpr int kMaxDelaySteps = kMaxStates - 4;

/// How the modelled delay falls on the control grid: T_d = (steps − 1)·dt + s, s ∈ (0, dt].
template <typename S>
struct DelaySplit {
  int steps = 0;  ///< m = ceil(T_d / dt)
  S s = S(0);     ///< the delay's share of the last period
};

/// Splits `delay` (s, > 0) on the grid of `dt`; steps = 0 if it is not representable.
template <typename S>
DelaySplit<S> split_delay(S delay, S dt) {
  DelaySplit<S> out;
  if (!(delay > S(0)) || !(dt > S(0)) || !std::isfinite(delay) || !std::isfinite(dt)) return out;
  const S ratio = delay / dt;
  int m = static_cast<int>(std::ceil(ratio - S(1e-9)));
  if (m < 1) m = 1;
  if (m > kMaxDelaySteps) return out;
  out.steps = m;
  out.s = delay - static_cast<S>(m - 1) * dt;
  if (out.s > dt) out.s = dt;
  return out;
}

/// The torque row the controller propagates its estimate T̂ with (see the file comment).
template <typename S>
struct TorqueRow {
  int steps = 0;         ///< m: length of the command history (0: no delay model)
  S a = S(0);            ///< T̂ coefficient
  S b_recent = S(0);     ///< coefficient of u_{k−m+1} (u_k itself when m = 1)
  S b_old = S(0);        ///< coefficient of u_{k−m}
  constexpr bool operator==(const TorqueRow&) const = default;
};

/// The physical quantities of one delay-aware axis model.
template <typename S>
struct DelayAxis {
  S inertia = S(0);   ///< kg m²
  S tau = S(0);       ///< rotor lag time constant (s, > 0)
  S delay = S(0);     ///< whole loop delay T_d (s, ≥ dt)
  S dt = S(0);        ///< control period (s)
  bool integral = true;  ///< with z = ∫(ref − angle) (LQIR-DG, LQIR) or without (LQR)
};

/// The discrete delay-aware model of `ax` as a Riccati problem (Q from q[0..1(2)], R = r,
/// R_d = rd; a game if `game`) and its torque row. False if a value is out of range or the
/// delay needs more than kMaxDelaySteps periods.
template <typename S>
bool delay_aware_problem(const DelayAxis<S>& ax, const double* q, S r, S rd, bool game,
                         RiccatiProblem<S, Dyn, Dyn, Dyn>& out, TorqueRow<S>& row) {
  if (!(ax.inertia > S(0)) || !(ax.tau > S(0)) || !std::isfinite(ax.tau) || !(ax.dt > S(0)) ||
      !(ax.delay >= ax.dt * S(1 - 1e-9)))
    return false;
  const DelaySplit<S> sp = split_delay(ax.delay, ax.dt);
  if (sp.steps == 0) return false;
  const int nc = ax.integral ? 4 : 3;  // continuous states [rate, angle, (z), T]
  const int it = nc - 1;               // index of T
  const int m = sp.steps;
  const int n = nc + m;
  // The continuous plant, with u and d as the two input columns.
  RiccatiProblem<S, Dyn, Dyn, Dyn> c;
  c.A.setZero(nc, nc);
  c.A(0, it) = S(1) / ax.inertia;
  c.A(1, 0) = S(1);
  if (ax.integral) c.A(2, 1) = S(-1);
  c.A(it, it) = S(-1) / ax.tau;
  c.B.setZero(nc, 1);
  c.B(it, 0) = S(1) / ax.tau;
  c.E.setZero(nc, 1);
  c.E(0, 0) = S(1) / ax.inertia;
  c.Q.setZero(nc, nc);
  c.R.setConstant(1, 1, S(1));
  c.Rd.setConstant(1, 1, S(1));
  RiccatiProblem<S, Dyn, Dyn, Dyn> full, first, last;
  if (!discretize_problem(c, ax.dt, full)) return false;
  if (!discretize_problem(c, sp.s, first)) return false;  // Φ(s), Γ(s)
  const S rest = ax.dt - sp.s;
  const bool has_rest = rest > ax.dt * S(1e-9);
  if (has_rest && !discretize_problem(c, rest, last)) return false;  // Φ(dt − s), Γ(dt − s)

  out.A.setZero(n, n);
  out.B.setZero(n, 1);
  out.A.topLeftCorner(nc, nc) = full.A;
  // Γ_b = Φ(dt − s) Γ(s) on h_m = u_{k−m}; Γ_a = Γ(dt − s) on u_{k−m+1}.
  for (int i = 0; i < nc; ++i) {
    S gb = S(0), ga = S(0);
    for (int j = 0; j < nc; ++j) gb += (has_rest ? last.A(i, j) : (i == j ? S(1) : S(0))) * first.B(j, 0);
    if (has_rest) ga = last.B(i, 0);
    out.A(i, nc + m - 1) += gb;
    if (m >= 2)
      out.A(i, nc + m - 2) += ga;
    else
      out.B(i, 0) += ga;
  }
  out.B(nc, 0) = S(1);  // h_1+ = u_k
  for (int i = 1; i < m; ++i) out.A(nc + i, nc + i - 1) = S(1);  // h_{i+1}+ = h_i
  if (game) {
    out.E.setZero(n, 1);
    out.E.topRows(nc) = full.E;
    out.Rd.setConstant(1, 1, rd);
  } else {
    out.E.resize(n, 0);
    out.Rd.resize(0, 0);
  }
  out.Q.setZero(n, n);
  out.Q(0, 0) = static_cast<S>(q[0]);
  out.Q(1, 1) = static_cast<S>(q[1]);
  if (ax.integral) out.Q(2, 2) = static_cast<S>(q[2]);
  out.R.setConstant(1, 1, r);

  row.steps = m;
  row.a = std::exp(-ax.dt / ax.tau);
  row.b_recent = has_rest ? S(1) - std::exp(-rest / ax.tau) : S(0);
  row.b_old = (has_rest ? std::exp(-rest / ax.tau) : S(1)) * (S(1) - std::exp(-sp.s / ax.tau));
  return true;
}

}  // namespace lqdg
