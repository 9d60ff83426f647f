// Deterministic Gaussian noise for the simulated rig (disturbance.hpp, ahrs_model.hpp).
//
// std::normal_distribution and std::uniform_real_distribution are implementation-defined
// (libstdc++ and libc++ give different sequences for one seed), so the SIL draws its own:
// std::mt19937_64 (fully specified by the standard) → 53-bit uniforms → Box–Muller, whose
// sine and cosine are the SIL's own (sin_cos.hpp: polynomials after an exact quarter-turn
// reduction). The sequence for a seed is then the same with every standard library; only the
// last ulp of std::log may differ between C libraries. No heap, no exceptions.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "sil/sin_cos.hpp"

namespace lqdg::sil {

class NormalSource {
 public:
  explicit NormalSource(std::uint64_t seed = 1) : gen_(seed) {}

  void reseed(std::uint64_t seed) {
    gen_.seed(seed);
    have_spare_ = false;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(gen_() >> 11U) * 0x1.0p-53; }

  /// Standard normal N(0, 1) (Box–Muller; the second value of each pair is kept for the next
  /// call).
  double normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]: log(u1) is finite
    const double u2 = uniform();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    double s = 0.0, c = 0.0;
    sin_cos_turn(u2, s, c);  // sin and cos of 2π·u2
    spare_ = radius * s;
    have_spare_ = true;
    return radius * c;
  }

 private:
  std::mt19937_64 gen_;
  double spare_ = 0.0;
  bool have_spare_ = false;
};

}  // namespace lqdg::sil
