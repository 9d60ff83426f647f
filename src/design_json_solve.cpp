// lqdg-design solve and gamma on a parsed problem (design_json.hpp): the calls into the
// solvers, apart from the reader (design_json.cpp) so that the reader builds without them.
#include "lqdg/host/design_json.hpp"

#include "lqdg/host/text_format.hpp"

namespace lqdg::host::design_json {

namespace {

Error refuse(std::string message) { return Error{std::move(message)}; }

}  // namespace

Result<DynProblem> problem_to_solve(const DesignInput& in) {
  if (!in.dt) return in.problem;
  DynProblem out;
  if (!discretize_problem(in.problem, *in.dt, out)) {
    return refuse(format("cannot ZOH-discretize the model over dt = %g s (dt must be a positive "
                     "finite number and the model finite)",
                     *in.dt));
  }
  if (!all_finite(out.A) || !all_finite(out.B) || !all_finite(out.E)) {
    return refuse(format("the ZOH discretization over dt = %g s overflows (||A|| dt is far too "
                     "large); use a shorter dt or rescale the model",
                     *in.dt));
  }
  return out;
}

Json solve_to_json(const DesignInput& in, Status& status) {
  const Result<DynProblem> p = problem_to_solve(in);
  if (!p) {
    status = Status::invalid_input;
    return error_to_json(status, p.message());
  }
  const TimeDomain time = in.solved_time();
  const DynSolution sol = solve(*p, time);
  status = sol.status;
  return solution_to_json(sol, in.game, time);
}

Json gamma_to_json(const DesignInput& in, double rel_tol, Status& status) {
  status = Status::invalid_input;
  if (!in.game)
    return error_to_json(status, "gamma needs a game (\"kind\": \"game\" with E and Rd): it "
                                 "finds the smallest admissible scale of Rd");
  if (!(rel_tol >= 1e-12 && rel_tol <= 0.5))
    return error_to_json(status, format("the relative tolerance must be in [1e-12, 0.5], got %g",
                                        rel_tol));
  const Result<DynProblem> p = problem_to_solve(in);
  if (!p) return error_to_json(status, p.message());
  const ScaleResult<double> r = min_disturbance_scale(*p, in.solved_time(), rel_tol);
  status = r.status;
  if (r.status != Status::ok) return error_to_json(r.status, r.message.c_str());
  Json j = Json::object();
  j["s_min"] = r.s_min;
  j["solves"] = r.solves;
  return j;
}

}  // namespace lqdg::host::design_json
