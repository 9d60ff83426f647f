// The JSON face of the design core: design problems in, solutions out (lqdg-design solve and
// gamma, their tests, the fuzzer). The rig report is design_report.hpp, the generated gains
// header gains_header.hpp.
//
// Input (one problem, `lqdg-design solve` / `gamma`):
//   {"kind": "lqr"|"game", "time": "discrete"|"continuous",
//    "A": [[..]], "B": [[..]], "E": [[..]], "Q": [[..]], "R": [[..]], "Rd": [[..]], "dt": 0.002}
// Matrices are lists of rows. E and Rd are required for a game and refused for LQR. "dt" is
// only allowed with "time": "continuous": the model is then ZOH-discretized over dt and solved
// in discrete time. Anything else (unknown or duplicate keys, ragged rows, non-numbers, sizes
// above kMaxStates/kMaxInputs/kMaxDisturbances, ...) is Status::invalid_input with a message
// naming the key; the mathematical checks (shapes against each other, finiteness, symmetry,
// definiteness) are the core's own detail::validate_problem, run at parse time.
//
// Output: {"P", "K", "Kd" (games), "closed_loop_eigenvalues", "controller_eigenvalues",
//          "saddle_margin" (null for LQR), "residual", "iterations", "time"} or
//         {"error": to_string(status), "message": "..."}; see solution_to_json.
// Numbers are written with 17 significant digits (to_text), so every double round-trips.
//
// Nothing here throws to the caller: every function reports failures as values.
#pragma once

#include <cmath>
#include <complex>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "lqdg/design/instances.hpp"  // solvers instantiated once, in lqdg::design_instances
#include "lqdg/config/rig_config.hpp"
#include "lqdg/design/riccati.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host::design_json {

using Json = nlohmann::ordered_json;  ///< keeps the keys in the documented order
/// The tools' instantiation: bounded dynamic sizes, static storage (no heap in the solver).
using DynProblem = RiccatiProblem<double, Dyn, Dyn, Dyn>;
using DynSolution = RiccatiSolution<double, Dyn, Dyn, Dyn>;

/// One parsed design problem, exactly as given (continuous if "time" is continuous).
struct DesignInput {
  bool game = false;
  TimeDomain time = TimeDomain::discrete;  ///< "time" of the input
  std::optional<double> dt;                ///< ZOH step (only with a continuous model)
  DynProblem problem;                      ///< LQR: E is n x 0 and Rd 0 x 0

  /// The domain actually solved: discrete when a dt is given.
  [[nodiscard]] TimeDomain solved_time() const { return dt ? TimeDomain::discrete : time; }
};

/// Parses and validates JSON text (malformed JSON is reported with nlohmann's byte position).
/// Every refusal is Status::invalid_input in lqdg-design's output.
[[nodiscard]] Result<DesignInput> parse_design_input(std::string_view text);
/// Validates an already parsed JSON value.
[[nodiscard]] Result<DesignInput> design_input_from_json(const Json& j);

/// The input as JSON again (the inverse of parse_design_input, exact with to_text).
[[nodiscard]] Json input_to_json(const DesignInput& in);

/// The problem that is solved: `in.problem`, ZOH-discretized over dt when one is given; the
/// reason instead when the discretization is not finite (e.g. ||A|| dt far too large).
[[nodiscard]] Result<DynProblem> problem_to_solve(const DesignInput& in);

/// `lqdg-design solve`: the solution object or the error object. `status` gets the outcome.
[[nodiscard]] Json solve_to_json(const DesignInput& in, Status& status);

/// `lqdg-design gamma`: {"s_min", "solves"} or the error object (LQR input: invalid_input).
[[nodiscard]] Json gamma_to_json(const DesignInput& in, double rel_tol, Status& status);

/// {"error": to_string(s), "message": message}.
[[nodiscard]] Json error_to_json(Status s, std::string_view message);

/// JSON text with every floating-point number written with 17 significant digits, rows of
/// numbers on one line, objects indented by two spaces; non-finite numbers become null.
[[nodiscard]] std::string to_text(const Json& j);

// ---- matrices and solutions -------------------------------------------------------------

/// A matrix as a list of rows.
template <typename Derived>
Json matrix_to_json(const Eigen::MatrixBase<Derived>& m) {
  Json rows = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    Json row = Json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(static_cast<double>(m(i, j)));
    rows.push_back(std::move(row));
  }
  return rows;
}

/// A complex vector as a list of [re, im] pairs.
template <typename Derived>
Json eigenvalues_to_json(const Eigen::MatrixBase<Derived>& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    out.push_back(Json::array({static_cast<double>(v(i).real()), static_cast<double>(v(i).imag())}));
  return out;
}

/// A finite number, or null.
inline Json number_or_null(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

/// The solution object of a successful solve, or the error object of a failed one.
template <int N, int M, int D>
Json solution_to_json(const RiccatiSolution<double, N, M, D>& sol, bool game,
                      TimeDomain solved_time) {
  if (!sol.ok()) return error_to_json(sol.status, sol.message.c_str());
  Json j = Json::object();
  j["P"] = matrix_to_json(sol.P);
  j["K"] = matrix_to_json(sol.K);
  if (game) j["Kd"] = matrix_to_json(sol.Kd);
  j["closed_loop_eigenvalues"] = eigenvalues_to_json(sol.closed_loop_eigenvalues());
  j["controller_eigenvalues"] = eigenvalues_to_json(sol.controller_eigenvalues());
  j["saddle_margin"] = game ? number_or_null(sol.saddle_margin) : Json(nullptr);
  j["residual"] = number_or_null(sol.residual);
  j["iterations"] = sol.iterations;
  j["time"] = solved_time == TimeDomain::discrete ? "discrete" : "continuous";
  return j;
}

}  // namespace lqdg::host::design_json
