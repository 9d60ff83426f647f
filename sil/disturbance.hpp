// Disturbance torque profiles for the simulated rig, per axis (roll, pitch, yaw; N m), summed.
//
//   StepDisturbance     value from t0 for duration (default: forever)
//   ImpulseDisturbance  a rectangular pulse of area (N m s) over [t0, t0 + width); width <= 0
//                       is a Dirac pulse, seen only through mean()
//   SineDisturbance     amplitude sin(2π f (t − t0) + phase) on [t0, t0 + duration)
//   RandomDisturbance   band-limited noise: seeded white Gaussian noise through a first- or
//                       second-order low-pass with poles at 2π cutoff_hz, discretized exactly at
//                       sample_period_s (set it to the control period) and scaled so that its
//                       stationary RMS is rms_nm; it starts in its stationary distribution, so
//                       the RMS holds from t0 on. Piecewise constant: sample k holds on
//                       [t0 + k Ts, t0 + (k+1) Ts).
//
// A DisturbanceSpec is a plain aggregate (fixed-capacity lists, no heap) for the scenario
// parser to fill; Disturbance evaluates it:
//   at(t)        the instantaneous torque at time t (s)
//   mean(a, b)   the exact mean torque over [a, b): what the plant should get for a control
//                period held constant (zero-order hold), so that an impulse delivers its full
//                area whatever its width and the period (a Dirac pulse included) and a step
//                or a sinusoid its exact integral.
// Both are functions of time only: the random process advances on its own grid, never by the
// number of calls, so sampling it once or many times per period gives the same values (a time
// earlier than the process's current sample regenerates it from t0, deterministically). For a
// seed the sequence is the same on every standard library (random.hpp).
// Times within 1e-9 sample periods before a grid point count as on it (so t = k·0.002 summed in
// floating point finds sample k). No exceptions; the random processes are O(1) per period.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"
#include "sil/random.hpp"

namespace lqdg::sil {

inline constexpr double kForever = std::numeric_limits<double>::infinity();

struct StepDisturbance {
  Axis axis = Axis::roll;
  double value_nm = 0.0;
  double t0_s = 0.0;
  double duration_s = kForever;
};

struct ImpulseDisturbance {
  Axis axis = Axis::roll;
  double area_nms = 0.0;  ///< ∫ torque dt
  double t0_s = 0.0;
  double width_s = 0.01;  ///< torque area/width on [t0, t0 + width); <= 0: Dirac
};

struct SineDisturbance {
  Axis axis = Axis::roll;
  double amplitude_nm = 0.0;
  double frequency_hz = 1.0;
  double phase_rad = 0.0;
  double t0_s = 0.0;
  double duration_s = kForever;
};

struct RandomDisturbance {
  Axis axis = Axis::roll;
  double rms_nm = 0.0;
  double cutoff_hz = 5.0;          ///< the low-pass poles at 2π cutoff_hz
  int order = 1;                   ///< 1 or 2 (two equal poles); anything else counts as 1
  std::uint64_t seed = 1;
  double sample_period_s = 0.002;  ///< one value per period; set it to the control period
  double t0_s = 0.0;
  double duration_s = kForever;
};

/// All profiles of a scenario. add() returns false when a list is full.
struct DisturbanceSpec {
  static constexpr std::size_t kMaxPerKind = 8;
  std::array<StepDisturbance, kMaxPerKind> steps{};
  std::size_t step_count = 0;
  std::array<ImpulseDisturbance, kMaxPerKind> impulses{};
  std::size_t impulse_count = 0;
  std::array<SineDisturbance, kMaxPerKind> sines{};
  std::size_t sine_count = 0;
  std::array<RandomDisturbance, kMaxPerKind> randoms{};
  std::size_t random_count = 0;

  bool add(const StepDisturbance& d) { return push(steps, step_count, d); }
  bool add(const ImpulseDisturbance& d) { return push(impulses, impulse_count, d); }
  bool add(const SineDisturbance& d) { return push(sines, sine_count, d); }
  bool add(const RandomDisturbance& d) { return push(randoms, random_count, d); }

 private:
  template <typename T>
  static bool push(std::array<T, kMaxPerKind>& list, std::size_t& count, const T& d) {
    if (count >= kMaxPerKind) return false;
    list[count++] = d;
    return true;
  }
};

namespace disturbance_detail {

/// Length of [a, b) ∩ [lo, hi).
inline double overlap(double a, double b, double lo, double hi) {
  return std::max(0.0, std::min(b, hi) - std::max(a, lo));
}

inline constexpr double kGridEps = 1e-9;

}  // namespace disturbance_detail

/// One band-limited random process (see the file comment).
class RandomProcess {
 public:
  RandomProcess() = default;
  explicit RandomProcess(const RandomDisturbance& spec) : spec_(spec) {
    const double ts = spec_.sample_period_s > 0.0 ? spec_.sample_period_s : 0.002;
    spec_.sample_period_s = ts;
    a_ = std::exp(-2.0 * kPi * std::max(spec_.cutoff_hz, 0.0) * ts);
    const double var = spec_.rms_nm * spec_.rms_nm;
    if (spec_.order == 2) {
      // x_{k+1} = a x_k + c w_k,  y_{k+1} = a y_k + (1 − a) x_k. Stationary:
      // Px = c²/(1 − a²), Pxy = a Px/(1 + a), Py = Px (1 + a²)/(1 + a)²; choose Py = rms².
      px_ = var * (1.0 + a_) * (1.0 + a_) / (1.0 + a_ * a_);
      pxy_ = a_ * px_ / (1.0 + a_);
    } else {
      px_ = var;  // x_{k+1} = a x_k + c w_k, Px = c²/(1 − a²) = rms²
    }
    c_ = std::sqrt(std::max(0.0, px_ * (1.0 - a_ * a_)));
    restart();
  }

  /// The value of sample k (k >= 0), advancing (or regenerating) the process as needed.
  double sample(std::int64_t k) {
    if (k < k_) restart();
    while (k_ < k) advance();
    return spec_.order == 2 ? y_ : x_;
  }

  /// Sample index holding at time t, or −1 before t0 / at or after t0 + duration.
  [[nodiscard]] std::int64_t index(double t) const {
    if (!(t >= spec_.t0_s - disturbance_detail::kGridEps * spec_.sample_period_s)) return -1;
    if (!(t < spec_.t0_s + spec_.duration_s)) return -1;
    const double k = std::floor((t - spec_.t0_s) / spec_.sample_period_s +
                                disturbance_detail::kGridEps);
    return static_cast<std::int64_t>(std::max(0.0, k));
  }

  double at(double t) {
    const std::int64_t k = index(t);
    return k < 0 ? 0.0 : sample(k);
  }

  /// ∫ over [a, b) of the piecewise-constant process (N m s).
  double integral(double a, double b) {
    const double ts = spec_.sample_period_s;
    const double lo = std::max(a, spec_.t0_s), hi = std::min(b, spec_.t0_s + spec_.duration_s);
    if (!(hi > lo)) return 0.0;
    const double eps = disturbance_detail::kGridEps;
    const auto k0 =
        static_cast<std::int64_t>(std::max(0.0, std::floor((lo - spec_.t0_s) / ts + eps)));
    const auto k1 = static_cast<std::int64_t>(std::ceil((hi - spec_.t0_s) / ts - eps));
    double sum = 0.0;
    for (std::int64_t k = k0; k < k1; ++k) {
      const double cell_lo = spec_.t0_s + static_cast<double>(k) * ts;
      sum += sample(k) * disturbance_detail::overlap(lo, hi, cell_lo, cell_lo + ts);
    }
    return sum;
  }

  [[nodiscard]] const RandomDisturbance& spec() const { return spec_; }
  /// Lag-one correlation of the first-order stage, e^(−2π f_c Ts).
  [[nodiscard]] double pole() const { return a_; }

 private:
  void restart() {
    rng_.reseed(spec_.seed);
    k_ = 0;
    // Start in the stationary distribution.
    x_ = std::sqrt(px_) * rng_.normal();
    if (spec_.order == 2) {
      const double gain = px_ > 0.0 ? pxy_ / px_ : 0.0;
      const double py = spec_.rms_nm * spec_.rms_nm;
      y_ = gain * x_ + std::sqrt(std::max(0.0, py - gain * pxy_)) * rng_.normal();
    } else {
      y_ = 0.0;
    }
  }
  void advance() {
    const double w = rng_.normal();
    if (spec_.order == 2) y_ = a_ * y_ + (1.0 - a_) * x_;
    x_ = a_ * x_ + c_ * w;
    ++k_;
  }

  RandomDisturbance spec_{};
  NormalSource rng_{};
  double a_ = 0.0, c_ = 0.0, px_ = 0.0, pxy_ = 0.0;
  double x_ = 0.0, y_ = 0.0;
  std::int64_t k_ = 0;
};

/// Evaluates a DisturbanceSpec.
class Disturbance {
 public:
  Disturbance() = default;
  explicit Disturbance(const DisturbanceSpec& spec) : spec_(spec) {
    for (std::size_t i = 0; i < spec_.random_count; ++i) {
      random_[i] = RandomProcess(spec_.randoms[i]);
    }
  }

  /// Instantaneous torque at time t (N m per axis).
  [[nodiscard]] std::array<double, 3> at(double t) {
    std::array<double, 3> out{};
    for (std::size_t i = 0; i < spec_.step_count; ++i) {
      const StepDisturbance& d = spec_.steps[i];
      if (t >= d.t0_s && t < d.t0_s + d.duration_s) out[axis(d.axis)] += d.value_nm;
    }
    for (std::size_t i = 0; i < spec_.impulse_count; ++i) {
      const ImpulseDisturbance& d = spec_.impulses[i];
      if (d.width_s > 0.0 && t >= d.t0_s && t < d.t0_s + d.width_s) {
        out[axis(d.axis)] += d.area_nms / d.width_s;
      }
    }
    for (std::size_t i = 0; i < spec_.sine_count; ++i) {
      const SineDisturbance& d = spec_.sines[i];
      if (t >= d.t0_s && t < d.t0_s + d.duration_s) {
        out[axis(d.axis)] += d.amplitude_nm * std::sin(omega(d) * (t - d.t0_s) + d.phase_rad);
      }
    }
    for (std::size_t i = 0; i < spec_.random_count; ++i) {
      out[axis(spec_.randoms[i].axis)] += random_[i].at(t);
    }
    return out;
  }

  /// Mean torque over [a, b) (N m per axis); at(a) if b <= a.
  [[nodiscard]] std::array<double, 3> mean(double a, double b) {
    if (!(b > a)) return at(a);
    using disturbance_detail::overlap;
    const double len = b - a;
    std::array<double, 3> out{};
    for (std::size_t i = 0; i < spec_.step_count; ++i) {
      const StepDisturbance& d = spec_.steps[i];
      out[axis(d.axis)] += d.value_nm * overlap(a, b, d.t0_s, d.t0_s + d.duration_s) / len;
    }
    for (std::size_t i = 0; i < spec_.impulse_count; ++i) {
      const ImpulseDisturbance& d = spec_.impulses[i];
      if (d.width_s > 0.0) {
        out[axis(d.axis)] +=
            d.area_nms / d.width_s * overlap(a, b, d.t0_s, d.t0_s + d.width_s) / len;
      } else if (d.t0_s >= a && d.t0_s < b) {
        out[axis(d.axis)] += d.area_nms / len;
      }
    }
    for (std::size_t i = 0; i < spec_.sine_count; ++i) {
      const SineDisturbance& d = spec_.sines[i];
      const double lo = std::max(a, d.t0_s), hi = std::min(b, d.t0_s + d.duration_s);
      if (!(hi > lo)) continue;
      const double w = omega(d);
      double integral = 0.0;
      if (w == 0.0) {
        integral = std::sin(d.phase_rad) * (hi - lo);
      } else {
        integral = (std::cos(w * (lo - d.t0_s) + d.phase_rad) -
                    std::cos(w * (hi - d.t0_s) + d.phase_rad)) / w;
      }
      out[axis(d.axis)] += d.amplitude_nm * integral / len;
    }
    for (std::size_t i = 0; i < spec_.random_count; ++i) {
      out[axis(spec_.randoms[i].axis)] += random_[i].integral(a, b) / len;
    }
    return out;
  }

  [[nodiscard]] const DisturbanceSpec& spec() const { return spec_; }

 private:
  static std::size_t axis(Axis a) { return std::min<std::size_t>(static_cast<std::size_t>(a), 2U); }
  static double omega(const SineDisturbance& d) {
    return 2.0 * kPi * d.frequency_hz;
  }

  DisturbanceSpec spec_{};
  std::array<RandomProcess, DisturbanceSpec::kMaxPerKind> random_{};
};

}  // namespace lqdg::sil
