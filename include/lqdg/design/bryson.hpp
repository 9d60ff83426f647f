// Bryson's rule: the LQR paper's starting point for the weights,
//   Q_ii = 1 / x_i,max²,   R_jj = 1 / u_j,max²,
// "the largest acceptable value of each state and input" (A. E. Bryson, Y.-C. Ho, Applied
// Optimal Control, 1975). The shipped weights of config/rig.toml were made with it
// (see default_rig_config()).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

namespace lqdg {

/// One weight by Bryson's rule; a non-positive or non-finite limit gives NaN, which validate()
/// and the solvers refuse, rather than a silently huge or zero weight.
[[nodiscard]] inline double bryson_weight(double max_value) {
  if (!std::isfinite(max_value) || !(max_value > 0.0)) return std::nan("");
  return 1.0 / (max_value * max_value);
}

/// The diagonal of Q (or R) by Bryson's rule from the largest acceptable values.
template <std::size_t N>
[[nodiscard]] std::array<double, N> bryson_diagonal(const std::array<double, N>& max_values) {
  std::array<double, N> w{};
  for (std::size_t i = 0; i < N; ++i) w[i] = bryson_weight(max_values[i]);
  return w;
}

}  // namespace lqdg
