// Per-axis design models of the 3-DoF rig and the gain design of all three axes.
//
// Around hover each axis is a double integrator driven by its torque (docs/references.md §4):
//   x = [rate, angle],  A = [[0, 0], [1, 0]],  B = [1/I, 0]'.
// The LQIR-DG controller adds one integrator per axis, x_a = [rate, angle, ∫(angle_ref − angle)]
// (at design time angle_ref = 0, so the third state's derivative is −angle), and plays the
// game against a disturbance torque entering like the control torque (E = B).
// The paper's own augmentation [rate, angle, ∫rate, ∫angle] is offered only to be refused:
// ∫rate − angle is constant, an uncontrollable mode at s = 0 (z = 1), so no stabilizing gain
// exists, and the solver says so (Status::not_stabilizable).
//
// Three controllers per axis are designed at the loop period by exact ZOH + discrete Riccati:
//   lqdg: the LQIR-DG game (3 states),
//   lqir: the same 3-state model and Q, R with plain LQR (isolates what the game adds),
//   lqr:  the LQR paper's baseline on [rate, angle], no integral action.
#pragma once

#include <array>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/design/delay_model.hpp"
#include "lqdg/design/riccati.hpp"

namespace lqdg {

/// Continuous per-axis model with the chosen augmentation (3 or 4 states), as a game with
/// E = B, Q = diag(w.q), R = w.r, R_d = w.rd. Bounded-dynamic size (augmentation is runtime).
template <typename S>
RiccatiProblem<S, Dyn, Dyn, Dyn> axis_game_model(S inertia, Augmentation aug,
                                                 const GameAxisWeights& w) {
  RiccatiProblem<S, Dyn, Dyn, Dyn> p;
  const int n = aug == Augmentation::paper_4state ? 4 : 3;
  p.A.setZero(n, n);
  p.A(1, 0) = S(1);  // angle' = rate
  if (aug == Augmentation::paper_4state) {
    p.A(2, 0) = S(1);  // (∫rate)' = rate
    p.A(3, 1) = S(1);  // (∫angle)' = angle
  } else {
    p.A(2, 1) = S(-1);  // (∫(ref − angle))' = −angle at ref = 0
  }
  p.B.setZero(n, 1);
  p.B(0, 0) = S(1) / inertia;
  p.E = p.B;
  p.Q.setZero(n, n);
  for (int i = 0; i < n; ++i) p.Q(i, i) = static_cast<S>(w.q[static_cast<std::size_t>(i)]);
  p.R.setConstant(1, 1, static_cast<S>(w.r));
  p.Rd.setConstant(1, 1, static_cast<S>(w.rd));
  return p;
}

/// The default 3-state game model in fixed-size storage (the flight-path instantiation).
template <typename S>
RiccatiProblem<S, 3, 1, 1> axis_game_model3(S inertia, const GameAxisWeights& w) {
  RiccatiProblem<S, 3, 1, 1> p;
  p.A << 0, 0, 0, 1, 0, 0, 0, -1, 0;
  p.B << S(1) / inertia, 0, 0;
  p.E = p.B;
  p.Q.setZero();
  for (int i = 0; i < 3; ++i) p.Q(i, i) = static_cast<S>(w.q[static_cast<std::size_t>(i)]);
  p.R(0, 0) = static_cast<S>(w.r);
  p.Rd(0, 0) = static_cast<S>(w.rd);
  return p;
}

/// The LQR paper's baseline model: [rate, angle], no integrator.
template <typename S>
LqrProblem<S, 2, 1> axis_lqr_model(S inertia, const LqrAxisWeights& w) {
  LqrProblem<S, 2, 1> p;
  p.A << 0, 0, 1, 0;
  p.B << S(1) / inertia, 0;
  p.Q.setZero();
  p.Q(0, 0) = static_cast<S>(w.q[0]);
  p.Q(1, 1) = static_cast<S>(w.q[1]);
  p.R(0, 0) = static_cast<S>(w.r);
  return p;
}

/// Drops the disturbance channel of a problem (LQIR from the LQIR-DG model).
template <typename S, int N, int M, int D>
LqrProblem<S, N, M> without_disturbance(const RiccatiProblem<S, N, M, D>& g) {
  LqrProblem<S, N, M> p;
  p.A = g.A;
  p.B = g.B;
  p.Q = g.Q;
  p.R = g.R;
  // No disturbance: E has no columns (and, with D = 0, Eigen keeps no row count for it).
  return p;
}

/// ZOH at dt, then the discrete solve. A bad dt is reported as invalid_input.
template <typename S, int N, int M, int D>
RiccatiSolution<S, N, M, D> design_discrete(const RiccatiProblem<S, N, M, D>& continuous, S dt,
                                            const SolveOptions<S>& opt = {}) {
  RiccatiProblem<S, N, M, D> discrete;
  if (!discretize_problem(continuous, dt, discrete)) {
    RiccatiSolution<S, N, M, D> bad;
    bad.status = Status::invalid_input;
    bad.message.set("the loop period must be a positive finite number of seconds (got %g) and "
                    "the model finite",
                    double(dt));
    return bad;
  }
  return solve_discrete(discrete, opt);
}

/// The delay-aware designs of one axis (delay_model.hpp), always solved in double: the
/// 6- to 12-state problems are badly scaled for single precision, and they run once at start-up.
struct DelayAxisDesign {
  RiccatiSolution<double, Dyn, Dyn, Dyn> lqdg;  ///< game on [rate, angle, z, T, h..]
  RiccatiSolution<double, Dyn, Dyn, Dyn> lqir;  ///< LQR on the same model
  RiccatiSolution<double, Dyn, Dyn, Dyn> lqr;   ///< LQR on [rate, angle, T, h..]
  TorqueRow<double> row;                        ///< the controller's torque estimate
  /// Smallest admissible R_d of the game on this model (NaN if not computed).
  double rd_min = std::numeric_limits<double>::quiet_NaN();
};

/// The designed gains of all three axes for the three controllers.
template <typename S>
struct RigDesign {
  std::array<RiccatiSolution<S, 3, 1, 1>, kAxisCount> lqdg;  ///< LQIR-DG game, 3 states
  std::array<RiccatiSolution<S, 3, 1, 0>, kAxisCount> lqir;  ///< LQR on the 3-state model
  std::array<RiccatiSolution<S, 2, 1, 0>, kAxisCount> lqr;   ///< LQR baseline, 2 states
  /// Smallest admissible scale of each axis' R_d at the loop period (NaN if not computed);
  /// of the double-integrator game.
  std::array<S, kAxisCount> rd_scale_min{};
  S dt = S(0);
  /// The model the loop flies (cfg.design.model); the double-integrator designs above are
  /// always made (the reports compare the two), the delay-aware ones below only for
  /// DesignModel::delay_aware.
  DesignModel model = DesignModel::double_integrator;
  std::array<DelayAxisDesign, kAxisCount> delay{};
  double loop_delay_s = 0.0;  ///< the delay-aware model's T_d = period + sensor latency

  [[nodiscard]] bool ok() const {
    for (int a = 0; a < kAxisCount; ++a) {
      if (!lqdg[a].ok() || !lqir[a].ok() || !lqr[a].ok()) return false;
      if (model == DesignModel::delay_aware &&
          (!delay[a].lqdg.ok() || !delay[a].lqir.ok() || !delay[a].lqr.ok()))
        return false;
    }
    return true;
  }
};

/// The delay-aware designs of one axis of `cfg` (LQIR-DG, LQIR, LQR), with the smallest
/// admissible R_d if `with_rd_min`.
inline DelayAxisDesign design_delay_axis(const RigConfig& cfg, int a, bool with_rd_min) {
  DelayAxisDesign out;
  const auto ua = static_cast<std::size_t>(a);
  const GameAxisWeights& gw = cfg.design.game[ua];
  const LqrAxisWeights& lw = cfg.design.lqr[ua];
  DelayAxis<double> ax;
  ax.inertia = cfg.rig.inertia(static_cast<Axis>(a));
  ax.tau = cfg.design.rotor_tau_s;
  ax.dt = cfg.loop.period_s;
  ax.delay = cfg.loop.period_s + cfg.design.sensor_latency_s;
  RiccatiProblem<double, Dyn, Dyn, Dyn> game, lqir, lqr;
  TorqueRow<double> row;
  const auto refuse = [&](RiccatiSolution<double, Dyn, Dyn, Dyn>& s) {
    s.status = Status::invalid_input;
    s.message.set("the delay-aware model cannot be built (rotor_tau_s = %g s, delay %g s at "
                  "period %g s; at most %d periods of delay)",
                  ax.tau, ax.delay, ax.dt, kMaxDelaySteps);
  };
  ax.integral = true;
  if (!delay_aware_problem(ax, gw.q.data(), gw.r, gw.rd, true, game, row) ||
      !delay_aware_problem(ax, gw.q.data(), gw.r, gw.rd, false, lqir, row)) {
    refuse(out.lqdg);
    refuse(out.lqir);
    refuse(out.lqr);
    return out;
  }
  ax.integral = false;
  TorqueRow<double> row_lqr;
  if (!delay_aware_problem(ax, lw.q.data(), lw.r, 1.0, false, lqr, row_lqr)) {
    refuse(out.lqr);
  } else {
    out.lqr = solve_discrete(lqr);
  }
  out.row = row;
  out.lqdg = solve_discrete(game);
  out.lqir = solve_discrete(lqir);
  if (with_rd_min) {
    const auto sc = min_disturbance_scale(game, TimeDomain::discrete);
    if (sc.status == Status::ok) out.rd_min = sc.s_min * gw.rd;
  }
  return out;
}

/// Designs every axis of `cfg` at its loop period. With `with_scale_min` the smallest
/// admissible R_d scale is found as well (about 20 extra solves per axis).
template <typename S>
RigDesign<S> design_rig(const RigConfig& cfg, bool with_scale_min = false) {
  RigDesign<S> out;
  out.dt = static_cast<S>(cfg.loop.period_s);
  const auto& d = cfg.design;
  out.model = d.model;
  out.loop_delay_s = cfg.loop.period_s + d.sensor_latency_s;
  if (d.model == DesignModel::delay_aware && d.augmentation == Augmentation::angle_integral) {
    for (int a = 0; a < kAxisCount; ++a)
      out.delay[static_cast<std::size_t>(a)] = design_delay_axis(cfg, a, with_scale_min);
  }
  for (int a = 0; a < kAxisCount; ++a) {
    const auto axis = static_cast<Axis>(a);
    const S inertia = static_cast<S>(cfg.rig.inertia(axis));
    const GameAxisWeights& gw = d.game[static_cast<std::size_t>(a)];
    out.rd_scale_min[static_cast<std::size_t>(a)] = std::numeric_limits<S>::quiet_NaN();
    if (d.augmentation == Augmentation::angle_integral) {
      const auto model = axis_game_model3<S>(inertia, gw);
      out.lqdg[a] = design_discrete(model, out.dt);
      out.lqir[a] = design_discrete(without_disturbance(model), out.dt);
      if (with_scale_min) {
        RiccatiProblem<S, 3, 1, 1> disc;
        if (discretize_problem(model, out.dt, disc)) {
          const auto sc = min_disturbance_scale(disc, TimeDomain::discrete);
          if (sc.status == Status::ok) out.rd_scale_min[static_cast<std::size_t>(a)] = sc.s_min;
        }
      }
    } else {
      // Solved only to report why it cannot be used; the fixed-size results carry the error.
      const auto model = axis_game_model<S>(inertia, d.augmentation, gw);
      const auto g = design_discrete(model, out.dt);
      const auto l = design_discrete(without_disturbance(model), out.dt);
      out.lqdg[a].status = g.ok() ? Status::invalid_input : g.status;
      out.lqdg[a].message = g.message;
      out.lqir[a].status = l.ok() ? Status::invalid_input : l.status;
      out.lqir[a].message = l.message;
      out.lqdg[a].K.setZero();  // no gain from a refused design, not even a stale one
      out.lqdg[a].Kd.setZero();
      out.lqir[a].K.setZero();
    }
    out.lqr[a] = design_discrete(axis_lqr_model<S>(inertia, d.lqr[static_cast<std::size_t>(a)]),
                                 out.dt);
  }
  return out;
}

}  // namespace lqdg
