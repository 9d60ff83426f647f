// Flags of a design that solves but would fly badly (lqdg/host/design_flags.hpp).
#include "lqdg/host/design_flags.hpp"

#include <cmath>
#include <complex>

#include "lqdg/base/units.hpp"
#include "lqdg/config/validate.hpp"
#include "lqdg/host/text_format.hpp"

namespace lqdg::host {

namespace {

template <int N, int M, int D>
void flag(std::vector<std::string>& out, const RiccatiSolution<double, N, M, D>& sol,
          const char* axis, const char* controller, double authority, double dt) {
  if (!sol.ok()) return;
  const double per_degree = std::abs(sol.K(0, 1)) * kRadPerDeg;  // x = [rate, angle, ...]
  if (per_degree > authority) {
    out.push_back(format("%s %s: a 1 deg angle error alone demands %.3g N m, more than the "
                         "%.3g N m the rotors can give within the mixer's limits, so the loop "
                         "flies saturated for any step; lower the angle weight q[1], raise r, "
                         "or give the rotors more room",
                         axis, controller, per_degree, authority));
  }
  double slowest = 0.0, fastest = 0.0;  // |ln z| per period, of A - BK
  const auto poles = sol.controller_eigenvalues();
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    const double rate = -std::log(std::abs(std::complex<double>(poles(i))));
    if (i == 0 || rate < slowest) slowest = rate;
    if (i == 0 || rate > fastest) fastest = rate;
  }
  if (slowest > 0.0 && dt / slowest > kSlowModeTimeConstantS) {
    out.push_back(format("%s %s: its slowest closed-loop mode has a time constant of %.3g s, so "
                         "an error on this axis takes about %.3g s to settle; raise the weights "
                         "of the states that are slow",
                         axis, controller, dt / slowest, 4.0 * dt / slowest));
  }
  if (fastest > 1.0) {
    out.push_back(format("%s %s: a closed-loop mode with a time constant of %.3g s, shorter "
                         "than the %.3g s loop period: the design counts on a loop without delay "
                         "and rotors without lag; lower the weights that make it this fast",
                         axis, controller, dt / fastest, dt));
  }
}

}  // namespace

std::vector<std::string> design_flags(const RigDesign<double>& d, const RigConfig& cfg) {
  std::vector<std::string> out;
  const double dt = cfg.loop.period_s;
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const char* axis = kAxisNames[ua];
    const double authority = axis_torque_authority(cfg, a);
    flag(out, d.lqdg[ua], axis, "lqdg", authority, dt);
    flag(out, d.lqir[ua], axis, "lqir", authority, dt);
    flag(out, d.lqr[ua], axis, "lqr", authority, dt);
  }
  return out;
}

}  // namespace lqdg::host
