// JSON <-> design problem / solution conversion for lqdg-design (see design_json.hpp).
#include "lqdg/host/design_json.hpp"

#include "lqdg/host/text_format.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <exception>
#include <vector>

namespace lqdg::host::design_json {

namespace {

/// A short, always valid UTF-8 rendering of a JSON value for error messages.
std::string shown(const Json& v) {
  std::string s = v.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (s.size() > 40) {
    s.resize(37);
    // Do not cut a UTF-8 sequence in half.
    while (!s.empty() && (static_cast<unsigned char>(s.back()) & 0xC0U) == 0x80U) s.pop_back();
    if (!s.empty() && (static_cast<unsigned char>(s.back()) & 0x80U) != 0U) s.pop_back();
    s += "...";
  }
  return s;
}

/// "a string \"x\"", "a number 3", "an object", ...
std::string described(const Json& v) {
  if (v.is_array()) return "a list";
  if (v.is_object()) return "an object";
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean " + shown(v);
  if (v.is_string()) return "a string " + shown(v);
  return "a number " + shown(v);
}

constexpr std::array<const char*, 9> kKeys{"kind", "time", "A", "B", "E", "Q", "R", "Rd", "dt"};
constexpr const char* kKeyList = "kind, time, A, B, E, Q, R, Rd, dt";

/// Reads a list of rows into a bounded matrix, checking its shape against the storage bounds
/// before touching the matrix (the shapes against each other are validate_problem's job).
template <typename Mat>
bool read_matrix(const Json& obj, const char* key, const char* row_what, const char* col_what,
                 Mat& out, std::string& err) {
  constexpr int kMaxRows = Mat::MaxRowsAtCompileTime;
  constexpr int kMaxCols = Mat::MaxColsAtCompileTime;
  const Json& v = obj.find(key).value();
  if (!v.is_array()) {
    if (v.is_number())
      err = format("\"%s\" must be a list of rows; write a 1x1 matrix as [[%s]]", key,
                   shown(v).c_str());
    else
      err = format("\"%s\" must be a list of rows such as [[1, 0], [0, 1]], got %s", key,
                   described(v).c_str());
    return false;
  }
  if (v.empty()) {
    err = format("\"%s\" is empty: it needs at least one row", key);
    return false;
  }
  const std::size_t rows = v.size();
  if (rows > static_cast<std::size_t>(kMaxRows)) {
    err = format("\"%s\" has %zu rows; at most %d %s are supported", key, rows, kMaxRows,
                 row_what);
    return false;
  }
  std::size_t cols = 0;
  for (std::size_t i = 0; i < rows; ++i) {
    const Json& row = v[i];
    if (!row.is_array()) {
      err = format("\"%s\" row %zu must be a list of numbers, got %s", key, i,
                   described(row).c_str());
      return false;
    }
    if (i == 0) {
      cols = row.size();
      if (cols == 0) {
        err = format("\"%s\" row 0 is empty: every row needs at least one entry", key);
        return false;
      }
      if (cols > static_cast<std::size_t>(kMaxCols)) {
        err = format("\"%s\" has %zu columns; at most %d %s are supported", key, cols, kMaxCols,
                     col_what);
        return false;
      }
    } else if (row.size() != cols) {
      err = format("\"%s\" has ragged rows: row %zu has length %zu but row 0 has length %zu "
                   "(every row must have the same length)",
                   key, i, row.size(), cols);
      return false;
    }
    for (std::size_t j = 0; j < cols; ++j) {
      if (!row[j].is_number()) {
        err = format("\"%s\"[%zu][%zu] must be a number, got %s", key, i, j,
                     described(row[j]).c_str());
        return false;
      }
    }
  }
  out.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j)
      out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = v[i][j].get<double>();
  return true;
}

/// Every refusal of the input is Status::invalid_input; the message says what and where.
Error refuse(std::string message) { return Error{std::move(message)}; }

Result<DesignInput> parse_object(const Json& j) {
  if (!j.is_object())
    return refuse("the input must be a JSON object {\"kind\": ..., \"time\": ..., \"A\": ..., "
                  "...}, got " + described(j));
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (std::none_of(kKeys.begin(), kKeys.end(), [&](const char* k) { return it.key() == k; }))
      return refuse(format("unknown key %s (allowed: %s)", shown(Json(it.key())).c_str(),
                           kKeyList));
  }
  DesignInput in;

  const auto kind = j.find("kind");
  if (kind == j.end()) return refuse("missing key \"kind\" (\"lqr\" or \"game\")");
  if (*kind == "lqr") {
    in.game = false;
  } else if (*kind == "game") {
    in.game = true;
  } else {
    return refuse("\"kind\" must be \"lqr\" or \"game\", got " + described(*kind));
  }

  const auto domain = j.find("time");
  if (domain == j.end()) return refuse("missing key \"time\" (\"discrete\" or \"continuous\")");
  if (*domain == "discrete") {
    in.time = TimeDomain::discrete;
  } else if (*domain == "continuous") {
    in.time = TimeDomain::continuous;
  } else {
    return refuse("\"time\" must be \"discrete\" or \"continuous\", got " + described(*domain));
  }

  for (const char* k : {"E", "Rd"}) {
    const bool has = j.contains(k);
    if (in.game && !has)
      return refuse(format("missing key \"%s\": a game needs %s", k,
                           k[0] == 'E' ? "the disturbance matrix E (n x D)"
                                       : "the disturbance weight Rd (D x D)"));
    if (!in.game && has)
      return refuse(format("\"%s\" is only allowed with \"kind\": \"game\" (an LQR problem has "
                           "no disturbance channel)",
                           k));
  }

  if (const auto dt = j.find("dt"); dt != j.end()) {
    if (in.time == TimeDomain::discrete)
      return refuse("\"dt\" is only allowed with \"time\": \"continuous\" (the continuous model "
                    "is then ZOH-discretized over dt); a discrete model already has its step");
    if (!dt->is_number()) return refuse("\"dt\" must be a number of seconds, got " + described(*dt));
    const double v = dt->get<double>();
    if (!(v > 0.0) || !std::isfinite(v))
      return refuse(format("\"dt\" must be a positive finite number of seconds, got %g", v));
    in.dt = v;
  }

  for (const char* k : {"A", "B", "Q", "R"})
    if (!j.contains(k)) return refuse(format("missing key \"%s\"", k));

  DynProblem& p = in.problem;
  std::string err;
  if (!read_matrix(j, "A", "states", "states", p.A, err) ||
      !read_matrix(j, "B", "states", "inputs", p.B, err) ||
      (in.game && !read_matrix(j, "E", "states", "disturbance channels", p.E, err)) ||
      !read_matrix(j, "Q", "states", "states", p.Q, err) ||
      !read_matrix(j, "R", "inputs", "inputs", p.R, err) ||
      (in.game && !read_matrix(j, "Rd", "disturbance channels", "disturbance channels", p.Rd, err)))
    return refuse(std::move(err));
  if (!in.game) {
    p.E.resize(p.A.rows(), 0);
    p.Rd.resize(0, 0);
  }

  // The mathematical checks are the core's: shapes against each other, finiteness, symmetry,
  // definiteness.
  Message msg;
  if (detail::validate_problem(p, msg) != Status::ok) return refuse(msg.c_str());
  return in;
}

/// Records the first key that occurs twice in one object (nlohmann keeps the last silently).
struct DuplicateKeyCheck {
  std::vector<std::vector<std::string>> open;
  std::string duplicate;

  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start: open.emplace_back(); break;
      case Json::parse_event_t::object_end:
        if (!open.empty()) open.pop_back();
        break;
      case Json::parse_event_t::key:
        if (!open.empty() && parsed.is_string()) {
          auto& keys = open.back();
          const auto& k = parsed.get_ref<const std::string&>();
          if (duplicate.empty() && std::find(keys.begin(), keys.end(), k) != keys.end())
            duplicate = k;
          keys.push_back(k);
        }
        break;
      default: break;
    }
    return true;
  }
};

/// Strips nlohmann's "[json.exception.parse_error.101] " prefix.
std::string without_exception_id(const char* what) {
  std::string s(what);
  if (!s.empty() && s[0] == '[') {
    const auto close = s.find("] ");
    if (close != std::string::npos) s.erase(0, close + 2);
  }
  return s;
}

void append_double(std::string& out, double x) {
  out += std::isfinite(x) ? exact_number(x) : std::string("null");
}

bool is_scalar(const Json& j) { return !j.is_array() && !j.is_object(); }

void write(const Json& j, std::string& out, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  const std::string inner(static_cast<std::size_t>(indent + 2), ' ');
  if (j.is_object()) {
    if (j.empty()) {
      out += "{}";
      return;
    }
    out += "{\n";
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!first) out += ",\n";
      first = false;
      out += inner;
      out += Json(it.key()).dump(-1, ' ', false, Json::error_handler_t::replace);
      out += ": ";
      write(it.value(), out, indent + 2);
    }
    out += "\n" + pad + "}";
  } else if (j.is_array()) {
    if (std::all_of(j.begin(), j.end(), is_scalar)) {  // a row of numbers: one line
      out += "[";
      for (std::size_t i = 0; i < j.size(); ++i) {
        if (i > 0) out += ", ";
        write(j[i], out, indent);
      }
      out += "]";
      return;
    }
    out += "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (i > 0) out += ",\n";
      out += inner;
      write(j[i], out, indent + 2);
    }
    out += "\n" + pad + "]";
  } else if (j.is_number_float()) {
    append_double(out, j.get<double>());
  } else {
    out += j.dump(-1, ' ', false, Json::error_handler_t::replace);
  }
}

}  // namespace

Result<DesignInput> parse_design_input(std::string_view text) {
  try {
    DuplicateKeyCheck dup;
    const Json j = Json::parse(text.begin(), text.end(), std::ref(dup), true, false);
    if (!dup.duplicate.empty())
      return refuse("duplicate key " + shown(Json(dup.duplicate)) +
                    " (every key may appear only once)");
    return parse_object(j);
  } catch (const Json::parse_error& e) {
    return refuse(format("malformed JSON at byte %zu: %s", e.byte,
                         without_exception_id(e.what()).c_str()));
  } catch (const Json::exception& e) {  // e.g. out_of_range.406 "number overflow parsing '1e400'"
    return refuse("malformed JSON: " + without_exception_id(e.what()));
  } catch (const std::exception& e) {
    return refuse(std::string("cannot parse the input: ") + e.what());
  }
}

Result<DesignInput> design_input_from_json(const Json& j) {
  try {
    return parse_object(j);
  } catch (const std::exception& e) {
    return refuse(std::string("cannot parse the input: ") + e.what());
  }
}

Json input_to_json(const DesignInput& in) {
  Json j = Json::object();
  j["kind"] = in.game ? "game" : "lqr";
  j["time"] = in.time == TimeDomain::discrete ? "discrete" : "continuous";
  j["A"] = matrix_to_json(in.problem.A);
  j["B"] = matrix_to_json(in.problem.B);
  if (in.game) j["E"] = matrix_to_json(in.problem.E);
  j["Q"] = matrix_to_json(in.problem.Q);
  j["R"] = matrix_to_json(in.problem.R);
  if (in.game) j["Rd"] = matrix_to_json(in.problem.Rd);
  if (in.dt) j["dt"] = *in.dt;
  return j;
}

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

Json error_to_json(Status s, std::string_view message) {
  Json j = Json::object();
  j["error"] = to_string(s);
  j["message"] = std::string(message);
  return j;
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

std::string to_text(const Json& j) {
  std::string out;
  write(j, out, 0);
  return out;
}

}  // namespace lqdg::host::design_json
