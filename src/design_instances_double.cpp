// Explicit instantiations of the design functions (see include/lqdg/design/instances.hpp).
// Split over two files so that the two halves compile in parallel.
#include "lqdg/design/instances.hpp"

#define LQDG_DEFINE_DOUBLE(S, N, M, D) LQDG_DESIGN_INSTANCE_IF_DOUBLE_##S(N, M, D)
#define LQDG_DESIGN_INSTANCE_IF_DOUBLE_double(N, M, D) LQDG_DESIGN_INSTANCE(, double, N, M, D)
#define LQDG_DESIGN_INSTANCE_IF_DOUBLE_float(N, M, D)
LQDG_DESIGN_SHAPES(LQDG_DEFINE_DOUBLE)
template lqdg::RigDesign<double> lqdg::design_rig<double>(const lqdg::RigConfig&, bool);
template bool lqdg::detail::eigenvalues<double>(const lqdg::WorkSquare<double>&,
                                                lqdg::WorkCVector<double>&);
