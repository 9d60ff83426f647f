// Explicit instantiations of the design functions (see include/lqdg/design/instances.hpp):
// the single-precision shapes (the Cortex-M4F build's scalar), compiled beside the double ones.
#include "lqdg/design/instances.hpp"

#define LQDG_DEFINE_FLOAT(S, N, M, D) LQDG_DESIGN_INSTANCE_IF_FLOAT_##S(N, M, D)
#define LQDG_DESIGN_INSTANCE_IF_FLOAT_float(N, M, D) LQDG_DESIGN_INSTANCE(, float, N, M, D)
#define LQDG_DESIGN_INSTANCE_IF_FLOAT_double(N, M, D)
LQDG_DESIGN_SHAPES(LQDG_DEFINE_FLOAT)
template lqdg::RigDesign<float> lqdg::design_rig<float>(const lqdg::RigConfig&, bool);
template bool lqdg::detail::eigenvalues<float>(const lqdg::WorkSquare<float>&,
                                                lqdg::WorkCVector<float>&);
