// Loads tests/data/riccati_reference.json (made by tools/python/make_riccati_reference.py with
// scipy / SLICOT) into the core's bounded-dynamic problem type. Test-only code.
#pragma once

#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lqdg/design/riccati.hpp"
#include "support/test_data.hpp"

namespace lqdg::test {

using DynProblem = RiccatiProblem<double, Dyn, Dyn, Dyn>;
using DynMatrix = BoundedMatrix<double, Dyn, Dyn, 2 * kMaxStates, 2 * kMaxStates>;

inline DynMatrix to_matrix(const nlohmann::json& rows) {
  const auto r = static_cast<Eigen::Index>(rows.size());
  const auto c = r > 0 ? static_cast<Eigen::Index>(rows[0].size()) : 0;
  DynMatrix m(r, c);
  for (Eigen::Index i = 0; i < r; ++i)
    for (Eigen::Index j = 0; j < c; ++j)
      m(i, j) = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].get<double>();
  return m;
}

struct ReferenceCase {
  std::string name;
  bool game = false;
  TimeDomain time = TimeDomain::discrete;
  double dt = 0.0;  ///< > 0: continuous model to discretize by ZOH, then a discrete solve
  DynProblem problem;
  DynMatrix P, K, Kd;
  double s_min = 0.0;  ///< gamma cases only
};

/// gtest prints a parameter in test names and failures; the case's name is what matters.
inline void PrintTo(const ReferenceCase& rc, std::ostream* os) { *os << rc.name; }

inline const nlohmann::json& reference_json() {
  static const nlohmann::json j = test_data_json("riccati_reference.json");
  return j;
}

inline ReferenceCase parse_case(const nlohmann::json& c) {
  ReferenceCase rc;
  rc.name = c.at("name").get<std::string>();
  rc.game = c.at("kind") == "game";
  rc.time = c.at("time") == "continuous" ? TimeDomain::continuous : TimeDomain::discrete;
  if (c.contains("dt")) rc.dt = c.at("dt").get<double>();
  auto& p = rc.problem;
  p.A = to_matrix(c.at("A"));
  p.B = to_matrix(c.at("B"));
  p.Q = to_matrix(c.at("Q"));
  p.R = to_matrix(c.at("R"));
  if (rc.game) {
    p.E = to_matrix(c.at("E"));
    p.Rd = to_matrix(c.at("Rd"));
  } else {
    p.E.resize(p.A.rows(), 0);
    p.Rd.resize(0, 0);
  }
  if (c.contains("P")) rc.P = to_matrix(c.at("P"));
  if (c.contains("K")) rc.K = to_matrix(c.at("K"));
  if (c.contains("Kd")) rc.Kd = to_matrix(c.at("Kd"));
  if (c.contains("s_min")) rc.s_min = c.at("s_min").get<double>();
  return rc;
}

inline std::vector<ReferenceCase> reference_cases(const char* section) {
  std::vector<ReferenceCase> out;
  for (const auto& c : reference_json().at(section)) out.push_back(parse_case(c));
  return out;
}

/// The problem to solve and the domain to solve it in (ZOH first when the case has a dt).
inline DynProblem solved_problem(const ReferenceCase& rc, TimeDomain& time) {
  time = rc.time;
  if (rc.dt > 0.0) {
    DynProblem d;
    if (!discretize_problem(rc.problem, rc.dt, d)) throw std::runtime_error("bad dt");
    time = TimeDomain::discrete;
    return d;
  }
  return rc.problem;
}

/// max |a - b| / max(max |b|, tiny).
template <typename A, typename B>
double rel_error(const A& a, const B& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e300;
  if (b.size() == 0) return 0.0;
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

}  // namespace lqdg::test
