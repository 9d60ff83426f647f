// Per-axis attitude controller: LQIR-DG, LQIR or LQR, switched bumplessly at run time, with
// setpoint shaping and anti-windup. Math only: no I/O, no heap, no Eigen on this path (the
// gains were designed at start-up; loop_setup.hpp).
//
// State of one axis, as the gains were designed (axis_design.hpp):
//   e = [rate − rate_ref, angle − ref, z],   z = ∫(ref − angle) dt,   u = −k·e (N m).
// The reference `ref` is not the setpoint itself: it moves towards the (clamped) setpoint at
// most `rate_limit` per second, and that slew rate is fed forward as rate_ref. A step setpoint
// thus becomes a ramp the loop can follow, which keeps the integrator (and overshoot) quiet.
// On yaw the angles live on the circle: the setpoint is wrapped to [−π, π] and every angle
// difference is taken the short way round.
//
// The integrator advances with the row of the design's exact ZOH model,
//   z+ = z + i_rate·e_rate + i_angle·e_angle      (i_rate = −dt²/2, i_angle = −dt),
// i.e. the exact integral of the angle error over the period for the rate at its start. The
// model's row also has a torque term, −dt³/(6I)·u, the angle the commanded torque adds within
// the period; it is left out on purpose. Under a constant disturbance the torque cancels it in
// steady state and the plant does not move, so that term would make the integrator settle on
// a wrong angle (dt²·u/(6I): 2.3 µrad for 0.1 N m on roll). Leaving it out changes the
// designed loop by O(dt³) and makes the steady-state error exactly zero.
// Anti-windup: z does not move in the direction that would push the torque further into a
// saturation the mixer reported for this axis, and |k_z·z| is clamped to `integral_limit`.
//
// Bumpless switch: when the selected controller changes, the incoming one takes over the torque
// the old one would have commanded at that very step. An integrating target (lqdg, lqir) gets
// the integrator value that produces it (back-calculation); whatever the integrator bound
// does not allow, and the whole difference for lqr (no integrator), becomes a torque offset
// that decays with time constant control.bumpless_tau_s. "none" commands zero torque at once.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"

namespace lqdg {

/// Gain entries per controller: [e_rate, e_angle, z, T̂, h_1 .. h_8] (delay_model.hpp).
inline constexpr int kAxisGainCount = 12;
inline constexpr int kMaxHistory = kAxisGainCount - 4;

/// Gains of one axis for the three controllers, and the rows of the design model the
/// controller propagates (the integrator; with the delay-aware design, the torque estimate).
/// Layout of each gain: [e_rate, e_angle, z, T̂, h_1, ..., h_m]; the double-integrator design
/// has zeros past e_angle (lqr) or z (lqdg, lqir) and no history (torque.steps = 0).
template <typename S>
struct AxisGains {
  std::array<S, kAxisGainCount> lqdg{};  ///< LQIR-DG game gain
  std::array<S, kAxisGainCount> lqir{};  ///< LQR gain on the same state
  std::array<S, kAxisGainCount> lqr{};   ///< LQR baseline (no integrator: entry 2 is 0)
  S i_rate = S(0);          ///< ∂z+/∂e_rate
  S i_angle = S(0);         ///< ∂z+/∂e_angle
  int history = 0;          ///< m: commands remembered (0: double-integrator design)
  S torque_a = S(0);        ///< T̂+ = torque_a T̂ + torque_recent u_{k−m+1} + torque_old u_{k−m}
  S torque_recent = S(0);
  S torque_old = S(0);
  constexpr bool operator==(const AxisGains&) const = default;
};

/// Setpoint shaping and bounds of one axis, in SI units.
template <typename S>
struct AxisLimits {
  S angle_limit = S(0);     ///< |setpoint| clamp, rad (≥ π on a wrapping axis: any angle)
  S rate_limit = S(0);      ///< slew rate of the reference, rad/s
  S integral_limit = S(0);  ///< bound of |k_z·z|, N m
  bool wraps = false;       ///< yaw: angles on the circle
  constexpr bool operator==(const AxisLimits&) const = default;
};

/// x wrapped to [−π, π] for |x| ≤ 3π (differences of two wrapped angles); constant time.
template <typename S>
[[nodiscard]] constexpr S wrap_near(S x) {
  constexpr S pi = static_cast<S>(kPi), two_pi = static_cast<S>(2 * kPi);
  if (x > pi) return x - two_pi;
  if (x < -pi) return x + two_pi;
  return x;
}

/// Any finite x wrapped to [−π, π].
template <typename S>
[[nodiscard]] S wrap_pi(S x) {
  return std::remainder(x, static_cast<S>(2 * kPi));
}

[[nodiscard]] constexpr bool integrates(ControllerKind k) {
  return k == ControllerKind::lqdg || k == ControllerKind::lqir;
}

template <typename S>
class AxisController {
 public:
  AxisController() = default;
  AxisController(const AxisGains<S>& gains, const AxisLimits<S>& limits, S dt,
                 S bumpless_tau_s, ControllerKind initial)
      : gains_(gains), limits_(limits), max_step_(limits.rate_limit * dt), inv_dt_(S(1) / dt),
        offset_decay_(std::exp(-dt / bumpless_tau_s)), active_(initial) {}

  /// Starts controller `kind` from rest at the measured angle: reference there, integrator
  /// and offset zero.
  void reset(S angle, ControllerKind kind) {
    active_ = kind;
    ref_ = limits_.wraps ? wrap_pi(angle) : angle;
    ref_next_ = ref_;
    rate_ref_ = S(0);
    z_ = S(0);
    offset_ = S(0);
    e_rate_ = S(0);
    e_angle_ = S(0);
    torque_hat_ = S(0);
    history_ = {};
    u_last_ = S(0);
  }

  /// One control step: shapes the reference towards `setpoint`, switches to `kind`
  /// bumplessly if it changed, and returns the demanded torque (N m). A non-finite setpoint
  /// holds the current reference. Call integrate() once the mixer has allocated the torque.
  S update(ControllerKind kind, S setpoint, S angle, S rate) {
    S target = std::isfinite(setpoint) ? setpoint : ref_;
    if (limits_.wraps) target = wrap_pi(target);
    target = std::clamp(target, -limits_.angle_limit, limits_.angle_limit);
    const S delta = limits_.wraps ? wrap_near(target - ref_) : target - ref_;
    const S step = std::clamp(delta, -max_step_, max_step_);
    rate_ref_ = step * inv_dt_;
    e_rate_ = rate - rate_ref_;
    e_angle_ = limits_.wraps ? wrap_near(angle - ref_) : angle - ref_;
    ref_next_ = limits_.wraps ? wrap_near(ref_ + step) : ref_ + step;

    if (kind != active_) switch_to(kind, law(active_) + offset_);
    u_last_ = law(active_) + offset_;
    return u_last_;
  }

  /// Ends the step, once the mixer has allocated the torque: advances the integrator unless
  /// that would deepen a saturation the mixer reported for this axis, clamps it, decays the
  /// switch offset, and moves the reference on. With the delay-aware design it also advances
  /// the torque estimate and the command history with `allocated` (N m, the torque the mixer
  /// gave this axis; NaN: the demand update() returned).
  void integrate(bool saturated_positive, bool saturated_negative,
                 S allocated = std::numeric_limits<S>::quiet_NaN()) {
    const int m = gains_.history;
    if (m > 0) {
      const S u = std::isfinite(allocated) ? allocated : u_last_;
      const auto um = static_cast<std::size_t>(m);
      const S recent = m >= 2 ? history_[um - 2] : u;
      torque_hat_ = gains_.torque_a * torque_hat_ + gains_.torque_recent * recent +
                    gains_.torque_old * history_[um - 1];
      for (std::size_t i = um - 1; i > 0; --i) history_[i] = history_[i - 1];
      history_[0] = u;
    }
    if (integrates(active_)) {
      const S kz = gain_z(active_);
      const S dz = gains_.i_rate * e_rate_ + gains_.i_angle * e_angle_;
      const S du = -kz * dz;  // the torque change this dz would cause
      const bool blocked = (saturated_positive && du > S(0)) || (saturated_negative && du < S(0));
      if (!blocked) z_ += dz;
      const S zmax = z_limit(active_);
      z_ = std::clamp(z_, -zmax, zmax);
    }
    offset_ *= offset_decay_;
    ref_ = ref_next_;
  }

  [[nodiscard]] ControllerKind active() const { return active_; }
  [[nodiscard]] S reference() const { return ref_; }
  [[nodiscard]] S rate_reference() const { return rate_ref_; }
  [[nodiscard]] S integrator() const { return z_; }
  [[nodiscard]] S offset() const { return offset_; }
  [[nodiscard]] S error_angle() const { return e_angle_; }
  [[nodiscard]] S error_rate() const { return e_rate_; }
  [[nodiscard]] const AxisGains<S>& gains() const { return gains_; }
  /// The applied-torque estimate T̂ (N m; 0 without the delay-aware design).
  [[nodiscard]] S torque_estimate() const { return torque_hat_; }
  /// u_{k−i} for i = 1 .. history (N m).
  [[nodiscard]] S past_command(int i) const { return history_[static_cast<std::size_t>(i - 1)]; }

  /// Largest |z| the integrator bound allows for controller `k` (0 if it has no integrator).
  [[nodiscard]] S z_limit(ControllerKind k) const {
    const S kz = std::abs(gain_z(k));
    return kz > S(0) ? limits_.integral_limit / kz : S(0);
  }

 private:
  [[nodiscard]] S gain_z(ControllerKind k) const {
    return k == ControllerKind::lqdg ? gains_.lqdg[2]
                                     : (k == ControllerKind::lqir ? gains_.lqir[2] : S(0));
  }
  /// Every term of the law but the integrator's: the errors, and with the delay-aware design
  /// the torque estimate and the command history (shared by the three controllers).
  [[nodiscard]] S proportional(ControllerKind k) const {
    const std::array<S, kAxisGainCount>* g = nullptr;
    switch (k) {
      case ControllerKind::lqdg:
        g = &gains_.lqdg;
        break;
      case ControllerKind::lqir:
        g = &gains_.lqir;
        break;
      case ControllerKind::lqr:
        g = &gains_.lqr;
        break;
      case ControllerKind::none:
        return S(0);
    }
    if (g == nullptr) return S(0);
    const std::array<S, kAxisGainCount>& k_ = *g;
    S u = -(k_[0] * e_rate_ + k_[1] * e_angle_);
    const int m = gains_.history;
    if (m > 0) {
      u -= k_[3] * torque_hat_;
      for (std::size_t i = 0; i < static_cast<std::size_t>(m); ++i) u -= k_[4 + i] * history_[i];
    }
    return u;
  }
  [[nodiscard]] S law(ControllerKind k) const { return proportional(k) - gain_z(k) * z_; }

  void switch_to(ControllerKind k, S u_old) {
    active_ = k;
    z_ = S(0);
    offset_ = S(0);
    if (k == ControllerKind::none) return;
    const S base = proportional(k);
    const S kz = gain_z(k);
    if (kz != S(0)) {
      const S zmax = z_limit(k);
      z_ = std::clamp((base - u_old) / kz, -zmax, zmax);
    }
    offset_ = u_old - law(k);
  }

  AxisGains<S> gains_{};
  AxisLimits<S> limits_{};
  S max_step_ = S(0);
  S inv_dt_ = S(0);
  S offset_decay_ = S(0);
  ControllerKind active_ = ControllerKind::lqdg;
  S ref_ = S(0), ref_next_ = S(0), rate_ref_ = S(0);
  S z_ = S(0), offset_ = S(0);
  S e_rate_ = S(0), e_angle_ = S(0);
  S torque_hat_ = S(0);                    ///< T̂, the applied-torque estimate
  std::array<S, kMaxHistory> history_{};   ///< h_1 = u_{k−1}, ..., h_m = u_{k−m}
  S u_last_ = S(0);                        ///< this step's demand (for integrate())
};

}  // namespace lqdg
