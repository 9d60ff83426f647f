// Explicit-instantiation declarations of the design functions for the problem shapes the
// project uses. A translation unit that includes this header (and links lqdg::design_instances,
// built from src/design_instances_double.cpp and src/design_instances_float.cpp) does not
// instantiate the solvers itself: Eigen's decompositions are template-heavy, and compiling them
// once per build instead of once per test or tool keeps the build within CI's budget. Purely a
// build-time measure: the core stays header-only, and code that does not include this header
// instantiates what it uses as usual.
#pragma once

#include "lqdg/design/axis_design.hpp"
#include "lqdg/design/riccati.hpp"

// X(S, N, M, D) for every instantiated shape.
#define LQDG_DESIGN_SHAPES(X) \
  X(double, ::lqdg::Dyn, ::lqdg::Dyn, ::lqdg::Dyn) \
  X(double, 3, 1, 1)                             \
  X(double, 3, 1, 0)                             \
  X(double, 2, 1, 0)                             \
  X(float, 3, 1, 1)                              \
  X(float, 3, 1, 0)                              \
  X(float, 2, 1, 0)

#define LQDG_DESIGN_INSTANCE(EXTERN, S, N, M, D)                                            \
  EXTERN template ::lqdg::RiccatiSolution<S, N, M, D> lqdg::solve_discrete<S, N, M, D>(    \
      const ::lqdg::RiccatiProblem<S, N, M, D>&, const ::lqdg::SolveOptions<S>&);           \
  EXTERN template ::lqdg::RiccatiSolution<S, N, M, D> lqdg::solve_continuous<S, N, M, D>(  \
      const ::lqdg::RiccatiProblem<S, N, M, D>&, const ::lqdg::SolveOptions<S>&);           \
  EXTERN template ::lqdg::RiccatiSolution<S, N, M, D> lqdg::solve<S, N, M, D>(             \
      const ::lqdg::RiccatiProblem<S, N, M, D>&, ::lqdg::TimeDomain,                         \
      const ::lqdg::SolveOptions<S>&);                                                       \
  EXTERN template bool lqdg::discretize_problem<S, N, M, D>(                                 \
      const ::lqdg::RiccatiProblem<S, N, M, D>&, S, ::lqdg::RiccatiProblem<S, N, M, D>&);    \
  EXTERN template ::lqdg::RiccatiSolution<S, N, M, D> lqdg::design_discrete<S, N, M, D>(   \
      const ::lqdg::RiccatiProblem<S, N, M, D>&, S, const ::lqdg::SolveOptions<S>&);        \
  EXTERN template ::lqdg::ScaleResult<S> lqdg::min_disturbance_scale<S, N, M, D>(           \
      const ::lqdg::RiccatiProblem<S, N, M, D>&, ::lqdg::TimeDomain, S,                      \
      const ::lqdg::SolveOptions<S>&);                                                       \
  EXTERN template ::lqdg::Status lqdg::detail::validate_problem<S, N, M, D>(                 \
      const ::lqdg::RiccatiProblem<S, N, M, D>&, ::lqdg::Message&);

#define LQDG_DECLARE_DESIGN_INSTANCE(S, N, M, D) LQDG_DESIGN_INSTANCE(extern, S, N, M, D)

LQDG_DESIGN_SHAPES(LQDG_DECLARE_DESIGN_INSTANCE)
// The eigenvalues behind RiccatiSolution::closed_loop_eigenvalues() / controller_eigenvalues(),
// which the reports and tools call: Eigen's EigenSolver compiled once per scalar type.
extern template bool lqdg::detail::eigenvalues<double>(const lqdg::WorkSquare<double>&,
                                                       lqdg::WorkCVector<double>&);
extern template bool lqdg::detail::eigenvalues<float>(const lqdg::WorkSquare<float>&,
                                                      lqdg::WorkCVector<float>&);
extern template lqdg::RigDesign<double> lqdg::design_rig<double>(const lqdg::RigConfig&, bool);
extern template lqdg::RigDesign<float> lqdg::design_rig<float>(const lqdg::RigConfig&, bool);
