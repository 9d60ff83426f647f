// Explicit instantiations of the loop's start-up (see include/lqdg/control/loop_instances.hpp). The
// solvers it calls are the extern instances of design_instances_{double,float}.cpp.
#include "lqdg/control/loop_instances.hpp"

template lqdg::LoopSetup<double> lqdg::make_loop_setup<double>(const lqdg::RigConfig&);
template lqdg::LoopSetup<float> lqdg::make_loop_setup<float>(const lqdg::RigConfig&);
