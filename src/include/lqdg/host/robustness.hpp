// What the implemented loop guarantees: exact discrete H∞ norms, the LQIR-DG certificate and
// the stability margins at the plant input, per axis and controller (docs/robustness.md).
//
// H∞ norm of a stable discrete system G(z) = C (zI − A)^-1 B + D: the bilinear map
// z = (1 + s)/(1 − s) takes the unit circle onto the imaginary axis (θ = 2 atan ω) and keeps
// the norm, and the continuous norm is computed by the two-step algorithm of N. A. Bruinsma and
// M. Steinbuch, "A fast algorithm to compute the H∞-norm of a transfer function matrix",
// Systems & Control Letters 14 (1990) 287–293 — the level-set (Hamiltonian imaginary-axis
// eigenvalue) method of S. Boyd, V. Balakrishnan, P. Kabamba, "A bisection method for
// computing the H∞ norm of a transfer matrix and related problems", Math. Control Signals
// Systems 2 (1989) 207–219, with the bisection replaced by the midpoints of the level set's
// intervals (quadratic convergence). The lower bound it returns is a singular value actually
// attained at the peak frequency; the upper bound (1 + 2·tol) times it has no imaginary-axis
// eigenvalue. Stopped at tol = 1e-10, then the peak refined by golden-section search.
//
// Margins of the loop broken at the plant input (the return ratio L = −C(z) P(z), negative
// feedback, 1 + L the return difference): classical gain margins both ways (dB) at the
// phase crossovers, the phase margin (deg) at the gain crossovers, the delay margin (ms)
// = min PM/ω over the gain crossovers, and the symmetric disk margin α = 2 / ||S − T||∞
// (S = 1/(1 + L), T = L/(1 + L)) with its gain and phase ranges ±(2 + α)/(2 − α), ±2 atan(α/2)
// (P. Seiler, A. Packard, P. Gahinet, "An introduction to disk margins", IEEE Control Systems
// Magazine 40(5) (2020) 78–95). Crossovers are found on a dense grid and refined by bisection.
#pragma once

#include <Eigen/Dense>  // allowed: host library, design time only
#include <array>
#include <limits>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/control/loop.hpp"

namespace lqdg::host {

/// A discrete state-space system (dynamic size: host-side analysis only).
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;  // allowed: host-side analysis
};

struct HinfNorm {
  bool stable = false;                                     ///< false: the norm is infinite
  double value = std::numeric_limits<double>::infinity();  ///< the norm (lower bound, attained)
  double upper = std::numeric_limits<double>::infinity();  ///< proven upper bound
  double theta = 0.0;                                      ///< peak, rad per sample in [0, π]
  double freq_hz = 0.0;                                    ///< peak, θ / (2π dt)
  int iterations = 0;
  double spectral_radius = 0.0;  ///< max |eig(A)|
};

/// ||G||∞ of `g` (discrete, period dt) to 1e-10 relative (see the file comment).
[[nodiscard]] HinfNorm hinf_norm(const StateSpace& g, double dt);

/// σ_max(G(e^{jθ})).
[[nodiscard]] double sigma_max(const StateSpace& g, double theta);

struct LoopMargins {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  bool stable = false;          ///< the closed loop 1 + L is stable
  double gm_up_db = kInf;       ///< how much the loop gain may grow (dB); inf: no limit
  double gm_up_hz = 0.0;
  double gm_down_db = -kInf;    ///< how much it may shrink (dB, ≤ 0); -inf: no limit
  double gm_down_hz = 0.0;
  double pm_deg = kInf;         ///< smallest phase margin over the gain crossovers
  double pm_hz = 0.0;
  double delay_margin_ms = kInf;  ///< extra delay the loop tolerates
  double disk_alpha = 0.0;      ///< symmetric disk margin α
  double disk_gm_db = 0.0;      ///< ± this gain (dB) ...
  double disk_pm_deg = 0.0;     ///< ... together with ± this phase
  double disk_hz = 0.0;         ///< where ||S − T|| peaks
};

/// Margins of the SISO return ratio `l` (1 input, 1 output; period dt).
[[nodiscard]] LoopMargins loop_margins(const StateSpace& l, double dt);

/// The physical loop of one axis: inertia, rotor lag (0: ideal rotors) and whole loop delay
/// (0: none; else ≥ dt, one period of computation plus the sensor latency).
struct AxisLoopModel {
  double inertia = 0.0;
  double tau = 0.0;
  double delay = 0.0;
  double dt = 0.0;
};

/// The plant of one axis: inputs [u, d] (N m), outputs [rate, angle].
[[nodiscard]] StateSpace axis_plant(const AxisLoopModel& m);
/// The implemented controller of one axis (controller.hpp at a zero reference): inputs
/// [rate, angle], output u, states [z (integrating), T̂, h_1..h_m].
[[nodiscard]] StateSpace axis_controller(const AxisGains<double>& g, ControllerKind k);

/// What one controller on one axis guarantees on one loop model.
struct AxisRobustness {
  HinfNorm perf;    ///< d → z = [Q^½ x; R^½ u] (the game's Q, R; LQR: its own, no integrator)
  HinfNorm angle;   ///< d → angle (rad per N m)
  LoopMargins margins;
};

/// Analyses controller `k` with gains `g` on `model`; q, r weight the performance output.
[[nodiscard]] AxisRobustness analyse_axis(const AxisLoopModel& model, const AxisGains<double>& g,
                                          ControllerKind k, const std::array<double, 3>& q,
                                          double r);

/// The whole rig: per axis and controller, on the loop with the configuration's rotor lag
/// and delays ("real"), and on the model the gains were designed on ("design"; the same as
/// real for the delay-aware design) where the LQIR-DG certificate is checked.
struct RigRobustness {
  bool ok = false;  ///< the setup had gains
  std::array<std::array<AxisRobustness, 3>, kAxisCount> real{};
  std::array<std::array<AxisRobustness, 3>, kAxisCount> design{};
  std::array<double, kAxisCount> bound{};      ///< √R_d per axis
  std::array<bool, kAxisCount> certified{};    ///< LQIR-DG: ||d → z|| on the design loop ≤ √R_d
  AxisLoopModel real_model[kAxisCount]{};
  AxisLoopModel design_model[kAxisCount]{};
  [[nodiscard]] bool all_certified() const {
    return ok && certified[0] && certified[1] && certified[2];
  }
};

/// The controllers in the order of RigRobustness's inner arrays.
inline constexpr std::array<ControllerKind, 3> kAnalysedControllers{
    ControllerKind::lqdg, ControllerKind::lqir, ControllerKind::lqr};

/// Analyses `setup` (make_loop_setup of `cfg`) with the rotor lag `tau` and the sensor latency
/// `latency` of the real loop (cfg.design's by default: pass NaN).
[[nodiscard]] RigRobustness analyse_rig(const RigConfig& cfg, const LoopSetup<double>& setup,
                                        double tau = std::numeric_limits<double>::quiet_NaN(),
                                        double latency = std::numeric_limits<double>::quiet_NaN());

}  // namespace lqdg::host
