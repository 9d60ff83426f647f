// Explicit-instantiation declarations of the loop's start-up (make_loop_setup) for double and
// float, on top of the design instances (design/instances.hpp explains why). Defined in
// src/loop_instances.cpp, part of lqdg::design_instances; kept apart from the solver
// instances so that a change to the loop's headers does not recompile the solvers.
#pragma once

#include "lqdg/design/instances.hpp"
#include "lqdg/control/loop_setup.hpp"

extern template lqdg::LoopSetup<double> lqdg::make_loop_setup<double>(const lqdg::RigConfig&);
extern template lqdg::LoopSetup<float> lqdg::make_loop_setup<float>(const lqdg::RigConfig&);
