// The one design function lqdg-design's JSON reader calls (the problem check, run at parse time)
// instantiated for the fuzz targets, which build without the solvers' instances
// (src/design_instances_double.cpp compiles every solver, minutes under the fuzz flags).
#include "lqdg/design/riccati.hpp"

template lqdg::Status lqdg::detail::validate_problem<double, lqdg::Dyn, lqdg::Dyn, lqdg::Dyn>(
    const lqdg::RiccatiProblem<double, lqdg::Dyn, lqdg::Dyn, lqdg::Dyn>&, lqdg::Message&);
