// JSON <-> design problem / solution conversion for lqdg-design (see design_json.hpp).
#include "lqdg/host/design_json.hpp"

#include <algorithm>
#include <array>
#include <cstdarg>
#include <cstdio>
#include <exception>
#include <vector>

namespace lqdg::host::design_json {

namespace {

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  if (n < 0) return std::string(fmt);
  return std::string(buf, std::min(static_cast<std::size_t>(n), sizeof buf - 1));
}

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

ParseResult refuse(std::string message) {
  ParseResult r;
  r.status = Status::invalid_input;
  r.message = std::move(message);
  return r;
}

ParseResult parse_object(const Json& j) {
  if (!j.is_object())
    return refuse("the input must be a JSON object {\"kind\": ..., \"time\": ..., \"A\": ..., "
                  "...}, got " + described(j));
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (std::none_of(kKeys.begin(), kKeys.end(), [&](const char* k) { return it.key() == k; }))
      return refuse(format("unknown key %s (allowed: %s)", shown(Json(it.key())).c_str(),
                           kKeyList));
  }
  ParseResult r;
  DesignInput& in = r.input;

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
  r.status = detail::validate_problem(p, msg);
  if (r.status != Status::ok) r.message = msg.c_str();
  return r;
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
  if (!std::isfinite(x)) {
    out += "null";
    return;
  }
  char buf[40];
  const int n = std::snprintf(buf, sizeof buf, "%.17g", x);
  std::string s(buf, static_cast<std::size_t>(std::max(n, 0)));
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  out += s;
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

ParseResult parse_design_input(std::string_view text) {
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

ParseResult design_input_from_json(const Json& j) {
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

bool problem_to_solve(const DesignInput& in, DynProblem& out, std::string& message) {
  if (!in.dt) {
    out = in.problem;
    return true;
  }
  if (!discretize_problem(in.problem, *in.dt, out)) {
    message = format("cannot ZOH-discretize the model over dt = %g s (dt must be a positive "
                     "finite number and the model finite)",
                     *in.dt);
    return false;
  }
  if (!all_finite(out.A) || !all_finite(out.B) || !all_finite(out.E)) {
    message = format("the ZOH discretization over dt = %g s overflows (||A|| dt is far too "
                     "large); use a shorter dt or rescale the model",
                     *in.dt);
    return false;
  }
  return true;
}

Json error_to_json(Status s, std::string_view message) {
  Json j = Json::object();
  j["error"] = to_string(s);
  j["message"] = std::string(message);
  return j;
}

Json solve_to_json(const DesignInput& in, Status& status) {
  DynProblem p;
  std::string message;
  if (!problem_to_solve(in, p, message)) {
    status = Status::invalid_input;
    return error_to_json(status, message);
  }
  const TimeDomain time = in.solved_time();
  const DynSolution sol = solve(p, time);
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
  DynProblem p;
  std::string message;
  if (!problem_to_solve(in, p, message)) return error_to_json(status, message);
  const ScaleResult<double> r = min_disturbance_scale(p, in.solved_time(), rel_tol);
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

// ---- rig ----------------------------------------------------------------------------------

namespace {

constexpr int kControllers = 3;
constexpr std::array<const char*, kControllers> kControllerNames{"lqdg", "lqir", "lqr"};

double rd_min_of(const RigDesign<double>& d, const RigConfig& cfg, int a) {
  return d.rd_scale_min[static_cast<std::size_t>(a)] *
         cfg.design.game[static_cast<std::size_t>(a)].rd;
}

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
void appendf(std::string& out, const char* fmt, ...) {
  char buf[1024];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  if (n > 0) out.append(buf, std::min(static_cast<std::size_t>(n), sizeof buf - 1));
}

template <typename Derived>
std::string row_text(const Eigen::MatrixBase<Derived>& m, Eigen::Index i) {
  std::string s = "[";
  for (Eigen::Index j = 0; j < m.cols(); ++j) appendf(s, "%s%.6g", j ? ", " : "", double(m(i, j)));
  return s + "]";
}

/// "|z| = 0.99, 0.98;  s = ln(z)/dt = -5 ± 3i, -10 1/s"
template <typename Derived>
std::string poles_text(const Eigen::MatrixBase<Derived>& z, double dt) {
  std::string mags = "|z| = ", s = "s = ln(z)/dt = ";
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    const std::complex<double> zi = z(i);
    appendf(mags, "%s%.6f", i ? ", " : "", std::abs(zi));
    const std::complex<double> si = std::log(zi) / dt;
    if (std::abs(si.imag()) < 1e-9 * std::max(1.0, std::abs(si.real())))
      appendf(s, "%s%.4g", i ? ", " : "", si.real());
    else
      appendf(s, "%s%.4g%+.4gi", i ? ", " : "", si.real(), si.imag());
  }
  return mags + ";  " + s + " 1/s";
}

template <int N, int M, int D>
void solution_table(std::string& out, const char* name, const RiccatiSolution<double, N, M, D>& sol,
                    bool game, double dt, const char* states) {
  constexpr const char* kIndent = "              ";
  if (!sol.ok()) {
    appendf(out, "  %-5s FAILED  %s: %s\n", name, to_string(sol.status), sol.message.c_str());
    return;
  }
  appendf(out, "  %-5s ok      x = %s; u = -K x%s\n", name, states,
          game ? ", worst-case disturbance d = Kd x" : "");
  for (Eigen::Index i = 0; i < sol.K.rows(); ++i)
    appendf(out, "%sK  = %s\n", kIndent, row_text(sol.K, i).c_str());
  if (game)
    for (Eigen::Index i = 0; i < sol.Kd.rows(); ++i)
      appendf(out, "%sKd = %s\n", kIndent, row_text(sol.Kd, i).c_str());
  appendf(out, "%spoles A-BK:     %s\n", kIndent, poles_text(sol.controller_eigenvalues, dt).c_str());
  if (game) {
    appendf(out, "%spoles A-BK+EKd: %s\n", kIndent,
            poles_text(sol.closed_loop_eigenvalues, dt).c_str());
    appendf(out, "%ssaddle margin lambda_min(Rd - E'PE) = %.6g\n", kIndent, sol.saddle_margin);
  }
  appendf(out, "%sresidual %.3g, %d iterations\n", kIndent, sol.residual, sol.iterations);
}

int failed_count(const RigDesign<double>& d) {
  int failed = 0;
  for (std::size_t a = 0; a < static_cast<std::size_t>(kAxisCount); ++a)
    failed += int(!d.lqdg[a].ok()) + int(!d.lqir[a].ok()) + int(!d.lqr[a].ok());
  return failed;
}

/// A path made safe for a // comment: no control characters, no line splice.
std::string comment_safe(std::string_view s) {
  std::string out;
  for (const char c : s) out += (static_cast<unsigned char>(c) < 0x20U || c == 0x7F) ? '?' : c;
  return out;
}

std::string cpp_number(double x) {
  std::string s;
  append_double(s, x);
  return s;
}

template <typename Derived>
std::string cpp_matrix(const char* name, const Eigen::MatrixBase<Derived>& m) {
  std::string s;
  appendf(s, "inline constexpr std::array<std::array<double, %ld>, %ld> %s{{", long(m.cols()),
          long(m.rows()), name);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    s += i ? ", {" : "{";
    for (Eigen::Index j = 0; j < m.cols(); ++j) s += (j ? ", " : "") + cpp_number(double(m(i, j)));
    s += "}";
  }
  return s + "}};\n";
}

}  // namespace

RigDesign<double> design_rig_double(const RigConfig& cfg, bool with_scale_min) {
  return design_rig<double>(cfg, with_scale_min);
}

Json rig_to_json(const RigDesign<double>& d, const RigConfig& cfg, std::string_view config_path) {
  Json j = Json::object();
  j["config"] = std::string(config_path);
  j["dt"] = d.dt;
  j["ok"] = d.ok();
  Json axes = Json::object();
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    Json ax = Json::object();
    ax["lqdg"] = solution_to_json(d.lqdg[ua], true, TimeDomain::discrete);
    ax["lqir"] = solution_to_json(d.lqir[ua], false, TimeDomain::discrete);
    ax["lqr"] = solution_to_json(d.lqr[ua], false, TimeDomain::discrete);
    const double rd = cfg.design.game[ua].rd;
    const double rd_min = rd_min_of(d, cfg, a);
    ax["rd"] = rd;
    ax["rd_min"] = number_or_null(rd_min);
    ax["rd_margin"] = number_or_null(rd / rd_min - 1.0);
    axes[kAxisNames[ua]] = std::move(ax);
  }
  j["axes"] = std::move(axes);
  return j;
}

std::string rig_table(const RigDesign<double>& d, const RigConfig& cfg,
                      std::string_view config_path) {
  std::string out;
  const bool four = cfg.design.augmentation == Augmentation::paper_4state;
  const char* game_states =
      four ? "[rate, angle, int rate, int angle]" : "[rate, angle, int(angle_ref - angle)]";
  appendf(out, "lqdg-design rig: %s\n", comment_safe(config_path).c_str());
  appendf(out, "loop period dt = %g s (%g Hz), exact ZOH + discrete Riccati; augmentation %s\n",
          d.dt, 1.0 / d.dt, four ? "paper_4state" : "angle_integral");
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const double rd = cfg.design.game[ua].rd;
    const double rd_min = rd_min_of(d, cfg, a);
    appendf(out, "\n%s axis (I = %g kg m^2)\n", kAxisNames[ua],
            cfg.rig.inertia(static_cast<Axis>(a)));
    if (std::isfinite(rd_min))
      appendf(out, "  game R_d = %g; smallest admissible R_d = %.6g (%.6g x R_d); margin %+.1f %%\n",
              rd, rd_min, d.rd_scale_min[ua], 100.0 * (rd / rd_min - 1.0));
    else
      appendf(out, "  game R_d = %g; smallest admissible R_d not computed\n", rd);
    solution_table(out, kControllerNames[0], d.lqdg[ua], true, d.dt, game_states);
    solution_table(out, kControllerNames[1], d.lqir[ua], false, d.dt, game_states);
    solution_table(out, kControllerNames[2], d.lqr[ua], false, d.dt, "[rate, angle]");
  }
  const int failed = failed_count(d);
  if (failed == 0)
    appendf(out, "\nall %d designs ok\n", kAxisCount * kControllers);
  else
    appendf(out, "\n%d of %d designs FAILED\n", failed, kAxisCount * kControllers);
  return out;
}

bool rig_header(const RigDesign<double>& d, const RigConfig& cfg, std::string_view config_path,
                std::string& text, std::string& message) {
  text.clear();
  if (const int failed = failed_count(d); failed > 0) {
    message = format("%d of %d designs failed; no gain header is written (see the table)", failed,
                     kAxisCount * kControllers);
    return false;
  }
  std::string& h = text;
  appendf(h, "// Generated by lqdg-design (rig --emit-header) from the config file '%s'.\n",
          comment_safe(config_path).c_str());
  h += "// Do not edit: change the configuration and run lqdg-design rig --emit-header again.\n"
       "//\n"
       "// Discrete-time gains at the loop period kLoopPeriodS (exact ZOH + discrete Riccati):\n"
       "//   u = -K x (one row of K per input); worst-case disturbance d = Kd x (lqdg only).\n"
       "//   lqdg (LQIR-DG game) and lqir (LQR, same model): x = [rate, angle, "
       "integral of (angle_ref - angle)]\n"
       "//   lqr (baseline):                             x = [rate, angle]\n"
       "#ifndef LQDG_GENERATED_RIG_GAINS_HPP\n#define LQDG_GENERATED_RIG_GAINS_HPP\n\n"
       "#include <array>\n\nnamespace lqdg::generated {\n\n";
  appendf(h, "inline constexpr double kLoopPeriodS = %s;\n", cpp_number(d.dt).c_str());
  appendf(h, "inline constexpr int kAxisCount = %d;\n", kAxisCount);
  for (int a = 0; a < kAxisCount; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const GameAxisWeights& g = cfg.design.game[ua];
    appendf(h, "\nnamespace %s {\n", kAxisNames[ua]);
    appendf(h, "// I = %.10g kg m^2; game Q = diag(%.10g, %.10g, %.10g), R = %.10g, R_d = %.10g\n",
            cfg.rig.inertia(static_cast<Axis>(a)), g.q[0], g.q[1], g.q[2], g.r, g.rd);
    const double rd_min = rd_min_of(d, cfg, a);
    if (std::isfinite(rd_min))
      appendf(h, "// smallest admissible R_d = %.6g; saddle margin lambda_min(R_d - E'PE) = %.6g\n",
              rd_min, d.lqdg[ua].saddle_margin);
    h += cpp_matrix("kLqdgK", d.lqdg[ua].K);
    h += cpp_matrix("kLqdgKd", d.lqdg[ua].Kd);
    h += cpp_matrix("kLqirK", d.lqir[ua].K);
    h += cpp_matrix("kLqrK", d.lqr[ua].K);
    appendf(h, "}  // namespace %s\n", kAxisNames[ua]);
  }
  h += "\n// The single-input gain rows indexed by lqdg::Axis (roll, pitch, yaw).\n";
  const auto by_axis = [&](const char* name, const char* member, long n) {
    appendf(h, "inline constexpr std::array<std::array<double, %ld>, kAxisCount> %s{{", n, name);
    for (int a = 0; a < kAxisCount; ++a)
      appendf(h, "%s%s::%s[0]", a ? ", " : "", kAxisNames[static_cast<std::size_t>(a)], member);
    h += "}};\n";
  };
  by_axis("kLqdgKByAxis", "kLqdgK", 3);
  by_axis("kLqdgKdByAxis", "kLqdgKd", 3);
  by_axis("kLqirKByAxis", "kLqirK", 3);
  by_axis("kLqrKByAxis", "kLqrK", 2);
  h += "\n}  // namespace lqdg::generated\n\n#endif  // LQDG_GENERATED_RIG_GAINS_HPP\n";
  message.clear();
  return true;
}

}  // namespace lqdg::host::design_json
