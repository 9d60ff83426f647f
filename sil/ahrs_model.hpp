// AHRS sensor model for the SIL: the true plant state → uavcan.equipment.ahrs.Solution.
//
// Measurements are taken on a fixed grid of period 1/rate_hz from t = 0 (simulation time): the
// first sample(t, state) call at or after each grid point takes one measurement of that state
// at that call's time t (so call sample() every substep or every control step; a coarser caller
// takes one measurement per call at most, at the next grid point after each). A measurement
// taken at t is delivered by pop() from t + latency_s on. Times are handled in integer
// nanoseconds (llround(t·1e9)), so "exactly latency later" holds without rounding slop.
//
// A measurement:
//   orientation_xyzw  the true attitude (plant.hpp quaternion_xyzw, body → local level,
//                     FRD/NED as dronecan/ahrs.hpp reads it) times a small body-frame error
//                     rotation exp(n), n ~ N(0, angle_noise_rad² per axis): still a unit
//                     quaternion (normalized once more, in double, before the float cast);
//   angular_velocity  body rates + gyro_bias_rad_s + N(0, rate_noise_rad_s² per axis);
//   linear_acceleration  the specific force of gravity alone in the body frame,
//                     Rᵀ (0, 0, −g) (the sensor sits at the gimbal centre; no noise);
//   covariances       empty (len 0: "unknown" in DSDL);
//   timestamp_usec    the measurement time t + clock_offset_s in µs, rounded; never 0 (the
//                     clock starts at clock_offset_s = 1 s) and strictly increasing (a tie
//                     after rounding, possible only with calls < 1 µs apart, is moved 1 µs on).
// Noise: one NormalSource (random.hpp, deterministic per seed) draws six normals per
// measurement in a fixed order (angle x, y, z, rate x, y, z), whether or not the stds are 0.
// Fields are floats as in the message; float16 quantization is the serializer's business
// (messages.hpp). rounded_to_f16() applies it for tests.
// The delivery queue is a fixed ring of kQueueCapacity messages (no heap): with a latency above
// kQueueCapacity periods the oldest undelivered message is dropped (counted in dropped()).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "lqdg/dronecan/bits.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "sil/plant.hpp"
#include "sil/random.hpp"

namespace lqdg::sil {

struct AhrsModelParams {
  double rate_hz = 500.0;           ///< output rate (> 0)
  double latency_s = 0.001;         ///< measured at t, delivered at t + latency (>= 0)
  Vec3 angle_noise_rad{};           ///< std of the error rotation about body x, y, z
  Vec3 rate_noise_rad_s{};          ///< std of the rate noise per axis
  Vec3 gyro_bias_rad_s{};           ///< constant rate bias per axis
  std::uint64_t seed = 1;
  double clock_offset_s = 1.0;      ///< the AHRS clock reads t + offset (keeps timestamps > 0)
  double gravity_m_s2 = 9.80665;
};

/// Hamilton product a ⊗ b of quaternions stored (x, y, z, w).
[[nodiscard]] inline Vec4 quaternion_multiply(const Vec4& a, const Vec4& b) {
  return {a[3] * b[0] + b[3] * a[0] + a[1] * b[2] - a[2] * b[1],
          a[3] * b[1] + b[3] * a[1] + a[2] * b[0] - a[0] * b[2],
          a[3] * b[2] + b[3] * a[2] + a[0] * b[1] - a[1] * b[0],
          a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]};
}

/// Unit quaternion (x, y, z, w) of the rotation vector v (rad).
[[nodiscard]] inline Vec4 quaternion_from_rotation_vector(const Vec3& v) {
  const double a2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  const double angle = std::sqrt(a2);
  double k = 0.0, w = 0.0;  // sin(angle/2)/angle and cos(angle/2)
  if (angle < 1e-2) {
    // Their Taylor series to a⁶ and a⁸ (Horner): the next terms, a⁸/185794560 and
    // a¹⁰/3715891200, are below 6e-25 at 0.01 rad. The SIL's sensor noise (a few mrad) is
    // always here, which saves two libm calls per measurement.
    k = 0.5 * (1.0 - a2 * (1.0 / 24.0) * (1.0 - a2 * (1.0 / 80.0) * (1.0 - a2 * (1.0 / 168.0))));
    w = 1.0 - a2 * 0.125 *
                  (1.0 - a2 * (1.0 / 48.0) *
                             (1.0 - a2 * (1.0 / 120.0) * (1.0 - a2 * (1.0 / 224.0))));
  } else {
    k = std::sin(0.5 * angle) / angle;
    w = std::cos(0.5 * angle);
  }
  return {k * v[0], k * v[1], k * v[2], w};
}

/// Every float field rounded through float16 the way serialize() does it (saturated cast).
[[nodiscard]] inline dronecan::AhrsSolution rounded_to_f16(const dronecan::AhrsSolution& m) {
  const auto r = [](float f) { return dronecan::float_from_f16(dronecan::f16_saturated(f)); };
  dronecan::AhrsSolution o = m;
  for (float& f : o.orientation_xyzw) f = r(f);
  for (float& f : o.angular_velocity) f = r(f);
  for (float& f : o.linear_acceleration) f = r(f);
  for (float& f : o.orientation_covariance.items) f = r(f);
  for (float& f : o.angular_velocity_covariance.items) f = r(f);
  for (float& f : o.linear_acceleration_covariance.items) f = r(f);
  return o;
}

class AhrsModel {
 public:
  static constexpr std::size_t kQueueCapacity = 16;

  explicit AhrsModel(const AhrsModelParams& params = {}) : p_(params), rng_(params.seed) {
    const double rate = p_.rate_hz > 0.0 ? p_.rate_hz : 500.0;
    period_ns_ = std::max<std::int64_t>(1, std::llround(1e9 / rate));
    latency_ns_ = std::max<std::int64_t>(0, std::llround(p_.latency_s * 1e9));
    offset_ns_ = std::llround(p_.clock_offset_s * 1e9);
  }

  /// Takes a measurement of `s` at time t (s) if a grid point is due; returns whether it did.
  bool sample(double t, const PlantState& s) {
    const std::int64_t t_ns = to_ns(t);
    if (t_ns < next_ns_) return false;
    next_ns_ = (floor_div(t_ns, period_ns_) + 1) * period_ns_;
    push(t_ns + latency_ns_, measure(t_ns, s));
    ++taken_;
    return true;
  }

  /// The oldest message due by time t (s), if any. Call until it returns false.
  bool pop(double t, dronecan::AhrsSolution& out) {
    if (count_ == 0 || queue_[head_].deliver_ns > to_ns(t)) return false;
    out = queue_[head_].msg;
    head_ = (head_ + 1) % kQueueCapacity;
    --count_;
    return true;
  }

  /// The timestamp_usec a measurement at time t (s) carries (before the tie rule).
  [[nodiscard]] std::uint64_t timestamp_usec(double t) const { return usec(to_ns(t)); }
  [[nodiscard]] std::size_t pending() const { return count_; }
  [[nodiscard]] std::uint64_t taken() const { return taken_; }
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }
  [[nodiscard]] const AhrsModelParams& params() const { return p_; }

 private:
  struct Entry {
    std::int64_t deliver_ns = 0;
    dronecan::AhrsSolution msg{};
  };

  static std::int64_t to_ns(double t) { return std::llround(t * 1e9); }
  static std::int64_t floor_div(std::int64_t a, std::int64_t b) {
    const std::int64_t q = a / b;
    return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
  }
  [[nodiscard]] std::uint64_t usec(std::int64_t t_ns) const {
    const std::int64_t us = (t_ns + offset_ns_ + 500) / 1000;
    return us > 0 ? static_cast<std::uint64_t>(us) : 1U;
  }

  dronecan::AhrsSolution measure(std::int64_t t_ns, const PlantState& s) {
    Vec3 n_angle{}, n_rate{};
    for (std::size_t i = 0; i < 3; ++i) n_angle[i] = p_.angle_noise_rad[i] * rng_.normal();
    for (std::size_t i = 0; i < 3; ++i) n_rate[i] = p_.rate_noise_rad_s[i] * rng_.normal();
    const Vec4 truth = quaternion_xyzw(s.euler);
    const Vec4 q = quaternion_multiply(truth, quaternion_from_rotation_vector(n_angle));
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    dronecan::AhrsSolution m{};
    std::uint64_t ts = usec(t_ns);
    if (have_last_ && ts <= last_ts_) ts = last_ts_ + 1U;
    have_last_ = true;
    last_ts_ = ts;
    m.timestamp_usec = ts;
    for (std::size_t i = 0; i < 4; ++i) m.orientation_xyzw[i] = static_cast<float>(q[i] / norm);
    for (std::size_t i = 0; i < 3; ++i) {
      m.angular_velocity[i] = static_cast<float>(s.rate[i] + p_.gyro_bias_rad_s[i] + n_rate[i]);
    }
    // Rᵀ (0, 0, −g): minus g times the bottom row of R, from the true attitude's quaternion
    // (x, y, z, w): [2(xz − wy), 2(yz + wx), 1 − 2(x² + y²)] (no further sin/cos).
    const double x = truth[0], y = truth[1], z = truth[2], qw = truth[3];
    const Vec3 bottom{2.0 * (x * z - qw * y), 2.0 * (y * z + qw * x), 1.0 - 2.0 * (x * x + y * y)};
    for (std::size_t i = 0; i < 3; ++i) {
      m.linear_acceleration[i] = static_cast<float>(-p_.gravity_m_s2 * bottom[i]);
    }
    return m;
  }

  void push(std::int64_t deliver_ns, const dronecan::AhrsSolution& m) {
    if (count_ == kQueueCapacity) {  // drop the oldest
      head_ = (head_ + 1) % kQueueCapacity;
      --count_;
      ++dropped_;
    }
    Entry& e = queue_[(head_ + count_) % kQueueCapacity];
    e.deliver_ns = deliver_ns;
    e.msg = m;
    ++count_;
  }

  AhrsModelParams p_;
  NormalSource rng_;
  std::int64_t period_ns_ = 2'000'000, latency_ns_ = 1'000'000, offset_ns_ = 1'000'000'000;
  std::int64_t next_ns_ = 0;
  std::array<Entry, kQueueCapacity> queue_{};
  std::size_t head_ = 0, count_ = 0;
  std::uint64_t taken_ = 0, dropped_ = 0;
  std::uint64_t last_ts_ = 0;
  bool have_last_ = false;
};

/// The frames of one Solution as the AHRS sends it: from `source` at priority 8, with the
/// transfer ID `tid`, which is then advanced. Returns the frame count (5 for a Solution
/// without covariances).
inline std::size_t solution_frames(const dronecan::AhrsSolution& m, std::uint8_t source,
                                   std::uint8_t& tid, std::array<dronecan::CanFrame, 13>& frames) {
  dronecan::TransferMeta meta{};
  meta.priority = 8;
  meta.source = source;
  meta.transfer_id = tid;
  tid = static_cast<std::uint8_t>((tid + 1U) & dronecan::tail::kTransferIdMask);
  return dronecan::encode_frames(m, meta, frames);
}

}  // namespace lqdg::sil
