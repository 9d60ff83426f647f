// Outcome codes of the design computations (Riccati solvers, structure checks, bisection).
// Errors are values: the core never throws. The text that goes with a code is a lqdg::Message
// (base/message.hpp).
#pragma once

#include "lqdg/base/message.hpp"

namespace lqdg {

/// Outcome of a design computation. Errors are values: the core never throws.
enum class Status : unsigned char {
  ok = 0,
  invalid_input,        ///< dimensions, symmetry, definiteness, NaN/inf, dt
  not_stabilizable,     ///< an unstable mode of A cannot be reached by B
  not_detectable,       ///< an unstable mode of A is invisible in the cost Q
  no_saddle_point,      ///< the game has no saddle point: R_d too small (or dt too long)
  not_converged,        ///< the Riccati iteration did not converge within its budget
  unstable_closed_loop, ///< the computed gain does not stabilize the model
  residual_too_large,   ///< the computed P does not satisfy the Riccati equation
};

/// The stable, machine-readable name of a status (used as "error" in lqdg-design's JSON).
constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::invalid_input: return "invalid_input";
    case Status::not_stabilizable: return "not_stabilizable";
    case Status::not_detectable: return "not_detectable";
    case Status::no_saddle_point: return "no_saddle_point";
    case Status::not_converged: return "not_converged";
    case Status::unstable_closed_loop: return "unstable_closed_loop";
    case Status::residual_too_large: return "residual_too_large";
  }
  return "unknown";
}

}  // namespace lqdg
