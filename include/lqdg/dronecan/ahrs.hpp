// The AHRS input parser: uavcan.equipment.ahrs.Solution → the loop's AttitudeSample.
//
// The loop (loop.hpp) flies on ZYX Euler angles (yaw ψ about z, then pitch θ about the rotated y,
// then roll φ about the rotated x: R = Rz(ψ)·Ry(θ)·Rx(φ), the papers' roll/pitch/yaw) and body
// rates p, q, r. The AHRS sends a quaternion (x, y, z, w; body frame relative to the local
// level frame, FRD/NED as PX4 and ArduPilot use it) and the body angular velocity (rad/s), all
// as float16. The parser checks a sample before the controller can see it and refuses, with a
// counter per reason (AhrsReject):
//
//   wrong_node               the transfer is not from the configured AHRS node
//   decode_error             the payload does not decode as a Solution
//   not_finite               NaN or ±inf in the quaternion or the rates (the fields the loop
//                            uses; acceleration and covariances are not looked at)
//   bad_quaternion           | |q| − 1 | > max_norm_error (float16 alone leaves < 1e-3)
//   rate_out_of_range        |p|, |q| or |r| > max_rate_rad_s (beyond the gyro's range)
//   timestamp_not_advancing  the AHRS timestamp is 0 (unknown) or not later than that of the
//                            last accepted sample (a repeat or an old sample)
//   too_old                  older than max_age_us when parsed (or stamped in the future, with
//                            TimeBase::message)
//
// A refused sample never replaces the last accepted one; the loop then sees that sample age
// and declares the AHRS stale after failsafe.ahrs_timeout_s (20 ms by default), which is what
// "the loop sees stale" means here: one bad sample does not failsafe the rig, a run of them
// does.
//
// Quaternion → angles. With n² = w² + x² + y² + z², the rotation matrix times n² has entries
// that are quadratic in q, so atan2 needs no normalization:
//   r20·n² = 2(xz − wy) = −sinθ·n²,  r21·n² = 2(yz + wx),  r22·n² = w² − x² − y² + z²,
//   r10·n² = 2(xy + wz),  r00·n² = w² + x² − y² − z².
// pitch θ = atan2(−r20, hypot(r21, r22)), well conditioned everywhere (asin is not near ±90°);
// roll φ = atan2(r21, r22), yaw ψ = atan2(r10, r00). At gimbal lock (cosθ = 0) roll and yaw
// are not separable: only ψ − φ (θ = +90°) or ψ + φ (θ = −90°) is defined. When
// cosθ < gimbal_lock_cos the parser sets φ = 0 and ψ = atan2(−r01, r11) =
// atan2(2(wz − xy), w² − x² + y² − z²), which reproduces the same rotation, and counts it
// (AhrsCounters::gimbal_lock). The rig's gimbal and the loop's angle limit (30°) keep pitch far
// from there; the point is that the parser never produces NaN or a jump of 2π from noise.
// Angles: roll and yaw in [−π, π], pitch in [−π/2, π/2].
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/can_id.hpp"
#include "lqdg/control/inputs.hpp"

namespace lqdg::dronecan {

/// Which clock AttitudeSample::t_us and the age check use.
enum class TimeBase : std::uint8_t {
  reception = 0,  ///< when the transfer's first frame arrived, on the loop clock (default)
  message = 1,    ///< the Solution's own timestamp, if the AHRS is synchronized to the loop clock
};

/// Parser settings (config wiring comes later; these are the defaults).
struct AhrsSettings {
  /// The AHRS's node ID. 0 = not configured: every sample is refused (wrong_node), so a
  /// missing setting shows as a stale AHRS with a counter, never as trust in any node.
  std::uint8_t node_id = 0;
  double max_rate_rad_s = 34.9;       ///< 2000 °/s, a common gyro full scale
  double max_norm_error = 0.01;       ///< allowed | |q| − 1 |
  std::uint64_t max_age_us = 10'000;  ///< older samples are refused when parsed
  TimeBase time_base = TimeBase::reception;
  /// Forget the last timestamp after this long without an accepted sample, so an AHRS that
  /// restarted (its timestamp went back) is accepted again once the loop has long gone stale.
  std::uint64_t history_reset_us = 1'000'000;
  double gimbal_lock_cos = 1e-3;  ///< cosθ below this: roll set to 0 (≈ 0.06° from ±90°)
};

enum class AhrsReject : std::uint8_t {
  none = 0,
  wrong_node,
  decode_error,
  not_finite,
  bad_quaternion,
  rate_out_of_range,
  timestamp_not_advancing,
  too_old,
};
inline constexpr std::size_t kAhrsRejectCount = 8;
inline constexpr std::array<const char*, kAhrsRejectCount> kAhrsRejectNames{
    "none",
    "wrong_node",
    "decode_error",
    "not_finite",
    "bad_quaternion",
    "rate_out_of_range",
    "timestamp_not_advancing",
    "too_old"};
[[nodiscard]] constexpr const char* to_string(AhrsReject r) {
  const auto i = static_cast<std::size_t>(r);
  return i < kAhrsRejectNames.size() ? kAhrsRejectNames[i] : "unknown";
}

struct AhrsCounters {
  std::uint32_t accepted = 0;
  std::array<std::uint32_t, kAhrsRejectCount> rejected{};
  std::uint32_t gimbal_lock = 0;     ///< accepted samples with roll set to 0
  std::uint8_t last_wrong_node = 0;  ///< the last node refused as wrong_node (diagnostics)
  [[nodiscard]] std::uint32_t count(AhrsReject r) const {
    return rejected[static_cast<std::size_t>(r)];
  }
};

/// ZYX Euler angles (roll, pitch, yaw) of the rotation of quaternion (x, y, z, w), which need
/// not be normalized (it must not be zero). `locked` reports the gimbal-lock branch.
template <typename S>
[[nodiscard]] std::array<S, 3> euler_zyx_from_quaternion(S x, S y, S z, S w, S lock_cos,
                                                         bool* locked = nullptr) {
  const S n2 = w * w + x * x + y * y + z * z;
  const S r21 = S(2) * (y * z + w * x);
  const S r22 = w * w - x * x - y * y + z * z;
  const S sin_pitch = S(2) * (w * y - x * z);  // −r20·n²
  const S cos_pitch = std::hypot(r21, r22);    //  cosθ·n² (≥ 0)
  const S pitch = std::atan2(sin_pitch, cos_pitch);
  S roll = S(0);
  S yaw = S(0);
  const bool lock = cos_pitch <= lock_cos * n2;
  if (lock) {
    yaw = std::atan2(S(2) * (w * z - x * y), w * w - x * x + y * y - z * z);
  } else {
    roll = std::atan2(r21, r22);
    yaw = std::atan2(S(2) * (x * y + w * z), w * w + x * x - y * y - z * z);
  }
  if (locked != nullptr) *locked = lock;
  return {roll, pitch, yaw};
}

template <typename S>
class AhrsParser {
 public:
  explicit AhrsParser(const AhrsSettings& settings = {})
      : settings_(settings),
        max_norm_error_(static_cast<S>(settings.max_norm_error)),
        max_rate_(static_cast<S>(settings.max_rate_rad_s)),
        lock_cos_(static_cast<S>(settings.gimbal_lock_cos)) {}

  /// A received transfer (expected to be a Solution) parsed at `now_us` on the loop clock.
  AhrsReject accept(const RxTransfer& t, std::uint64_t now_us) {
    AhrsSolution m{};
    if (t.meta.source != settings_.node_id) return reject(AhrsReject::wrong_node, t.meta.source);
    if (decode_transfer(t, m) != DecodeStatus::ok) return reject(AhrsReject::decode_error);
    return accept(m, t.meta.source, t.timestamp_us, now_us);
  }

  /// A decoded Solution from node `source`, received at `rx_us`, parsed at `now_us`.
  AhrsReject accept(const AhrsSolution& m, std::uint8_t source, std::uint64_t rx_us,
                    std::uint64_t now_us) {
    if (settings_.node_id == 0U || source != settings_.node_id) {
      return reject(AhrsReject::wrong_node, source);
    }
    const auto& q = m.orientation_xyzw;
    const auto& w = m.angular_velocity;
    for (const float f : q) {
      if (!std::isfinite(f)) return reject(AhrsReject::not_finite);
    }
    for (const float f : w) {
      if (!std::isfinite(f)) return reject(AhrsReject::not_finite);
    }
    const S x = static_cast<S>(q[0]), y = static_cast<S>(q[1]), z = static_cast<S>(q[2]),
            qw = static_cast<S>(q[3]);
    const S norm = std::sqrt(qw * qw + x * x + y * y + z * z);
    if (!(std::abs(norm - S(1)) <= max_norm_error_) || !(norm > S(0))) {
      return reject(AhrsReject::bad_quaternion);
    }
    for (const float f : w) {
      if (!(std::abs(static_cast<S>(f)) <= max_rate_)) return reject(AhrsReject::rate_out_of_range);
    }
    if (have_last_ && elapsed(last_accept_us_, now_us) > settings_.history_reset_us) {
      have_last_ = false;  // long silence: an AHRS that restarted may begin again from 0
    }
    if (m.timestamp_usec == 0U || (have_last_ && m.timestamp_usec <= last_usec_)) {
      return reject(AhrsReject::timestamp_not_advancing);
    }
    const std::uint64_t t = settings_.time_base == TimeBase::message ? m.timestamp_usec : rx_us;
    if (t > now_us || now_us - t > settings_.max_age_us) return reject(AhrsReject::too_old);

    bool locked = false;
    const std::array<S, 3> e = euler_zyx_from_quaternion(x, y, z, qw, lock_cos_, &locked);
    if (locked) ++counters_.gimbal_lock;
    sample_.valid = true;
    sample_.t_us = t;
    for (std::size_t i = 0; i < 3; ++i) {
      sample_.angle[i] = e[i];
      sample_.rate[i] = static_cast<S>(w[i]);
    }
    have_last_ = true;
    last_usec_ = m.timestamp_usec;
    last_accept_us_ = now_us;
    ++counters_.accepted;
    return AhrsReject::none;
  }

  /// The newest accepted sample (valid = false until the first one).
  [[nodiscard]] const AttitudeSample<S>& sample() const { return sample_; }
  [[nodiscard]] const AhrsCounters& counters() const { return counters_; }
  [[nodiscard]] const AhrsSettings& settings() const { return settings_; }
  /// Forgets the sample and the timestamp history (e.g. when the AHRS node restarted).
  void reset() {
    sample_ = AttitudeSample<S>{};
    have_last_ = false;
    last_usec_ = 0;
  }

 private:
  static std::uint64_t elapsed(std::uint64_t since, std::uint64_t now) {
    return now >= since ? now - since : 0U;
  }
  AhrsReject reject(AhrsReject r, std::uint8_t node = 0) {
    ++counters_.rejected[static_cast<std::size_t>(r)];
    if (r == AhrsReject::wrong_node) counters_.last_wrong_node = node;
    return r;
  }

  AhrsSettings settings_;
  S max_norm_error_, max_rate_, lock_cos_;  // in S once: no double arithmetic on a float FPU
  AttitudeSample<S> sample_{};
  AhrsCounters counters_{};
  bool have_last_ = false;
  std::uint64_t last_usec_ = 0;
  std::uint64_t last_accept_us_ = 0;
};

}  // namespace lqdg::dronecan
