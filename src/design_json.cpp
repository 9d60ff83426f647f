// JSON <-> design problem / solution conversion for lqdg-design (see design_json.hpp): the
// reader and the writer. The calls into the solvers (solve, gamma) are design_json_solve.cpp,
// so that the reader builds without the solvers' instances (tests/fuzz/fuzz_design_json.cpp).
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

/// What no design problem can be, refused while it is parsed: containers nested deeper than
/// kMaxDepth, lists longer than kMaxList, objects with more than kMaxKeys keys, more than
/// kMaxValues values in all, a key twice in one object (nlohmann keeps the last silently).
/// The first refusal is kept and everything after it is discarded as it is parsed (the
/// callback returns false), so the document built in memory stays within these bounds
/// whatever the input: no deep value is ever built (copying one, as the ordered object does
/// when it grows, recurses once per level and overflowed the stack), and the parser's own
/// state is iterative.
struct StructureCheck {
  static constexpr int kMaxDepth = 4;            ///< object, matrix, row, and one level more
  static constexpr std::size_t kMaxList = 64;    ///< a matrix has at most 12 rows of 12
  static constexpr std::size_t kMaxKeys = 32;    ///< a problem has 9 keys
  static constexpr std::size_t kMaxValues = 100'000;

  struct Open {
    bool object = false;
    std::size_t count = 0;
    std::vector<std::string> keys;  // objects only, at most kMaxKeys
  };
  std::vector<Open> open;
  std::size_t values = 0;
  std::string top_key;  ///< the key of the root object being read, for the messages
  std::string refused;

  bool refuse(std::string why) {
    if (refused.empty()) refused = std::move(why);
    return false;
  }
  std::string where() const { return top_key.empty() ? std::string() : top_key + ": "; }

  /// One more element in the innermost open container (and in the document).
  bool count_element() {
    if (++values > kMaxValues)
      return refuse(format("more than %zu values; a design problem has at most a few hundred "
                           "numbers",
                           kMaxValues));
    if (open.empty()) return true;
    Open& o = open.back();
    if (!o.object && ++o.count > kMaxList)
      return refuse(where() + format("a list of more than %zu entries; a matrix has at most 12 "
                                     "rows of at most 12 numbers",
                                     kMaxList));
    return true;
  }

  bool operator()(int depth, Json::parse_event_t event, Json& parsed) {
    if (!refused.empty()) return false;
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        if (depth >= kMaxDepth)
          return refuse(where() + format("nested %d levels deep or more; a design problem is an "
                                         "object of matrices, each a list of rows of numbers",
                                         kMaxDepth + 1));
        if (!count_element()) return false;
        open.push_back(Open{event == Json::parse_event_t::object_start, 0, {}});
        return true;
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        if (!open.empty()) open.pop_back();
        return true;
      case Json::parse_event_t::key: {
        if (open.empty() || !open.back().object || !parsed.is_string()) return true;
        Open& o = open.back();
        const auto& k = parsed.get_ref<const std::string&>();
        if (std::find(o.keys.begin(), o.keys.end(), k) != o.keys.end())
          return refuse("duplicate key " + shown(Json(k)) + " (every key may appear only once)");
        if (o.keys.size() >= kMaxKeys)
          return refuse(format("an object with more than %zu keys (allowed: %s)", kMaxKeys,
                               kKeyList));
        o.keys.push_back(k);
        if (open.size() == 1) top_key = shown(Json(k));
        return true;
      }
      case Json::parse_event_t::value: return count_element();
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
  // (nlohmann's messages quote the token they stopped at, which may be megabytes long)
  StructureCheck check;
  try {
    const Json j = Json::parse(text.begin(), text.end(), std::ref(check), true, false);
    if (!check.refused.empty()) return refuse(std::move(check.refused));
    return parse_object(j);
  } catch (const Json::parse_error& e) {
    if (!check.refused.empty()) return refuse(std::move(check.refused));  // it came first
    return refuse(bounded_message(format("malformed JSON at byte %zu: %s", e.byte,
                                         without_exception_id(e.what()).c_str())));
  } catch (const Json::exception& e) {  // e.g. out_of_range.406 "number overflow parsing '1e400'"
    if (!check.refused.empty()) return refuse(std::move(check.refused));
    return refuse(bounded_message("malformed JSON: " + without_exception_id(e.what())));
  } catch (const std::exception& e) {
    return refuse(bounded_message(std::string("cannot parse the input: ") + e.what()));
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

Json error_to_json(Status s, std::string_view message) {
  Json j = Json::object();
  j["error"] = to_string(s);
  j["message"] = std::string(message);
  return j;
}

std::string to_text(const Json& j) {
  std::string out;
  write(j, out, 0);
  return out;
}

}  // namespace lqdg::host::design_json
