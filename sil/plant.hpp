// The simulated 3-DoF gimbal rig: nonlinear rigid-body dynamics for the SIL executable.
//
// State: ZYX Euler angles (roll φ, pitch θ, yaw ψ; R = Rz(ψ)·Ry(θ)·Rx(φ), body → inertial, as
// in dronecan/ahrs.hpp), body rates (p, q, r) and the four rotor speeds Ω1..Ω4 (rad/s, >= 0;
// rotor i is index i−1, as in mixer.hpp).
//
// Dynamics (Euler's equations with the diagonal inertia and the rotors' gyroscopic term, the
// corrected form of docs/references.md §4 Equations of motion):
//   p' = ((Iyy − Izz) q r − I_rotor q Ω_r + τ_roll)  / Ixx
//   q' = ((Izz − Ixx) p r + I_rotor p Ω_r + τ_pitch) / Iyy
//   r' = ((Ixx − Iyy) p q                 + τ_yaw)   / Izz,     Ω_r = −Ω1 + Ω2 − Ω3 + Ω4
// with τ = u (rotors) + disturbance + bearing friction, and the rotor torques exactly the
// mixer's convention (torques_from_speeds):
//   u_roll = b L (Ω2² − Ω4²),  u_pitch = b L (Ω1² − Ω3²),  u_yaw = d (Ω1² − Ω2² + Ω3² − Ω4²).
//
// Rotor spin convention (kRotorSpin): rotors 2 and 4 spin positively (right-handed) about the
// body +z axis, rotors 1 and 3 negatively; with the FRD body frame (z down) that is rotors 2, 4
// clockwise and 1, 3 counter-clockwise seen from above. The rotors' angular momentum is then
// h = I_rotor Ω_r e_z with Ω_r = Σ s_i Ω_i = −Ω1 + Ω2 − Ω3 + Ω4, and ω × h = (q h, −p h, 0)
// gives the gyroscopic terms above. Each motor drives its rotor against the air drag d Ω_i²
// in its spin direction; the reaction on the body is −s_i d Ω_i² about z, so rotors 1 and 3
// give +d Ω² of yaw torque and 2 and 4 give −d Ω²: the mixer's u_yaw.
// Optional (PlantParams::rotor_reaction, off by default because the paper's model omits it):
// the reaction of the motor torque that accelerates the rotors, −I_rotor Ω_r' about body z.
// With it, body + rotor angular momentum is conserved while the rotors change speed (b = d = 0).
//
// Optional (PlantParams::cg_offset_m, 0 by default: the paper's rig is balanced): the centre of
// gravity a distance h below the gimbal centre along body +z (FRD: down), so gravity pulls it
// back like a pendulum: τ_cg = m g h (−sinφ cosθ, −sinθ, 0) in the body frame (r × F with
// r = h e_z and F = m g Rᵀ e_z). m is PlantParams::mass_kg.
//
// Kinematics (ZYX): φ' = p + (q sinφ + r cosφ) tanθ, θ' = q cosφ − r sinφ,
// ψ' = (q sinφ + r cosφ)/cosθ. They are singular at θ = ±90°, which the rig's gimbal cannot
// reach. cosθ is replaced by ±max(|cosθ|, min_cos_pitch) (sign kept), so the derivatives stay
// bounded (|φ'|, |ψ'| <= |ω|/min_cos_pitch + |ω|) and the state never becomes NaN; inside that
// band (|θ| > 89.94° by default) the roll/yaw split of the attitude is wrong, the body rates
// and the energy are not affected. The angles are not wrapped (ψ keeps counting turns).
//
// Rotor speed: a first-order lag toward the commanded speed clamped to [0, omega_max] (a NaN
// command counts as 0), Ω_i' = (Ω_cmd,i − Ω_i)/rotor_tau_s; rotor_tau_s <= 0 means ideal rotors
// (Ω = command from the start of the call). The lag is linear and decoupled from the body, so it
// is integrated exactly (Ω(t) = c + (Ω0 − c) e^(−t/τ)), and the body is integrated with
// classical RK4 using those exact rotor speeds at the stage times. The right-hand side needs
// sin and cos of roll and pitch at every stage: sin_cos (sin_cos.hpp: polynomials inside
// ±45°, libm beyond) gives them at a substep's start, angle addition with short Taylor series
// of the stage's small angle increment at the other three stages (Attitude::shifted, within
// 2.5 ulp of the exact values; sin_cos again for an increment above 0.01 rad).
//
// Bearing friction per body axis (default 0): −c_v ω − c_c tanh(ω/ε), smooth in ω; ε =
// coulomb_eps_rad_s. It acts on the body rates p, q, r (the gimbal joint rates equal them near
// level; an approximation at large angles).
//
// step(dt, ...) advances dt in `substeps` RK4 steps with the rotor command and the disturbance
// held (zero-order hold, like the real loop). Deterministic, no heap, no exceptions.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg/control/mixer.hpp"
#include "sil/sin_cos.hpp"

namespace lqdg::sil {

using Vec3 = std::array<double, 3>;
using Vec4 = std::array<double, 4>;
using Mat3 = std::array<std::array<double, 3>, 3>;  ///< row-major, m[row][col]

/// Spin direction of rotors 1..4 about body +z (see the file comment).
inline constexpr std::array<double, kRotorCount> kRotorSpin{-1.0, 1.0, -1.0, 1.0};
inline constexpr double kGravity = 9.80665;  ///< m/s², standard gravity

struct PlantParams {
  RigParams rig{};                                  ///< inertias, b, d, arm length, Ω_mean
  double rotor_tau_s = 0.02;                        ///< rotor lag time constant; <= 0: ideal
  double omega_max = 6000.0 * kRadPerSPerRpm;        ///< rotor speed limit, rad/s
  Vec3 viscous_nms_per_rad{};                       ///< bearing viscous friction per axis
  Vec3 coulomb_nm{};                                ///< bearing Coulomb torque per axis
  double coulomb_eps_rad_s = 0.01;                  ///< tanh smoothing rate (> 0)
  int substeps = 4;                                 ///< RK4 steps per step() call (>= 1)
  double min_cos_pitch = 1e-3;                      ///< kinematics clamp (see file comment)
  bool rotor_reaction = false;                      ///< add −I_rotor Ω_r' to the yaw torque
  double cg_offset_m = 0.0;                         ///< CG below the gimbal centre (m); 0: none
  double mass_kg = 0.0;                             ///< the mass the pendulum torque acts on

  /// The rig of `cfg` with the defaults above; omega_max = esc.full_scale_rpm (the speed the
  /// ESC reaches at full command, 6000 rpm by default).
  [[nodiscard]] static PlantParams from_config(const RigConfig& cfg) {
    PlantParams p;
    p.rig = cfg.rig;
    p.omega_max = cfg.esc.full_scale_rpm * kRadPerSPerRpm;
    return p;
  }
  [[nodiscard]] double omega_mean() const { return rig.omega_mean_rpm * kRadPerSPerRpm; }
  /// The mass the rotors carry at Ω_mean, 4 b Ω_mean² / g (the rig's own mass is not in the
  /// configuration): the default of mass_kg for the pendulum torque.
  [[nodiscard]] double hover_mass_kg() const {
    return 4.0 * rig.thrust_coeff * omega_mean() * omega_mean() / kGravity;
  }
  [[nodiscard]] Vec3 inertia() const { return {rig.ixx, rig.iyy, rig.izz}; }
};

struct PlantState {
  Vec3 euler{};  ///< roll φ, pitch θ, yaw ψ (rad)
  Vec3 rate{};   ///< body rates p, q, r (rad/s)
  Vec4 omega{};  ///< rotor speeds Ω1..Ω4 (rad/s)
};

/// Time derivative of the rigid-body part of the state.
struct BodyDerivative {
  Vec3 euler_dot{};
  Vec3 rate_dot{};
};

/// R = Rz(ψ) Ry(θ) Rx(φ): body → inertial.
[[nodiscard]] inline Mat3 rotation_matrix(const Vec3& euler) {
  const double sf = std::sin(euler[0]), cf = std::cos(euler[0]);
  const double st = std::sin(euler[1]), ct = std::cos(euler[1]);
  const double sp = std::sin(euler[2]), cp = std::cos(euler[2]);
  return {{{ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp},
           {ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp},
           {-st, sf * ct, cf * ct}}};
}

/// Unit quaternion (x, y, z, w) of the same rotation (Hamilton, q = q_z(ψ) q_y(θ) q_x(φ)), the
/// order of uavcan.equipment.ahrs.Solution.orientation_xyzw; w >= 0 is not enforced.
[[nodiscard]] inline Vec4 quaternion_xyzw(const Vec3& euler) {
  double sf = 0.0, cf = 0.0, st = 0.0, ct = 0.0, sp = 0.0, cp = 0.0;
  sin_cos(0.5 * euler[0], sf, cf);
  sin_cos(0.5 * euler[1], st, ct);
  sin_cos(0.5 * euler[2], sp, cp);
  return {sf * ct * cp - cf * st * sp, cf * st * cp + sf * ct * sp, cf * ct * sp - sf * st * cp,
          cf * ct * cp + sf * st * sp};
}

[[nodiscard]] inline Vec3 mat_vec(const Mat3& m, const Vec3& v) {
  return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
          m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
          m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
}

class Plant {
 public:
  explicit Plant(const PlantParams& params = {}, const PlantState& initial = {})
      : p_(params), s_(initial), coef_(Coefficients::of(params)) {
    clamp_rotors();
  }

  /// Advances `dt` seconds (no-op unless dt > 0 and finite) in params().substeps RK4 steps,
  /// with the rotor command (rad/s, clamped to [0, omega_max]) and the disturbance torque
  /// (N m per axis roll, pitch, yaw; must be finite) held constant.
  void step(double dt, const Vec4& omega_cmd, const Vec3& disturbance_nm) {
    if (!(dt > 0.0) || !std::isfinite(dt)) return;
    const int n = std::max(1, p_.substeps);
    const double h = dt / static_cast<double>(n);
    const Vec4 c = clamped_command(omega_cmd);
    if (!(p_.rotor_tau_s > 0.0)) s_.omega = c;  // ideal rotors
    // e^(-t/τ) at the stage times 0, h/2, h: the same for every substep, and for every call
    // with the same h (τ is fixed at construction). The SIL's pieces come in two lengths as a
    // rule (the period split at the AHRS delivery), so the last two are kept, each with its h.
    const bool lag = p_.rotor_tau_s > 0.0;
    double e_half = 0.0, e_full = 0.0;
    if (lag) {
      const RotorDecay& d = rotor_decay(h);
      e_half = d.e_half;
      e_full = d.e_full;
    }
    for (int k = 0; k < n; ++k) {
      const Vec4 w0 = s_.omega;
      Vec4 wa{}, wa_dot{}, wb{}, wb_dot{}, wc{}, wc_dot{};
      rotor_at(w0, c, 1.0, wa, wa_dot);
      rotor_at(w0, c, e_half, wb, wb_dot);
      rotor_at(w0, c, e_full, wc, wc_dot);
      // the rotors' torques at the three stage times (stages 2 and 3 share the middle one)
      const RotorTerms ta = rotor_terms(wa, wa_dot), tb = rotor_terms(wb, wb_dot),
                       tc = rotor_terms(wc, wc_dot);
      const Vec3 e0 = s_.euler, r0 = s_.rate;
      // sin/cos of roll and pitch: from sin_cos at the substep's start, by angle addition at
      // the other three stages (Attitude::shifted)
      const Attitude t0 = Attitude::at(e0);
      const BodyDerivative k1 = body_derivative(t0, r0, ta, disturbance_nm);
      const BodyDerivative k2 = body_derivative(t0.shifted(e0, k1.euler_dot, 0.5 * h),
                                                add(r0, k1.rate_dot, 0.5 * h), tb, disturbance_nm);
      const BodyDerivative k3 = body_derivative(t0.shifted(e0, k2.euler_dot, 0.5 * h),
                                                add(r0, k2.rate_dot, 0.5 * h), tb, disturbance_nm);
      const BodyDerivative k4 = body_derivative(t0.shifted(e0, k3.euler_dot, h),
                                                add(r0, k3.rate_dot, h), tc, disturbance_nm);
      for (std::size_t i = 0; i < 3; ++i) {
        s_.euler[i] = e0[i] + h / 6.0 *
                                  (k1.euler_dot[i] + 2.0 * k2.euler_dot[i] +
                                   2.0 * k3.euler_dot[i] + k4.euler_dot[i]);
        s_.rate[i] = r0[i] + h / 6.0 *
                                 (k1.rate_dot[i] + 2.0 * k2.rate_dot[i] + 2.0 * k3.rate_dot[i] +
                                  k4.rate_dot[i]);
      }
      s_.omega = wc;
      clamp_rotors();
    }
    time_s_ += dt;
  }

  [[nodiscard]] const PlantState& state() const { return s_; }
  /// Replaces the state (rotor speeds clamped to [0, omega_max]); time is kept.
  void set_state(const PlantState& s) {
    s_ = s;
    clamp_rotors();
  }
  [[nodiscard]] const PlantParams& params() const { return p_; }
  /// RK4 steps per step() call from now on (>= 1).
  void set_substeps(int n) { p_.substeps = std::max(1, n); }
  /// Sum of the dt of every step() (s).
  [[nodiscard]] double time() const { return time_s_; }
  void set_time(double t) { time_s_ = t; }

  // ---- The model, exposed for tests and linearization ----------------------------------

  /// Rotor torques (roll, pitch, yaw), N m: the mixer's torques_from_speeds.
  [[nodiscard]] Vec3 rotor_torques(const Vec4& w) const {
    const double s1 = w[0] * w[0], s2 = w[1] * w[1], s3 = w[2] * w[2], s4 = w[3] * w[3];
    const double lever = p_.rig.thrust_coeff * p_.rig.arm_length;
    // Yaw: the reaction −s_i d Ω_i² of every rotor (kRotorSpin).
    double yaw = 0.0;
    for (std::size_t i = 0; i < 4; ++i) yaw -= kRotorSpin[i] * p_.rig.drag_coeff * w[i] * w[i];
    return {lever * (s2 - s4), lever * (s1 - s3), yaw};
  }

  /// Ω_r = Σ s_i Ω_i = −Ω1 + Ω2 − Ω3 + Ω4 (rad/s).
  [[nodiscard]] static double gyro_speed(const Vec4& w) {
    double g = 0.0;
    for (std::size_t i = 0; i < 4; ++i) g += kRotorSpin[i] * w[i];
    return g;
  }

  /// Bearing friction torque at body rates `rate` (N m).
  [[nodiscard]] Vec3 friction_torque(const Vec3& rate) const {
    const double eps = std::max(p_.coulomb_eps_rad_s, 1e-12);
    Vec3 f{};
    for (std::size_t i = 0; i < 3; ++i) {
      f[i] = -p_.viscous_nms_per_rad[i] * rate[i];
      if (p_.coulomb_nm[i] != 0.0) f[i] -= p_.coulomb_nm[i] * std::tanh(rate[i] / eps);
    }
    return f;
  }

  /// What the rotors at speeds `w`, changing at `w_dot`, put into the body's equations: their
  /// torques, the gyroscopic momentum I_rotor Ω_r and (rotor_reaction) −I_rotor Ω_r'.
  struct RotorTerms {
    Vec3 u{};
    double h = 0.0;
    double yaw_reaction = 0.0;
  };
  [[nodiscard]] RotorTerms rotor_terms(const Vec4& w, const Vec4& w_dot) const {
    RotorTerms t;
    t.u = rotor_torques(w);
    t.h = p_.rig.i_rotor * gyro_speed(w);
    if (p_.rotor_reaction) t.yaw_reaction = -p_.rig.i_rotor * gyro_speed(w_dot);
    return t;
  }

  /// Rigid-body derivative at attitude `euler`, rates `rate`, rotor speeds `w` changing at
  /// `w_dot` (used only with rotor_reaction), external torque `disturbance_nm`.
  [[nodiscard]] BodyDerivative body_derivative(const Vec3& euler, const Vec3& rate, const Vec4& w,
                                               const Vec4& w_dot,
                                               const Vec3& disturbance_nm) const {
    return body_derivative(euler, rate, rotor_terms(w, w_dot), disturbance_nm);
  }
  /// The same with the rotors' terms computed.
  [[nodiscard]] BodyDerivative body_derivative(const Vec3& euler, const Vec3& rate,
                                               const RotorTerms& rt,
                                               const Vec3& disturbance_nm) const {
    return body_derivative(Attitude::at(euler), rate, rt, disturbance_nm);
  }

  /// What the right-hand side needs of the attitude: sin and cos of roll and pitch (yaw does
  /// not enter the dynamics).
  struct Attitude {
    double sf = 0.0, cf = 1.0, st = 0.0, ct = 1.0;

    [[nodiscard]] static Attitude at(const Vec3& euler) {
      Attitude a;
      sin_cos(euler[0], a.sf, a.cf);
      sin_cos(euler[1], a.st, a.ct);
      return a;
    }
    /// The attitude at euler + k·rate, where *this is the attitude at `euler`: by angle
    /// addition, sin(a + δ) = sin a cos δ + cos a sin δ and cos(a + δ) = cos a cos δ −
    /// sin a sin δ, with sin δ and cos δ from their Taylor polynomials for |δ| <= kMaxStep
    /// (truncation below 3e-22 relative: under a unit roundoff), else from at() at the sum.
    /// An RK4 stage moves the angles by a fraction of a substep's rotation (about 1e-4 rad at
    /// the SIL's 0.5 ms substeps), so three stages out of four need no sin/cos of their own;
    /// the result differs from sin/cos at the rounded sum by about an ulp.
    [[nodiscard]] [[gnu::always_inline]] Attitude shifted(const Vec3& euler, const Vec3& rate,
                                                          double k) const {
      const double df = k * rate[0], dt = k * rate[1];
      if (!(std::abs(df) <= kMaxStep && std::abs(dt) <= kMaxStep)) {
        return at({euler[0] + df, euler[1] + dt, euler[2]});
      }
      double sdf = 0.0, cdf = 0.0, sdt = 0.0, cdt = 0.0;
      small_sincos(df, sdf, cdf);
      small_sincos(dt, sdt, cdt);
      return {sf * cdf + cf * sdf, cf * cdf - sf * sdf, st * cdt + ct * sdt, ct * cdt - st * sdt};
    }

    static constexpr double kMaxStep = 0.01;  ///< rad: |δ| up to which the polynomials serve
    /// sin δ to δ⁷ and cos δ to δ⁸ (Horner): the next terms, δ⁹/9! and δ¹⁰/10!, are below
    /// 2.8e-24 and 2.8e-27 at |δ| = 0.01.
    [[gnu::always_inline]] static void small_sincos(double d, double& s, double& c) {
      const double d2 = d * d;
      s = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
      c = 1.0 - d2 * 0.5 *
                    (1.0 - d2 * (1.0 / 12.0) *
                               (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
    }
  };

  /// The right-hand side at a given attitude's sines and cosines (inlined into step(): its 16
  /// calls per control step then keep their arrays in registers).
  [[nodiscard]] [[gnu::always_inline]] BodyDerivative body_derivative(
      const Attitude& att, const Vec3& rate, const RotorTerms& rt,
      const Vec3& disturbance_nm) const {
    const Vec3& u = rt.u;
    const Vec3 fr = coef_.friction ? friction_torque(rate) : Vec3{};  // adding +0 is exact
    const double h = rt.h;
    const double yaw_reaction = rt.yaw_reaction;
    const double pr = rate[0], qr = rate[1], rr = rate[2];
    const double sf = att.sf, cf = att.cf, st = att.st, ct_raw = att.ct;
    const Coefficients& c = coef_;
    BodyDerivative d;
    d.rate_dot[0] = (c.jx * qr * rr - qr * h + u[0] + fr[0] + disturbance_nm[0]) * c.inv_i[0];
    d.rate_dot[1] = (c.jy * pr * rr + pr * h + u[1] + fr[1] + disturbance_nm[1]) * c.inv_i[1];
    d.rate_dot[2] =
        (c.jz * pr * qr + u[2] + yaw_reaction + fr[2] + disturbance_nm[2]) * c.inv_i[2];
    if (c.mgh != 0.0) {  // the pendulum torque (file comment)
      d.rate_dot[0] -= c.mgh * sf * ct_raw * c.inv_i[0];
      d.rate_dot[1] -= c.mgh * st * c.inv_i[1];
    }
    const double ct = std::copysign(std::max(std::abs(ct_raw), p_.min_cos_pitch), ct_raw);
    const double a_ct = (qr * sf + rr * cf) / ct;
    d.euler_dot[0] = pr + a_ct * st;
    d.euler_dot[1] = qr * cf - rr * sf;
    d.euler_dot[2] = a_ct;
    return d;
  }

  /// The full right-hand side: d/dt of every state entry (rotor speeds included) for the rotor
  /// command `omega_cmd` and the disturbance `disturbance_nm`. With ideal rotors the rotor
  /// derivative is 0 (step() sets Ω to the command).
  [[nodiscard]] PlantState derivative(const PlantState& s, const Vec4& omega_cmd,
                                      const Vec3& disturbance_nm) const {
    const Vec4 c = clamped_command(omega_cmd);
    PlantState d;
    if (p_.rotor_tau_s > 0.0) {
      for (std::size_t i = 0; i < 4; ++i) d.omega[i] = (c[i] - s.omega[i]) / p_.rotor_tau_s;
    }
    const BodyDerivative b = body_derivative(s.euler, s.rate, s.omega, d.omega, disturbance_nm);
    d.euler = b.euler_dot;
    d.rate = b.rate_dot;
    return d;
  }

  // ---- Invariants, for tests -----------------------------------------------------------

  /// Body kinetic energy ½ ωᵀ I ω (J); the rotors' own spin energy is not included.
  [[nodiscard]] double kinetic_energy() const {
    const Vec3& w = s_.rate;
    return 0.5 * (p_.rig.ixx * w[0] * w[0] + p_.rig.iyy * w[1] * w[1] + p_.rig.izz * w[2] * w[2]);
  }
  /// Angular momentum in the body frame: I ω + I_rotor Ω_r e_z (N m s).
  [[nodiscard]] Vec3 angular_momentum_body() const {
    const Vec3& w = s_.rate;
    return {p_.rig.ixx * w[0], p_.rig.iyy * w[1],
            p_.rig.izz * w[2] + p_.rig.i_rotor * gyro_speed(s_.omega)};
  }
  /// Total angular momentum in the inertial frame: R(φ, θ, ψ) (I ω + I_rotor Ω_r e_z).
  [[nodiscard]] Vec3 angular_momentum_inertial() const {
    return mat_vec(rotation_matrix(s_.euler), angular_momentum_body());
  }
  [[nodiscard]] Mat3 rotation() const { return rotation_matrix(s_.euler); }
  [[nodiscard]] Vec4 quaternion() const { return quaternion_xyzw(s_.euler); }

 private:
  [[nodiscard]] Vec4 clamped_command(const Vec4& cmd) const {
    Vec4 c{};
    for (std::size_t i = 0; i < 4; ++i) {
      c[i] = std::isnan(cmd[i]) ? 0.0 : std::clamp(cmd[i], 0.0, p_.omega_max);
    }
    return c;
  }
  void clamp_rotors() {
    for (double& w : s_.omega) w = std::isnan(w) ? 0.0 : std::clamp(w, 0.0, p_.omega_max);
  }
  /// Exact rotor speed and (with rotor_reaction; `w_dot` is left as it is without) its
  /// derivative at the time t into a substep that started at `w0`, given e = e^(-t/τ).
  void rotor_at(const Vec4& w0, const Vec4& c, double e, Vec4& w, Vec4& w_dot) const {
    if (!(p_.rotor_tau_s > 0.0)) {
      w = c;
      w_dot = Vec4{};
      return;
    }
    for (std::size_t i = 0; i < 4; ++i) w[i] = c[i] + (w0[i] - c[i]) * e;
    // Ω' enters the body only through the reaction torque: without it, no divisions for it
    if (!p_.rotor_reaction) return;
    for (std::size_t i = 0; i < 4; ++i) w_dot[i] = (c[i] - w0[i]) * e / p_.rotor_tau_s;
  }
  static Vec3 add(const Vec3& a, const Vec3& b, double k) {
    return {a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]};
  }

  PlantParams p_;
  PlantState s_;
  double time_s_ = 0.0;
  /// step()'s e^(-h/2τ) and e^(-h/τ) for the substep h they were computed with (NaN: none
  /// yet). τ is the parameters', which do not change after construction.
  struct RotorDecay {
    double h = std::numeric_limits<double>::quiet_NaN();
    double e_half = 0.0, e_full = 0.0;
  };
  /// The decay for substep h: one of the two kept, else computed into the older slot.
  const RotorDecay& rotor_decay(double h) {
    for (const RotorDecay& d : decay_) {
      if (d.h == h) return d;
    }
    RotorDecay& d = decay_[decay_next_];
    decay_next_ ^= 1U;
    d.h = h;
    d.e_half = std::exp(-0.5 * h / p_.rotor_tau_s);
    d.e_full = std::exp(-h / p_.rotor_tau_s);
    return d;
  }
  std::array<RotorDecay, 2> decay_{};
  std::size_t decay_next_ = 0;
  /// The right-hand side's constants, computed once from the parameters (which do not change
  /// after construction but for the substep count): Euler's inertia differences, the inverse
  /// inertias (a product instead of a division per rate and stage), the pendulum's m g h and
  /// whether there is any bearing friction (else its terms are skipped).
  struct Coefficients {
    double jx = 0.0, jy = 0.0, jz = 0.0;  ///< Iyy − Izz, Izz − Ixx, Ixx − Iyy
    Vec3 inv_i{};                         ///< 1/Ixx, 1/Iyy, 1/Izz
    double mgh = 0.0;                     ///< N m: m g h of the CG offset (0: none)
    bool friction = false;                ///< some viscous or Coulomb coefficient is not 0
    static Coefficients of(const PlantParams& p) {
      const RigParams& r = p.rig;
      Coefficients c;
      c.jx = r.iyy - r.izz;
      c.jy = r.izz - r.ixx;
      c.jz = r.ixx - r.iyy;
      c.inv_i = {1.0 / r.ixx, 1.0 / r.iyy, 1.0 / r.izz};
      c.mgh = p.cg_offset_m != 0.0 ? p.mass_kg * kGravity * p.cg_offset_m : 0.0;
      const auto nonzero = [](double v) { return v != 0.0; };
      const Vec3& cv = p.viscous_nms_per_rad;
      const Vec3& cc = p.coulomb_nm;
      c.friction = std::any_of(cv.begin(), cv.end(), nonzero) ||
                   std::any_of(cc.begin(), cc.end(), nonzero);
      return c;
    }
  };
  Coefficients coef_;
};

}  // namespace lqdg::sil
