// Rotor mixer of the 3-DoF rig: axis torques -> rotor speeds, with speed limits and a named
// desaturation policy, and rotor speed -> ESC raw command.
//
// Rotor layout and signs (LQIR-DG paper; docs/references.md §4 Mixer, §5 Sign conventions):
//   u_roll  = b d_cg (Ω2² − Ω4²)
//   u_pitch = b d_cg (Ω1² − Ω3²)
//   u_yaw   = d (Ω1² − Ω2² + Ω3² − Ω4²)
// so rotors 1 and 3 turn one way and 2 and 4 the other (their reaction torques make u_yaw), and
// the gyroscopic rotor speed of the plant is Ω_r = −Ω1 + Ω2 − Ω3 + Ω4. Its inverse (the
// paper's mixing) about a collective c = Ω_mean²:
//   Ω1² = c + u_pitch/(2 b d_cg) + u_yaw/(4 d)      Ω2² = c + u_roll/(2 b d_cg) − u_yaw/(4 d)
//   Ω3² = c − u_pitch/(2 b d_cg) + u_yaw/(4 d)      Ω4² = c − u_roll/(2 b d_cg) − u_yaw/(4 d)
// Rotor i is index i−1 in every array here.
//
// Desaturation policy "roll-pitch-first" (docs/loop.md; after PX4's sequential desaturation):
//  1. Roll and pitch get the room first. Each is clamped on its own to the largest torque the
//     rotor pair can give when the collective sits where the room is largest within its band;
//     the axes are independent on the gimbal, so one saturating does not scale the other.
//  2. The collective c may move within [Ω_mean²(1 − s), Ω_mean²(1 + s)] (s =
//     mixer.collective_shift_max) to make room: on the gimbal thrust is not controlled, only
//     carried by the bearing, and no torque depends on c. It stays at Ω_mean² whenever it can.
//  3. Yaw takes what is left: the full demand if some c in the band fits it with the roll and
//     pitch already allocated, otherwise the largest yaw torque any such c allows.
// What could not be allocated is reported per axis (demand − achieved, N m) with saturation
// flags per axis and direction, which the controllers use for anti-windup. Non-finite
// demands are treated as zero and flagged in both directions.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"

namespace lqdg {

/// Largest forward-only uavcan.equipment.esc.RawCommand value (int14, 0 = stop).
inline constexpr int kEscRawMax = 8191;

/// Per-axis saturation flags from the mixer: bit 2a = axis a wanted more positive torque than
/// it got, bit 2a+1 = more negative.
struct SaturationFlags {
  std::uint8_t bits = 0;
  [[nodiscard]] constexpr bool positive(int axis) const { return (bits >> (2 * axis)) & 1U; }
  [[nodiscard]] constexpr bool negative(int axis) const { return (bits >> (2 * axis + 1)) & 1U; }
  [[nodiscard]] constexpr bool any(int axis) const { return positive(axis) || negative(axis); }
  constexpr void set_positive(int axis) { bits = static_cast<std::uint8_t>(bits | (1U << (2 * axis))); }
  constexpr void set_negative(int axis) {
    bits = static_cast<std::uint8_t>(bits | (1U << (2 * axis + 1)));
  }
  constexpr bool operator==(const SaturationFlags&) const = default;
};

/// The mixer's constants in the loop's scalar type, derived once from the configuration.
template <typename S>
struct MixerParams {
  S thrust_coeff = S(0);    ///< b
  S drag_coeff = S(0);      ///< d
  S arm_length = S(0);      ///< d_cg
  S omega_mean_sq = S(0);   ///< Ω_mean², (rad/s)²
  S omega_min = S(0);       ///< rad/s
  S omega_max = S(0);       ///< rad/s
  S omega_min_sq = S(0);
  S omega_max_sq = S(0);
  S collective_lo = S(0);   ///< lowest collective Ω², within [Ω_min², Ω_max²]
  S collective_hi = S(0);   ///< highest collective Ω²
  S esc_full_scale = S(0);  ///< rad/s at raw command kEscRawMax

  [[nodiscard]] static MixerParams from_config(const RigConfig& cfg) {
    MixerParams p;
    p.thrust_coeff = static_cast<S>(cfg.rig.thrust_coeff);
    p.drag_coeff = static_cast<S>(cfg.rig.drag_coeff);
    p.arm_length = static_cast<S>(cfg.rig.arm_length);
    const double mean = cfg.rig.omega_mean_rpm * kRadPerSPerRpm;
    const double lo = cfg.mixer.omega_min_rpm * kRadPerSPerRpm;
    const double hi = cfg.mixer.omega_max_rpm * kRadPerSPerRpm;
    p.omega_mean_sq = static_cast<S>(mean * mean);
    p.omega_min = static_cast<S>(lo);
    p.omega_max = static_cast<S>(hi);
    p.omega_min_sq = static_cast<S>(lo * lo);
    p.omega_max_sq = static_cast<S>(hi * hi);
    const double shift = cfg.mixer.collective_shift_max;
    p.collective_lo = static_cast<S>(std::max(lo * lo, mean * mean * (1.0 - shift)));
    p.collective_hi = static_cast<S>(std::min(hi * hi, mean * mean * (1.0 + shift)));
    p.esc_full_scale = static_cast<S>(cfg.esc.full_scale_rpm * kRadPerSPerRpm);
    return p;
  }
};

/// Result of one allocation.
template <typename S>
struct MixerOutput {
  std::array<S, kRotorCount> omega{};        ///< commanded rotor speeds, rad/s
  std::array<S, kAxisCount> torque{};        ///< torque those speeds give (N m)
  std::array<S, kAxisCount> unallocated{};   ///< demand − torque (N m)
  S collective_sq = S(0);                    ///< the collective Ω² chosen
  SaturationFlags saturation{};
};

/// Torques produced by rotor speeds (the paper's forward mixing), N m.
template <typename S>
[[nodiscard]] std::array<S, kAxisCount> torques_from_speeds(const MixerParams<S>& p,
                                                            const std::array<S, kRotorCount>& w) {
  const S s1 = w[0] * w[0], s2 = w[1] * w[1], s3 = w[2] * w[2], s4 = w[3] * w[3];
  const S lever = p.thrust_coeff * p.arm_length;
  return {lever * (s2 - s4), lever * (s1 - s3), p.drag_coeff * (s1 - s2 + s3 - s4)};
}

/// The paper's inverse mixing without limits: squared rotor speeds for torques `u` about the
/// collective `collective_sq`. May be negative or above the limits; allocate() is the one the
/// loop uses.
template <typename S>
[[nodiscard]] std::array<S, kRotorCount> mix_unlimited(const MixerParams<S>& p,
                                                       const std::array<S, kAxisCount>& u,
                                                       S collective_sq) {
  const S kr = S(1) / (S(2) * p.thrust_coeff * p.arm_length);
  const S ky = S(1) / (S(4) * p.drag_coeff);
  const S ar = u[0] * kr, ap = u[1] * kr, ay = u[2] * ky;
  return {collective_sq + ap + ay, collective_sq + ar - ay, collective_sq - ap + ay,
          collective_sq - ar - ay};
}

/// Allocates the demanded axis torques `u` (N m) to rotor speeds under the limits, with the
/// "roll-pitch-first" policy described at the top of this file. Bounded time, no branches that
/// loop; never produces a speed outside [Ω_min, Ω_max].
template <typename S>
[[nodiscard]] MixerOutput<S> allocate(const MixerParams<S>& p, std::array<S, kAxisCount> u) {
  MixerOutput<S> out;
  for (int a = 0; a < kAxisCount; ++a) {
    if (!std::isfinite(u[static_cast<std::size_t>(a)])) {
      u[static_cast<std::size_t>(a)] = S(0);
      out.saturation.set_positive(a);
      out.saturation.set_negative(a);
    }
  }
  const S lo = p.omega_min_sq, hi = p.omega_max_sq;
  const S kr = S(1) / (S(2) * p.thrust_coeff * p.arm_length);
  const S ky = S(1) / (S(4) * p.drag_coeff);
  S ar = u[0] * kr;  // rotor 2 gets +ar, rotor 4 −ar
  S ap = u[1] * kr;  // rotor 1 gets +ap, rotor 3 −ap
  S ay = u[2] * ky;  // rotors 1, 3 get +ay; rotors 2, 4 −ay

  // 1. Roll and pitch: the room a pair has when the collective sits where it is largest.
  const S c_best = std::clamp((lo + hi) / S(2), p.collective_lo, p.collective_hi);
  const S rp_room = std::min(c_best - lo, hi - c_best);
  const auto clamp_pair = [&](S& v, int axis) {
    if (v > rp_room) {
      v = rp_room;
      out.saturation.set_positive(axis);
    } else if (v < -rp_room) {
      v = -rp_room;
      out.saturation.set_negative(axis);
    }
  };
  clamp_pair(ar, 0);
  clamp_pair(ap, 1);
  const S sr = std::abs(ar), sp = std::abs(ap);
  const S m = std::max(sr, sp);
  // 2. Collectives that fit roll and pitch (non-empty: c_best is in it).
  const S c_lo = std::max(p.collective_lo, lo + m);
  const S c_hi = std::max(c_lo, std::min(p.collective_hi, hi - m));

  // 3. Yaw with what is left. The rotors yaw drives up carry spread `su`, the others `sd`.
  const S y = std::abs(ay);
  const S su = ay >= S(0) ? sp : sr;
  const S sd = ay >= S(0) ? sr : sp;
  const S fit_lo = std::max(c_lo, lo + sd + y);
  const S fit_hi = std::min(c_hi, hi - su - y);
  S c;
  if (fit_lo <= fit_hi) {
    c = std::clamp(p.omega_mean_sq, fit_lo, fit_hi);
  } else {
    c = std::clamp((hi - su + lo + sd) / S(2), c_lo, c_hi);
    const S y_max = std::max(S(0), std::min(hi - su - c, c - lo - sd));
    if (ay >= S(0)) {
      ay = y_max;
      out.saturation.set_positive(2);
    } else {
      ay = -y_max;
      out.saturation.set_negative(2);
    }
  }
  out.collective_sq = c;
  const std::array<S, kRotorCount> sq{c + ap + ay, c + ar - ay, c - ap + ay, c - ar - ay};
  for (int i = 0; i < kRotorCount; ++i) {
    // The clamp only absorbs rounding: the steps above keep every entry inside [lo, hi].
    out.omega[static_cast<std::size_t>(i)] = std::sqrt(std::clamp(sq[static_cast<std::size_t>(i)], lo, hi));
  }
  out.torque = torques_from_speeds(p, out.omega);
  for (int a = 0; a < kAxisCount; ++a) {
    const auto i = static_cast<std::size_t>(a);
    out.unallocated[i] = u[i] - out.torque[i];
  }
  return out;
}

/// All rotors at one speed (the ARMING ramp), limited to [Ω_min, Ω_max].
template <typename S>
[[nodiscard]] MixerOutput<S> uniform_speed(const MixerParams<S>& p, S omega) {
  MixerOutput<S> out;
  const S w = std::clamp(omega, p.omega_min, p.omega_max);
  out.omega = {w, w, w, w};
  out.collective_sq = w * w;
  return out;
}

/// Rotor speed (rad/s) -> forward-only ESC raw command: 8191 at the calibrated full-scale
/// speed, linear, rounded to nearest, clamped to [0, 8191]. Non-finite speeds command 0.
template <typename S>
[[nodiscard]] std::uint16_t esc_command(const MixerParams<S>& p, S omega) {
  if (!std::isfinite(omega) || !(omega > S(0))) return 0;
  const S x = omega / p.esc_full_scale * S(kEscRawMax);
  if (!(x < S(kEscRawMax))) return static_cast<std::uint16_t>(kEscRawMax);
  return static_cast<std::uint16_t>(x + S(0.5));
}

/// The speed an ESC command asks for (the inverse of esc_command, for the plant).
template <typename S>
[[nodiscard]] S esc_speed(const MixerParams<S>& p, int command) {
  const int c = std::clamp(command, 0, kEscRawMax);
  return static_cast<S>(c) / S(kEscRawMax) * p.esc_full_scale;
}

}  // namespace lqdg
