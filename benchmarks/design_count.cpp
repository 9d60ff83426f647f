// lqdg-design-count: runs N gain syntheses of the roll axis (or one of their parts) inside one
// non-inlined function, for callgrind to count: tools/scripts/count-design-instructions.sh runs
// it with --toggle-collect on that function and divides the instruction count by N.
//   lqdg-design-count design|design-float|zoh|solve|eig|stable [N]
//   design        ZOH + discrete Riccati solve + every check, double (what BM_DesignRollGame times)
//   design-float  the same in float (the Cortex-M4F scalar)
//   zoh           the exact zero-order hold alone (discretize_problem)
//   solve         the discrete solve and its checks alone, on the discretized model
//   eig           the eigenvalues of the two 3x3 closed loops (what the stability check cost
//                 while it was decided on eigenvalues)
//   stable        the two closed-loop stability decisions as the solver makes them now
//                 (detail::schur_stable, Jury's test)
#include <cstdio>
#include <string_view>

#include "count_args.hpp"
#include "lqdg/config/defaults.hpp"
#include "lqdg/design/instances.hpp"

namespace {

using Game = lqdg::RiccatiProblem<double, 3, 1, 1>;

template <typename S>
lqdg::RiccatiProblem<S, 3, 1, 1> roll_game() {
  const auto cfg = lqdg::default_rig_config();
  return lqdg::axis_game_model3<S>(static_cast<S>(cfg.rig.ixx), cfg.design.game[0]);
}

template <typename S>
[[gnu::noinline]] int lqdg_count_designs(const lqdg::RiccatiProblem<S, 3, 1, 1>& model, long n) {
  int ok = 0;
  for (long k = 0; k < n; ++k) ok += lqdg::design_discrete(model, S(0.002)).ok() ? 1 : 0;
  return ok;
}

[[gnu::noinline]] double lqdg_count_zohs(const Game& model, long n) {
  double sum = 0;
  Game d;
  for (long k = 0; k < n; ++k) {
    lqdg::discretize_problem(model, 0.002, d);
    sum += d.A(1, 0);
  }
  return sum;
}

[[gnu::noinline]] int lqdg_count_solves(const Game& disc, long n) {
  int ok = 0;
  for (long k = 0; k < n; ++k) ok += lqdg::solve_discrete(disc).ok() ? 1 : 0;
  return ok;
}

/// The two closed loops of the roll-axis game design, as the solver keeps them: A - BK + E Kd
/// and A - BK.
struct Loops {
  lqdg::WorkSquare<double> game, controller;
};

Loops loops() {
  Game d;
  lqdg::discretize_problem(roll_game<double>(), 0.002, d);
  const auto s = lqdg::solve_discrete(d);
  return {s.closed_loop, s.controller_loop};
}

[[gnu::noinline]] double lqdg_count_eigenvalues(const Loops& l, long n) {
  double sum = 0;
  lqdg::WorkCVector<double> ev;
  for (long k = 0; k < n; ++k) {
    lqdg::detail::eigenvalues<double>(l.game, ev);
    sum += ev(0).real();
    lqdg::detail::eigenvalues<double>(l.controller, ev);
    sum += ev(0).real();
  }
  return sum;
}

#ifdef LQDG_COUNT_STABLE
[[gnu::noinline]] int lqdg_count_stable(const Loops& l, long n) {
  Eigen::Matrix3d game = l.game, controller = l.controller;
  int ok = 0;
  for (long k = 0; k < n; ++k) {
    // The matrices may have changed, as far as the compiler knows: no hoisting out of the loop.
    asm volatile("" : : "g"(&game), "g"(&controller) : "memory");
    ok += lqdg::detail::schur_stable(game, lqdg::detail::stability_margin<double>()) ? 1 : 0;
    ok += lqdg::detail::schur_stable(controller, lqdg::detail::stability_margin<double>()) ? 1 : 0;
  }
  return ok;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  const auto args = lqdg::bench::count_args(argc, argv, "lqdg-design-count",
                                             {"design", "design-float", "zoh", "solve", "eig",
#ifdef LQDG_COUNT_STABLE
                                              "stable"
#endif
                                             });
  if (!args) return 2;
  const std::string_view what = args->mode;
  const long n = args->n;
  if (what == "design") {
    std::printf("%ld designs, %d ok\n", n, lqdg_count_designs(roll_game<double>(), n));
    return 0;
  }
  if (what == "design-float") {
    std::printf("%ld float designs, %d ok\n", n, lqdg_count_designs(roll_game<float>(), n));
    return 0;
  }
  if (what == "zoh") {
    std::printf("%ld ZOHs (%g)\n", n, lqdg_count_zohs(roll_game<double>(), n));
    return 0;
  }
  if (what == "solve") {
    Game d;
    lqdg::discretize_problem(roll_game<double>(), 0.002, d);
    std::printf("%ld solves, %d ok\n", n, lqdg_count_solves(d, n));
    return 0;
  }
  if (what == "eig") {
    std::printf("%ld eigenvalue pairs (%g)\n", n, lqdg_count_eigenvalues(loops(), n));
    return 0;
  }
#ifdef LQDG_COUNT_STABLE
  if (what == "stable") {
    std::printf("%ld stability pairs, %d stable\n", n, lqdg_count_stable(loops(), n));
    return 0;
  }
#endif
  return 2;  // not reached: count_args() takes only the modes above
}
