// Exact discrete H∞ norms, the LQIR-DG certificate and the loop margins
// (lqdg/host/robustness.hpp; the methods and their citations are in its comment).
#include "lqdg/host/robustness.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include "lqdg/design/delay_model.hpp"
#include "lqdg/design/instances.hpp"

namespace lqdg::host {

namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using cd = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;

double spectral_radius(const MatrixXd& a) {
  if (a.rows() == 0) return 0.0;
  Eigen::EigenSolver<MatrixXd> es(a, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

/// G(e^{jθ}) of a discrete system.
MatrixXcd response(const StateSpace& g, double theta) {
  const cd z = std::polar(1.0, theta);
  const Eigen::Index n = g.A.rows();
  if (n == 0) return g.D.cast<cd>();
  MatrixXcd m = -g.A.cast<cd>();
  m.diagonal().array() += z;
  return g.C.cast<cd>() * m.partialPivLu().solve(g.B.cast<cd>()) + g.D.cast<cd>();
}

double sigma_of(const MatrixXcd& m) {
  if (m.size() == 0) return 0.0;
  if (m.cols() == 1) return m.norm();
  if (m.rows() == 1) return m.norm();
  Eigen::JacobiSVD<MatrixXcd> svd(m);
  return svd.singularValues()(0);
}

/// Golden-section search for the largest σ on [a, b] around a grid maximum.
double refine_peak(const StateSpace& g, double a, double b, double& best_theta) {
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - gr * (b - a), d = a + gr * (b - a);
  double fc = sigma_max(g, c), fd = sigma_max(g, d);
  for (int i = 0; i < 80 && (b - a) > 1e-15 * std::max(1.0, b); ++i) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - gr * (b - a);
      fc = sigma_max(g, c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + gr * (b - a);
      fd = sigma_max(g, d);
    }
  }
  best_theta = fc > fd ? c : d;
  return std::max(fc, fd);
}

}  // namespace

double sigma_max(const StateSpace& g, double theta) { return sigma_of(response(g, theta)); }

HinfNorm hinf_norm(const StateSpace& g, double dt) {
  HinfNorm out;
  const Eigen::Index n = g.A.rows(), m = g.B.cols(), p = g.C.rows();
  out.spectral_radius = spectral_radius(g.A);
  if (!(out.spectral_radius < 1.0)) return out;  // unstable (or marginal): infinite
  out.stable = true;
  if (n == 0) {
    out.value = out.upper = sigma_of(g.D.cast<cd>());
    return out;
  }
  // Bilinear map to continuous time: z = (1 + s)/(1 − s).
  const MatrixXd I = MatrixXd::Identity(n, n);
  const Eigen::PartialPivLU<MatrixXd> ap(g.A + I);
  const MatrixXd inv = ap.inverse();
  const MatrixXd Ac = inv * (g.A - I);
  const MatrixXd Bc = std::sqrt(2.0) * inv * g.B;
  const MatrixXd Cc = std::sqrt(2.0) * g.C * inv;
  const MatrixXd Dc = g.D - g.C * inv * g.B;

  // Start: the larger of σ at θ = 0, θ = π and at the frequencies of the lightly damped poles.
  double lb = 0.0, best = 0.0;
  std::vector<double> trial{0.0, kPi};
  Eigen::EigenSolver<MatrixXd> es(g.A, false);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double th = std::abs(std::arg(es.eigenvalues()(i)));
    trial.push_back(th);
  }
  for (int i = 1; i <= 64; ++i) trial.push_back(kPi * std::pow(1e-6, 1.0 - i / 64.0));
  for (const double th : trial) {
    const double s = sigma_max(g, th);
    if (s > lb) {
      lb = s;
      best = th;
    }
  }
  const double tol = 1e-10;
  const MatrixXd Dt = Dc.transpose();
  for (int it = 0; it < 60; ++it) {
    out.iterations = it + 1;
    const double gam = (1.0 + 2.0 * tol) * lb;
    const MatrixXd R = Dt * Dc - gam * gam * MatrixXd::Identity(m, m);
    const MatrixXd S = Dc * Dt - gam * gam * MatrixXd::Identity(p, p);
    const MatrixXd Ri = R.inverse(), Si = S.inverse();
    MatrixXd H(2 * n, 2 * n);
    H.topLeftCorner(n, n) = Ac - Bc * Ri * Dt * Cc;
    H.topRightCorner(n, n) = -gam * Bc * Ri * Bc.transpose();
    H.bottomLeftCorner(n, n) = gam * Cc.transpose() * Si * Cc;
    H.bottomRightCorner(n, n) = -Ac.transpose() + Cc.transpose() * Dc * Ri * Bc.transpose();
    Eigen::EigenSolver<MatrixXd> hs(H, false);
    const double scale = std::max(1.0, H.cwiseAbs().maxCoeff());
    std::vector<double> w;
    for (Eigen::Index i = 0; i < 2 * n; ++i) {
      const cd l = hs.eigenvalues()(i);
      if (std::abs(l.real()) < 1e-7 * std::max(scale, std::abs(l)) && l.imag() >= 0.0) w.push_back(l.imag());
    }
    if (w.empty()) {
      out.upper = gam;
      break;
    }
    std::sort(w.begin(), w.end());
    double improved = lb;
    const auto consider = [&](double omega) {
      const double th = 2.0 * std::atan(omega);
      const double s = sigma_max(g, th);
      if (s > improved) {
        improved = s;
        best = th;
      }
    };
    if (w.size() == 1) consider(w[0]);
    for (std::size_t i = 0; i + 1 < w.size(); ++i) consider(0.5 * (w[i] + w[i + 1]));
    if (!(improved > lb * (1.0 + tol))) {  // the level set did not rise: converged numerically
      out.upper = gam;
      lb = std::max(lb, improved);
      break;
    }
    lb = improved;
  }
  // Local refinement of the peak (its frequency to more digits; the value can only grow).
  const double half = std::max(1e-9, 1e-3 * std::max(best, 1e-6));
  double th = best;
  const double v = refine_peak(g, std::max(0.0, best - half), std::min(kPi, best + half), th);
  if (v > lb) {
    lb = v;
    best = th;
  }
  out.value = lb;
  if (out.upper < lb) out.upper = lb;
  out.theta = best;
  out.freq_hz = best / (2.0 * kPi * dt);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Margins

namespace {

cd loop_at(const StateSpace& l, double theta) { return response(l, theta)(0, 0); }

/// Bisection of f on [a, b] with a sign change.
template <typename F>
double bisect(F f, double a, double b) {
  double fa = f(a);
  for (int i = 0; i < 60; ++i) {
    const double c = 0.5 * (a + b);
    const double fc = f(c);
    if ((fc < 0.0) == (fa < 0.0)) {
      a = c;
      fa = fc;
    } else {
      b = c;
    }
  }
  return 0.5 * (a + b);
}

}  // namespace

LoopMargins loop_margins(const StateSpace& l, double dt) {
  LoopMargins out;
  const Eigen::Index n = l.A.rows();
  // Closed loop 1 + L: A − B (1 + D)^-1 C.
  const double d = l.D(0, 0);
  MatrixXd acl = l.A - l.B * (1.0 / (1.0 + d)) * l.C;
  out.stable = n == 0 || spectral_radius(acl) < 1.0;
  // A dense grid in θ: log-spaced from 1e-6 rad per sample, plus linear near π.
  std::vector<double> grid;
  const int kLog = 6000;
  for (int i = 0; i <= kLog; ++i) grid.push_back(kPi * std::pow(1e-7, 1.0 - double(i) / kLog));
  std::vector<cd> L(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) L[i] = loop_at(l, grid[i]);
  const auto to_hz = [dt](double th) { return th / (2.0 * kPi * dt); };
  const auto im = [&](double th) { return loop_at(l, th).imag(); };
  const auto mag1 = [&](double th) { return std::abs(loop_at(l, th)) - 1.0; };
  double gm_up = LoopMargins::kInf, gm_down = 0.0;
  bool have_down = false;
  const auto phase_crossing = [&](double th) {
    const cd v = loop_at(l, th);
    if (!(v.real() < 0.0)) return;
    const double k = -1.0 / v.real();  // gain factor that puts L on −1
    if (k > 1.0) {
      if (k < gm_up) {
        gm_up = k;
        out.gm_up_hz = to_hz(th);
      }
    } else if (!have_down || k > gm_down) {
      gm_down = k;
      have_down = true;
      out.gm_down_hz = to_hz(th);
    }
  };
  double pm = LoopMargins::kInf, dm = LoopMargins::kInf;
  const auto gain_crossing = [&](double th) {
    const cd v = loop_at(l, th);
    const double ph = std::arg(v) * 180.0 / kPi;  // (−180, 180]
    const double margin = 180.0 + ph > 180.0 ? ph - 180.0 : 180.0 + ph;
    if (std::abs(margin) < std::abs(pm)) {
      pm = margin;
      out.pm_hz = to_hz(th);
    }
    const double omega = th / dt;
    if (margin > 0.0 && omega > 0.0) dm = std::min(dm, margin * kPi / 180.0 / omega);
    if (margin <= 0.0) dm = 0.0;
  };
  for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
    if ((L[i].imag() < 0.0) != (L[i + 1].imag() < 0.0)) phase_crossing(bisect(im, grid[i], grid[i + 1]));
    if ((std::abs(L[i]) < 1.0) != (std::abs(L[i + 1]) < 1.0))
      gain_crossing(bisect(mag1, grid[i], grid[i + 1]));
  }
  // θ = π: L is real there.
  if (std::abs(L.back().imag()) < 1e-12 * std::max(1.0, std::abs(L.back()))) phase_crossing(kPi);
  out.gm_up_db = std::isfinite(gm_up) ? 20.0 * std::log10(gm_up) : LoopMargins::kInf;
  out.gm_down_db = have_down ? 20.0 * std::log10(gm_down) : -LoopMargins::kInf;
  out.pm_deg = pm;
  out.delay_margin_ms = std::isfinite(dm) ? 1e3 * dm : LoopMargins::kInf;
  if (!out.stable) {
    out.delay_margin_ms = 0.0;
    return out;
  }
  // Disk margin: α = 2 / max |(1 − L)/(1 + L)|, the maximum by H∞ of that system.
  StateSpace st;
  st.A = acl;
  st.B = l.B * (1.0 / (1.0 + d));
  st.C = -2.0 / (1.0 + d) * l.C;
  st.D = MatrixXd::Constant(1, 1, (1.0 - d) / (1.0 + d));
  const HinfNorm h = hinf_norm(st, dt);
  out.disk_alpha = h.stable && h.value > 0.0 ? 2.0 / h.value : 0.0;
  out.disk_hz = h.freq_hz;
  const double a = out.disk_alpha;
  out.disk_gm_db = a < 2.0 ? 20.0 * std::log10((2.0 + a) / (2.0 - a)) : LoopMargins::kInf;
  out.disk_pm_deg = 2.0 * std::atan(a / 2.0) * 180.0 / kPi;
  return out;
}

// ---------------------------------------------------------------------------------------------
// The axis loops

StateSpace axis_plant(const AxisLoopModel& m) {
  StateSpace p;
  if (m.delay > 0.0 && m.tau > 0.0) {
    DelayAxis<double> ax{m.inertia, m.tau, m.delay, m.dt, false};
    RiccatiProblem<double, Dyn, Dyn, Dyn> prob;
    TorqueRow<double> row;
    const double q[3] = {0.0, 0.0, 0.0};
    if (delay_aware_problem(ax, q, 1.0, 1.0, true, prob, row)) {
      const Eigen::Index n = prob.A.rows();
      p.A = prob.A;
      p.B.resize(n, 2);
      p.B.col(0) = prob.B.col(0);
      p.B.col(1) = prob.E.col(0);
      p.C = MatrixXd::Zero(2, n);
      p.C(0, 0) = 1.0;
      p.C(1, 1) = 1.0;
      p.D = MatrixXd::Zero(2, 2);
      return p;
    }
  }
  // The double integrator, ZOH (torque at once, no delay): x = [rate, angle].
  const double h = m.dt, I = m.inertia;
  p.A = MatrixXd::Zero(2, 2);
  p.A << 1.0, 0.0, h, 1.0;
  p.B = MatrixXd::Zero(2, 2);
  p.B << h / I, h / I, h * h / (2.0 * I), h * h / (2.0 * I);
  p.C = MatrixXd::Identity(2, 2);
  p.D = MatrixXd::Zero(2, 2);
  return p;
}

StateSpace axis_controller(const AxisGains<double>& g, ControllerKind k) {
  const std::array<double, kAxisGainCount>& K =
      k == ControllerKind::lqdg ? g.lqdg : (k == ControllerKind::lqir ? g.lqir : g.lqr);
  const bool integ = integrates(k);
  const int m = g.history;
  const int nz = integ ? 1 : 0;
  const int nt = m > 0 ? 1 : 0;
  const int n = nz + nt + m;
  const int iz = 0, it = nz, ih = nz + nt;  // state indices
  StateSpace c;
  c.A = MatrixXd::Zero(n, n);
  c.B = MatrixXd::Zero(n, 2);
  c.C = MatrixXd::Zero(1, n);
  c.D = MatrixXd::Zero(1, 2);
  // u = −k0 rate − k1 angle − k2 z − k3 T̂ − Σ k_{4+i} h_{i+1}
  c.D(0, 0) = -K[0];
  c.D(0, 1) = -K[1];
  if (integ) c.C(0, iz) = -K[2];
  if (m > 0) {
    c.C(0, it) = -K[3];
    for (int i = 0; i < m; ++i) c.C(0, ih + i) = -K[static_cast<std::size_t>(4 + i)];
  }
  if (integ) {
    c.A(iz, iz) = 1.0;
    c.B(iz, 0) = g.i_rate;
    c.B(iz, 1) = g.i_angle;
  }
  if (m > 0) {
    // T̂+ = a T̂ + b_recent (m ≥ 2 ? h_{m−1} : u) + b_old h_m;  h_1+ = u;  h_{i+1}+ = h_i
    c.A(it, it) = g.torque_a;
    c.A(it, ih + m - 1) += g.torque_old;
    if (m >= 2) {
      c.A(it, ih + m - 2) += g.torque_recent;
    } else {
      c.A.row(it) += g.torque_recent * c.C.row(0);
      c.B.row(it) += g.torque_recent * c.D.row(0);
    }
    c.A.row(ih) += c.C.row(0);
    c.B.row(ih) += c.D.row(0);
    for (int i = 1; i < m; ++i) c.A(ih + i, ih + i - 1) = 1.0;
  }
  return c;
}

AxisRobustness analyse_axis(const AxisLoopModel& model, const AxisGains<double>& g,
                            ControllerKind k, const std::array<double, 3>& q, double r) {
  AxisRobustness out;
  const StateSpace p = axis_plant(model);
  const StateSpace c = axis_controller(g, k);
  const Eigen::Index np = p.A.rows(), nk = c.A.rows(), n = np + nk;
  // Closed loop, input d: x_p+ = A x_p + B_u u + B_d d, u = C_k x_k + D_k C_p x_p (D_p = 0),
  // x_k+ = A_k x_k + B_k C_p x_p.
  const MatrixXd Bu = p.B.col(0), Bd = p.B.col(1);
  MatrixXd A = MatrixXd::Zero(n, n);
  A.topLeftCorner(np, np) = p.A + Bu * c.D * p.C;
  if (nk > 0) {
    A.topRightCorner(np, nk) = Bu * c.C;
    A.bottomLeftCorner(nk, np) = c.B * p.C;
    A.bottomRightCorner(nk, nk) = c.A;
  }
  MatrixXd B = MatrixXd::Zero(n, 1);
  B.topRows(np) = Bd;
  MatrixXd U(1, n);  // u as a function of the closed-loop state
  U.leftCols(np) = c.D * p.C;
  if (nk > 0) U.rightCols(nk) = c.C;
  const bool integ = integrates(k);
  StateSpace perf;
  perf.A = A;
  perf.B = B;
  perf.C = MatrixXd::Zero(integ ? 4 : 3, n);
  perf.C(0, 0) = std::sqrt(q[0]);
  perf.C(1, 1) = std::sqrt(q[1]);
  if (integ) perf.C(2, np) = std::sqrt(q[2]);  // the integrator is the controller's first state
  perf.C.row(integ ? 3 : 2) = std::sqrt(r) * U;
  perf.D = MatrixXd::Zero(perf.C.rows(), 1);
  out.perf = hinf_norm(perf, model.dt);
  StateSpace ang;
  ang.A = A;
  ang.B = B;
  ang.C = MatrixXd::Zero(1, n);
  ang.C(0, 1) = 1.0;
  ang.D = MatrixXd::Zero(1, 1);
  out.angle = hinf_norm(ang, model.dt);
  // Return ratio at the plant input: L = −C(z) P_u(z), states [x_p, x_k].
  StateSpace l;
  l.A = MatrixXd::Zero(n, n);
  l.A.topLeftCorner(np, np) = p.A;
  if (nk > 0) {
    l.A.bottomLeftCorner(nk, np) = c.B * p.C;
    l.A.bottomRightCorner(nk, nk) = c.A;
  }
  l.B = MatrixXd::Zero(n, 1);
  l.B.topRows(np) = Bu;
  l.C = -U;
  l.D = MatrixXd::Zero(1, 1);
  out.margins = loop_margins(l, model.dt);
  return out;
}

RigRobustness analyse_rig(const RigConfig& cfg, const LoopSetup<double>& setup, double tau,
                          double latency) {
  RigRobustness out;
  if (!setup.gains_ok) return out;
  out.ok = true;
  const double t = std::isfinite(tau) ? tau : cfg.design.rotor_tau_s;
  const double lat = std::isfinite(latency) ? latency : cfg.design.sensor_latency_s;
  const bool delay_aware = cfg.design.model == DesignModel::delay_aware;
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    AxisLoopModel real{cfg.rig.inertia(static_cast<Axis>(a)), t, cfg.loop.period_s + lat,
                       cfg.loop.period_s};
    AxisLoopModel design = real;
    if (delay_aware) {
      design.tau = cfg.design.rotor_tau_s;
      design.delay = cfg.loop.period_s + cfg.design.sensor_latency_s;
    } else {
      design.tau = 0.0;
      design.delay = 0.0;
    }
    out.real_model[ua] = real;
    out.design_model[ua] = design;
    const GameAxisWeights& gw = cfg.design.game[ua];
    const LqrAxisWeights& lw = cfg.design.lqr[ua];
    const std::array<double, 3> qg{gw.q[0], gw.q[1], gw.q[2]};
    const std::array<double, 3> ql{lw.q[0], lw.q[1], 0.0};
    for (std::size_t c = 0; c < kAnalysedControllers.size(); ++c) {
      const ControllerKind k = kAnalysedControllers[c];
      const bool lqr = k == ControllerKind::lqr;
      out.real[ua][c] = analyse_axis(real, setup.gains[ua], k, lqr ? ql : qg, lqr ? lw.r : gw.r);
      out.design[ua][c] =
          analyse_axis(design, setup.gains[ua], k, lqr ? ql : qg, lqr ? lw.r : gw.r);
    }
    out.bound[ua] = std::sqrt(gw.rd);
    const HinfNorm& h = out.design[ua][0].perf;
    out.certified[ua] = h.stable && h.upper <= out.bound[ua];
  }
  return out;
}

}  // namespace lqdg::host
