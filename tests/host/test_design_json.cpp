// The JSON layer of lqdg-design (src/include/lqdg/host/design_json.hpp, with the rig report
// and the gains header of design_report.hpp and gains_header.hpp): parsing and round trip of
// every reference case, a handful of solves through JSON compared with scipy/SLICOT, the output
// format, and every input refusal (invalid_input with a message naming the problem).
// The solvers themselves are tested in test_riccati.cpp.
// Every suite is named design_json_* so that `ctest -R design_json` selects exactly these.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "lqdg/config/defaults.hpp"
#include "lqdg/config/validate.hpp"
#include "lqdg/host/design_flags.hpp"
#include "lqdg/host/design_json.hpp"
#include "lqdg/host/design_report.hpp"
#include "lqdg/host/gains_header.hpp"
#include "support/test_data.hpp"

namespace {

namespace dj = lqdg::host::design_json;
using dj::Json;
using lqdg::Status;
using lqdg::TimeDomain;

const Json& reference() {
  static const Json j = lqdg::test::test_data_json<Json>("riccati_reference.json");
  return j;
}

/// Every reference problem (the "cases" and the "gamma" sets).
std::vector<Json> all_cases() {
  std::vector<Json> out;
  for (const auto& c : reference().at("cases")) out.push_back(c);
  for (const auto& c : reference().at("gamma")) out.push_back(c);
  return out;
}

const Json& find_case(const std::string& name) {
  for (const char* set : {"cases", "gamma"})
    for (const auto& c : reference().at(set))
      if (c.at("name") == name) return c;
  throw std::runtime_error("no reference case " + name);
}

/// The CLI input of a reference case: without its name, source and expected results.
Json input_part(const Json& c) {
  Json j = c;
  for (const char* k : {"name", "source", "P", "K", "Kd", "s_min"}) j.erase(k);
  return j;
}

lqdg::host::Result<dj::DesignInput> parse(const Json& j) { return dj::parse_design_input(dj::to_text(j)); }

double max_abs(const Json& m) {
  double r = 0.0;
  for (const auto& row : m)
    for (const auto& x : row) r = std::max(r, std::abs(x.get<double>()));
  return r;
}

/// Compares two JSON matrices (lists of rows) to `tol` relative to max |ref|.
void expect_matrix_near(const Json& got, const Json& ref, double tol, const std::string& what) {
  ASSERT_EQ(got.size(), ref.size()) << what << " rows";
  const double scale = std::max(max_abs(ref), 1e-300);
  double worst = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(got[i].size(), ref[i].size()) << what << " row " << i;
    for (std::size_t j = 0; j < ref[i].size(); ++j)
      worst = std::max(worst, std::abs(got[i][j].get<double>() - ref[i][j].get<double>()));
  }
  EXPECT_LE(worst / scale, tol) << what;
}

template <typename Derived>
void expect_equals_json(const Eigen::MatrixBase<Derived>& m, const Json& ref, const std::string& what) {
  ASSERT_EQ(static_cast<std::size_t>(m.rows()), ref.size()) << what;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(static_cast<std::size_t>(m.cols()), ref[i].size()) << what;
    for (std::size_t j = 0; j < ref[i].size(); ++j)
      EXPECT_EQ(m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)), ref[i][j].get<double>())
          << what << "[" << i << "][" << j << "]";
  }
}

/// Same shape and bit-identical entries.
template <typename Mat>
bool same(const Mat& a, const Mat& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && (a.size() == 0 || a == b);
}

// ---- reference cases --------------------------------------------------------------------

TEST(design_json_reference, AllParseWithTheirShapes) {
  const auto cases = all_cases();
  ASSERT_GE(cases.size(), 70U);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.at("name").get<std::string>());
    const auto r = parse(input_part(c));
    ASSERT_TRUE(r.ok()) << r.message();
    const dj::DesignInput& in = r.value();
    EXPECT_EQ(in.game, c.at("kind") == "game");
    EXPECT_EQ(in.time, c.at("time") == "discrete" ? TimeDomain::discrete : TimeDomain::continuous);
    EXPECT_EQ(in.dt.has_value(), c.contains("dt"));
    if (c.contains("dt")) {
      EXPECT_EQ(*in.dt, c.at("dt").get<double>());
      EXPECT_EQ(in.solved_time(), TimeDomain::discrete);
    }
    const auto n = static_cast<Eigen::Index>(c.at("A").size());
    const auto m = static_cast<Eigen::Index>(c.at("B").at(0).size());
    EXPECT_EQ(in.problem.A.rows(), n);
    EXPECT_EQ(in.problem.A.cols(), n);
    EXPECT_EQ(in.problem.B.rows(), n);
    EXPECT_EQ(in.problem.B.cols(), m);
    EXPECT_EQ(in.problem.Q.rows(), n);
    EXPECT_EQ(in.problem.R.rows(), m);
    EXPECT_EQ(in.problem.E.rows(), n);
    EXPECT_EQ(in.problem.is_game(), in.game);
    if (in.game) {
      const auto d = static_cast<Eigen::Index>(c.at("E").at(0).size());
      EXPECT_EQ(in.problem.E.cols(), d);
      EXPECT_EQ(in.problem.Rd.rows(), d);
      EXPECT_EQ(in.problem.Rd.cols(), d);
      if (c.contains("Kd")) {
        EXPECT_EQ(c.at("Kd").size(), static_cast<std::size_t>(d));
      }
    } else {
      EXPECT_EQ(in.problem.E.cols(), 0);
      EXPECT_EQ(in.problem.Rd.size(), 0);
    }
    if (c.contains("K")) {
      EXPECT_EQ(c.at("K").size(), static_cast<std::size_t>(m));
      EXPECT_EQ(c.at("P").size(), static_cast<std::size_t>(n));
    }
    // The values themselves, bit for bit.
    expect_equals_json(in.problem.A, c.at("A"), "A");
    expect_equals_json(in.problem.B, c.at("B"), "B");
    expect_equals_json(in.problem.Q, c.at("Q"), "Q");
    expect_equals_json(in.problem.R, c.at("R"), "R");
    if (in.game) {
      expect_equals_json(in.problem.E, c.at("E"), "E");
      expect_equals_json(in.problem.Rd, c.at("Rd"), "Rd");
    }
  }
}

TEST(design_json_reference, RoundTripThroughTextIsExact) {
  for (const auto& c : all_cases()) {
    SCOPED_TRACE(c.at("name").get<std::string>());
    const auto first = parse(input_part(c));
    ASSERT_TRUE(first.ok()) << first.message();
    const std::string text = dj::to_text(dj::input_to_json(first.value()));
    const auto second = dj::parse_design_input(text);
    ASSERT_TRUE(second.ok()) << second.message() << "\n" << text;
    const auto& a = first.value();
    const auto& b = second.value();
    EXPECT_EQ(a.game, b.game);
    EXPECT_EQ(a.time, b.time);
    EXPECT_TRUE(a.dt == b.dt);
    EXPECT_TRUE(same(a.problem.A, b.problem.A));
    EXPECT_TRUE(same(a.problem.B, b.problem.B));
    EXPECT_TRUE(same(a.problem.E, b.problem.E));
    EXPECT_TRUE(same(a.problem.Q, b.problem.Q));
    EXPECT_TRUE(same(a.problem.R, b.problem.R));
    EXPECT_TRUE(same(a.problem.Rd, b.problem.Rd));
  }
}

TEST(design_json_reference, BookkeepingKeysAreUnknownKeysToTheCli) {
  const auto r = parse(find_case("dlqr_n1_m1_01"));
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message().find("unknown key \"name\""), std::string::npos) << r.message();
}

// ---- solves through the JSON layer ---------------------------------------------------------

class design_json_solve : public ::testing::TestWithParam<const char*> {};

TEST_P(design_json_solve, MatchesReference) {
  const Json& c = find_case(GetParam());
  const auto r = parse(input_part(c));
  ASSERT_TRUE(r.ok()) << r.message();
  Status status = Status::invalid_input;
  const Json solved = dj::solve_to_json(r.value(), status);
  ASSERT_EQ(status, Status::ok) << dj::to_text(solved);
  // Through the printed text, as a user of the CLI sees it.
  const Json out = Json::parse(dj::to_text(solved));
  const auto n = c.at("A").size();
  const bool game = c.at("kind") == "game";
  const bool discrete = c.at("time") == "discrete" || c.contains("dt");
  expect_matrix_near(out.at("P"), c.at("P"), 1e-7, "P");
  expect_matrix_near(out.at("K"), c.at("K"), 1e-7, "K");
  EXPECT_EQ(out.contains("Kd"), game);
  if (game) expect_matrix_near(out.at("Kd"), c.at("Kd"), 1e-7, "Kd");
  EXPECT_EQ(out.at("time"), discrete ? "discrete" : "continuous");
  EXPECT_EQ(out.at("saddle_margin").is_null(), !game);
  if (game && discrete) {
    EXPECT_GT(out.at("saddle_margin").get<double>(), 0.0);
  }
  for (const char* k : {"closed_loop_eigenvalues", "controller_eigenvalues"}) {
    ASSERT_EQ(out.at(k).size(), n) << k;
    for (const auto& ev : out.at(k)) {
      ASSERT_EQ(ev.size(), 2U);
      const double re = ev[0].get<double>(), im = ev[1].get<double>();
      if (discrete) {
        EXPECT_LT(std::hypot(re, im), 1.0) << k;
      } else {
        EXPECT_LT(re, 0.0) << k;
      }
    }
  }
  EXPECT_LT(out.at("residual").get<double>(), 1e-8);
  EXPECT_GT(out.at("iterations").get<int>(), 0);
}

INSTANTIATE_TEST_SUITE_P(Reference, design_json_solve,
                         ::testing::Values("dlqr_n2_m2_03", "dlqr_n12_m4_12", "clqr_n3_m3_15",
                                           "dgame_n4_m2_q2_28", "dgame_n12_m4_q4_eb_36",
                                           "cgame_n4_m2_q4_41", "clqr_zoh_dt0.01_n6_m2_49",
                                           "cgame_zoh_dt0.02_n4_m2_q1_50", "rig_roll_game_dt0.002",
                                           "rig_yaw_game_cont"),
                         [](const auto& p) {
                           std::string s = p.param;
                           std::replace(s.begin(), s.end(), '.', '_');
                           return s;
                         });

TEST(design_json_gamma, RigRollAt2msMatchesScipy) {
  const Json& c = find_case("gamma_rig_roll_game_dt0.002");
  const auto r = parse(input_part(c));
  ASSERT_TRUE(r.ok()) << r.message();
  Status status = Status::invalid_input;
  const Json out = Json::parse(dj::to_text(dj::gamma_to_json(r.value(), 1e-4, status)));
  ASSERT_EQ(status, Status::ok) << out.dump();
  const double ref = c.at("s_min").get<double>();
  EXPECT_NEAR(out.at("s_min").get<double>(), ref, 2e-4 * ref);
  EXPECT_GT(out.at("solves").get<int>(), 2);
  EXPECT_EQ(out.size(), 2U);
}

TEST(design_json_gamma, RefusesLqrAndBadTolerance) {
  const auto lqr = parse(input_part(find_case("clqr_zoh_dt0.05_n3_m1_48")));
  ASSERT_TRUE(lqr.ok());
  Status status = Status::ok;
  Json out = dj::gamma_to_json(lqr.value(), 1e-4, status);
  EXPECT_EQ(status, Status::invalid_input);
  EXPECT_EQ(out.at("error"), "invalid_input");
  EXPECT_NE(out.at("message").get<std::string>().find("needs a game"), std::string::npos);

  const auto game = parse(input_part(find_case("gamma_rig_roll_game_dt0.002")));
  ASSERT_TRUE(game.ok());
  for (const double tol : {0.0, -1.0, 0.9, 1e-300, std::nan("")}) {
    out = dj::gamma_to_json(game.value(), tol, status);
    EXPECT_EQ(status, Status::invalid_input) << tol;
    EXPECT_NE(out.at("message").get<std::string>().find("relative tolerance"), std::string::npos);
  }
}

// ---- failures of the design (not of the input) reported through JSON -----------------------

Json roll_game_input() { return input_part(find_case("rig_roll_game_dt0.002")); }

TEST(design_json_design_failure, PaperFourStateAugmentationIsNotStabilizable) {
  const double b = 1.0 / 0.02839;
  const Json in = {{"kind", "lqr"},
                   {"time", "continuous"},
                   {"A", {{0, 0, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}}},
                   {"B", {{b}, {0}, {0}, {0}}},
                   {"Q", {{7.91, 0, 0, 0}, {0, 0.01, 0, 0}, {0, 0, 631.85, 0}, {0, 0, 0, 214.28}}},
                   {"R", {{1.0}}},
                   {"dt", 0.002}};
  for (const bool with_dt : {true, false}) {
    Json j = in;
    if (!with_dt) j.erase("dt");
    const auto r = parse(j);
    ASSERT_TRUE(r.ok()) << r.message();
    Status status = Status::ok;
    const Json out = dj::solve_to_json(r.value(), status);
    EXPECT_EQ(status, Status::not_stabilizable) << with_dt;
    EXPECT_EQ(out.at("error"), "not_stabilizable");
    EXPECT_NE(out.at("message").get<std::string>().find("not stabilizable"), std::string::npos);
    EXPECT_FALSE(out.contains("K"));
  }
}

TEST(design_json_design_failure, RollGameBelowTheSaddlePointBound) {
  Json j = roll_game_input();
  j["Rd"] = {{1.05}};
  const auto r = parse(j);
  ASSERT_TRUE(r.ok()) << r.message();
  Status status = Status::ok;
  const Json out = dj::solve_to_json(r.value(), status);
  EXPECT_EQ(status, Status::no_saddle_point);
  EXPECT_EQ(out.at("error"), "no_saddle_point");
  EXPECT_NE(out.at("message").get<std::string>().find("gamma"), std::string::npos);
}

TEST(design_json_design_failure, DiscretizationOverflowIsInvalidInput) {
  Json j = roll_game_input();
  j["A"] = {{1e6, 0, 0}, {1, 0, 0}, {0, -1, 0}};
  j["dt"] = 50.0;
  const auto r = parse(j);
  ASSERT_TRUE(r.ok()) << r.message();
  Status status = Status::ok;
  const Json out = dj::solve_to_json(r.value(), status);
  EXPECT_EQ(status, Status::invalid_input);
  EXPECT_NE(out.at("message").get<std::string>().find("overflows"), std::string::npos)
      << out.dump();
}

// ---- output format ---------------------------------------------------------------------------

TEST(design_json_output, NumbersHaveSeventeenSignificantDigits) {
  EXPECT_EQ(dj::to_text(Json(0.1)), "0.10000000000000001");
  EXPECT_EQ(dj::to_text(Json(std::sqrt(3.0))), "1.7320508075688772");
  EXPECT_EQ(dj::to_text(Json(1.0)), "1.0");
  EXPECT_EQ(dj::to_text(Json(-2.5e-300)), "-2.5e-300");  // %.17g drops trailing zeros
  EXPECT_EQ(dj::to_text(Json(1.0 / 3.0)), "0.33333333333333331");
  EXPECT_EQ(dj::to_text(Json(std::nan(""))), "null");
  EXPECT_EQ(dj::to_text(Json(HUGE_VAL)), "null");
  EXPECT_EQ(dj::to_text(Json(7)), "7");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> expo(-300.0, 300.0);
  for (int i = 0; i < 1000; ++i) {
    const double x = std::pow(10.0, expo(rng)) * (i % 2 ? -1.0 : 1.0);
    EXPECT_EQ(Json::parse(dj::to_text(Json::array({x})))[0].get<double>(), x);
  }
}

TEST(design_json_output, LayoutAndEscaping) {
  Json j = Json::object();
  j["K"] = Json::array({Json::array({1.5, 2.0})});
  j["note"] = "a \"quoted\"\nline";
  j["empty"] = Json::object();
  const std::string text = dj::to_text(j);
  EXPECT_EQ(text, "{\n  \"K\": [\n    [1.5, 2.0]\n  ],\n  \"note\": \"a \\\"quoted\\\"\\nline\",\n"
                  "  \"empty\": {}\n}");
  EXPECT_EQ(Json::parse(text), j);
}

TEST(design_json_output, ErrorObject) {
  const Json e = dj::error_to_json(Status::no_saddle_point, "increase Rd");
  EXPECT_EQ(dj::to_text(e),
            "{\n  \"error\": \"no_saddle_point\",\n  \"message\": \"increase Rd\"\n}");
}

TEST(design_json_output, LqrSolutionHasNoKdAndNullSaddleMargin) {
  const auto r = parse(input_part(find_case("clqr_n1_m1_13")));
  ASSERT_TRUE(r.ok());
  Status status = Status::invalid_input;
  const Json out = dj::solve_to_json(r.value(), status);
  ASSERT_EQ(status, Status::ok);
  std::vector<std::string> keys;
  for (auto it = out.begin(); it != out.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"P", "K", "closed_loop_eigenvalues",
                                            "controller_eigenvalues", "saddle_margin",
                                            "residual", "iterations", "time"}));
  EXPECT_TRUE(out.at("saddle_margin").is_null());
}

// ---- input refusals ------------------------------------------------------------------------

/// A valid continuous game: double integrator, disturbance entering like the input.
Json base_game() {
  return Json{{"kind", "game"}, {"time", "continuous"},
              {"A", {{0, 1}, {0, 0}}},  {"B", {{0}, {1}}},
              {"E", {{0}, {1}}},        {"Q", {{1, 0}, {0, 1}}},
              {"R", {{1}}},             {"Rd", {{10}}}};
}

Json base_lqr() {
  Json j = base_game();
  j["kind"] = "lqr";
  j.erase("E");
  j.erase("Rd");
  return j;
}

Json square(std::size_t n, double diag) {
  Json m = Json::array();
  for (std::size_t i = 0; i < n; ++i) {
    Json row = Json::array();
    for (std::size_t j = 0; j < n; ++j) row.push_back(i == j ? diag : 0.0);
    m.push_back(row);
  }
  return m;
}

struct Refusal {
  const char* name;
  std::function<std::string()> input;  ///< the text given to the parser
  const char* expected;                ///< must occur in the message
};

std::function<std::string()> literal(const char* s) {
  return [s] { return std::string(s); };
}
std::function<std::string()> game_with(std::function<void(Json&)> edit) {
  return [edit] {
    Json j = base_game();
    edit(j);
    return dj::to_text(j);
  };
}
std::function<std::string()> lqr_with(std::function<void(Json&)> edit) {
  return [edit] {
    Json j = base_lqr();
    edit(j);
    return dj::to_text(j);
  };
}

const Refusal kRefusals[] = {
    // JSON syntax
    {"MalformedJson", literal(R"({"kind": "lqr", "time": )"), "malformed JSON at byte 25"},
    {"MalformedLiteral", literal(R"({"kind": lqr})"), "malformed JSON at byte 10"},
    {"EmptyInput", literal(""), "malformed JSON at byte 1"},
    {"TrailingGarbage", literal(R"({"kind": "lqr"} x)"), "malformed JSON at byte 17"},
    {"NumberOverflow", literal(R"({"kind": "lqr", "A": [[1e400]]})"), "number overflow"},
    {"NotAnObject", literal("[[1, 2]]"), "must be a JSON object"},
    {"DuplicateKey", literal(R"({"kind": "lqr", "kind": "game"})"), "duplicate key \"kind\""},
    // keys
    {"UnknownKey", game_with([](Json& j) { j["Qf"] = 1; }), "unknown key \"Qf\""},
    {"MissingKind", game_with([](Json& j) { j.erase("kind"); }), "missing key \"kind\""},
    {"MissingTime", game_with([](Json& j) { j.erase("time"); }), "missing key \"time\""},
    {"MissingA", game_with([](Json& j) { j.erase("A"); }), "missing key \"A\""},
    {"MissingB", game_with([](Json& j) { j.erase("B"); }), "missing key \"B\""},
    {"MissingQ", game_with([](Json& j) { j.erase("Q"); }), "missing key \"Q\""},
    {"MissingR", game_with([](Json& j) { j.erase("R"); }), "missing key \"R\""},
    {"GameWithoutE", game_with([](Json& j) { j.erase("E"); }), "missing key \"E\""},
    {"GameWithoutRd", game_with([](Json& j) { j.erase("Rd"); }), "missing key \"Rd\""},
    {"LqrWithE", lqr_with([](Json& j) { j["E"] = {{0}, {1}}; }),
     "\"E\" is only allowed with \"kind\": \"game\""},
    {"LqrWithRd", lqr_with([](Json& j) { j["Rd"] = {{1}}; }),
     "\"Rd\" is only allowed with \"kind\": \"game\""},
    {"WrongKind", game_with([](Json& j) { j["kind"] = "LQR"; }),
     "\"kind\" must be \"lqr\" or \"game\", got a string \"LQR\""},
    {"KindNotString", game_with([](Json& j) { j["kind"] = 1; }), "got a number 1"},
    {"WrongTime", game_with([](Json& j) { j["time"] = "sampled"; }),
     "\"time\" must be \"discrete\" or \"continuous\", got a string \"sampled\""},
    // dt
    {"DtWithDiscrete",
     game_with([](Json& j) {
       j["time"] = "discrete";
       j["dt"] = 0.01;
     }),
     "\"dt\" is only allowed with \"time\": \"continuous\""},
    {"DtZero", game_with([](Json& j) { j["dt"] = 0; }), "positive finite number of seconds, got 0"},
    {"DtNegative", game_with([](Json& j) { j["dt"] = -0.002; }), "got -0.002"},
    {"DtString", game_with([](Json& j) { j["dt"] = "2ms"; }), "\"dt\" must be a number of seconds"},
    // matrix syntax
    {"RaggedRows", game_with([](Json& j) { j["A"] = {{0, 1}, {0}}; }),
     "\"A\" has ragged rows: row 1 has length 1 but row 0 has length 2"},
    {"StringEntry", game_with([](Json& j) { j["Q"] = {{1, 0}, {"x", 1}}; }),
     "\"Q\"[1][0] must be a number, got a string \"x\""},
    {"NullEntry", game_with([](Json& j) { j["B"] = {{0}, {nullptr}}; }),
     "\"B\"[1][0] must be a number, got null"},
    {"BoolEntry", game_with([](Json& j) { j["E"] = {{false}, {1}}; }),
     "\"E\"[0][0] must be a number, got a boolean false"},
    {"NestedEntry", game_with([](Json& j) { j["A"] = {{0, {1}}, {0, 0}}; }),
     "\"A\"[0][1] must be a number, got a list"},
    {"RowNotList", game_with([](Json& j) { j["A"] = Json::array({Json::array({0, 1}), 5}); }),
     "\"A\" row 1 must be a list of numbers, got a number 5"},
    {"ScalarMatrix", game_with([](Json& j) { j["R"] = 2.5; }),
     "\"R\" must be a list of rows; write a 1x1 matrix as [[2.5]]"},
    {"ObjectMatrix", game_with([](Json& j) { j["A"] = Json::object(); }),
     "\"A\" must be a list of rows such as [[1, 0], [0, 1]], got an object"},
    {"EmptyMatrix", game_with([](Json& j) { j["A"] = Json::array(); }), "\"A\" is empty"},
    {"EmptyRow", game_with([](Json& j) { j["E"] = Json::array({Json::array(), Json::array()}); }),
     "\"E\" row 0 is empty"},
    // dimensions (the core's validate_problem)
    {"ANotSquare", game_with([](Json& j) { j["A"] = {{0, 1, 0}, {0, 0, 1}}; }),
     "A must be square with 1..12 rows; got 2x3"},
    {"BRowsMismatch", game_with([](Json& j) { j["B"] = {{0}, {1}, {0}}; }),
     "B must be 2xM with 1 <= M <= 4; got 3x1"},
    {"ERowsMismatch", game_with([](Json& j) { j["E"] = {{1}}; }), "E must be 2xD with D <= 4; got 1x1"},
    {"QShapeMismatch", game_with([](Json& j) { j["Q"] = square(3, 1.0); }), "Q must be 2x2; got 3x3"},
    {"RShapeMismatch", game_with([](Json& j) { j["R"] = square(2, 1.0); }), "R must be 1x1; got 2x2"},
    {"RdShapeMismatch", game_with([](Json& j) { j["Rd"] = square(2, 1.0); }),
     "Rd must be 1x1; got 2x2"},
    // size limits
    {"TooManyStates", game_with([](Json& j) { j["A"] = square(13, 0.0); }),
     "\"A\" has 13 rows; at most 12 states are supported"},
    {"TooManyStateColumns",
     game_with([](Json& j) { j["A"] = Json::array({Json(std::vector<double>(13, 0.0))}); }),
     "\"A\" has 13 columns; at most 12 states are supported"},
    {"TooManyInputs", game_with([](Json& j) { j["B"] = {{0, 0, 0, 0, 0}, {1, 1, 1, 1, 1}}; }),
     "\"B\" has 5 columns; at most 4 inputs are supported"},
    {"TooManyDisturbances", game_with([](Json& j) { j["E"] = {{0, 0, 0, 0, 0}, {1, 1, 1, 1, 1}}; }),
     "\"E\" has 5 columns; at most 4 disturbance channels are supported"},
    {"RTooLarge", game_with([](Json& j) { j["R"] = square(5, 1.0); }),
     "\"R\" has 5 rows; at most 4 inputs are supported"},
    // mathematics (the core's validate_problem)
    {"QNotSymmetric", game_with([](Json& j) { j["Q"] = {{1, 0.5}, {0, 1}}; }), "Q must be symmetric"},
    {"QIndefinite", game_with([](Json& j) { j["Q"] = {{1, 0}, {0, -1}}; }),
     "Q must be positive semidefinite"},
    {"RZero", game_with([](Json& j) { j["R"] = {{0}}; }), "R must be positive definite"},
    {"RNegative", lqr_with([](Json& j) { j["R"] = {{-1}}; }), "R must be positive definite"},
    {"RNotSymmetric",
     game_with([](Json& j) {
       j["B"] = {{0, 1}, {1, 0}};
       j["R"] = {{1, 0.5}, {0, 1}};
     }),
     "R must be symmetric"},
    {"RdNotPositive", game_with([](Json& j) { j["Rd"] = {{-3}}; }), "Rd must be positive definite"},
    {"HugeNegativeQ", literal(R"({"kind": "lqr", "time": "discrete", "A": [[1.7976931348623157e308]],
                               "B": [[1]], "Q": [[-1.7976931348623157e308]], "R": [[1]]})"),
     "Q must be positive semidefinite"},
};

void PrintTo(const Refusal& r, std::ostream* os) { *os << r.name; }

class design_json_refusal : public ::testing::TestWithParam<Refusal> {};

TEST_P(design_json_refusal, IsInvalidInputWithAPreciseMessage) {
  const Refusal& c = GetParam();
  const std::string input = c.input();
  const auto r = dj::parse_design_input(input);
  EXPECT_FALSE(r.ok()) << input;
  EXPECT_NE(r.message().find(c.expected), std::string::npos)
      << "message: " << r.message() << "\nexpected to contain: " << c.expected << "\ninput:\n"
      << input;
}

INSTANTIATE_TEST_SUITE_P(Inputs, design_json_refusal, ::testing::ValuesIn(kRefusals),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(design_json_robustness, BaseInputsAreValid) {
  for (const Json& j : {base_game(), base_lqr()}) {
    const auto r = parse(j);
    EXPECT_TRUE(r.ok()) << r.message();
    Status status = Status::invalid_input;
    const Json out = dj::solve_to_json(r.value(), status);
    EXPECT_EQ(status, Status::ok) << out.dump();
  }
  // An already parsed value goes through the same checks.
  Json j = base_game();
  j["Rd"] = {{0}};
  const auto r = dj::design_input_from_json(j);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message().find("Rd must be positive definite"), std::string::npos);
  // Infinity cannot be written in JSON text, but a parsed value can hold it.
  j = base_game();
  j["A"][0][0] = HUGE_VAL;
  const auto inf = dj::design_input_from_json(j);
  EXPECT_FALSE(inf.ok());
  EXPECT_NE(inf.message().find("NaN or infinite"), std::string::npos) << inf.message();
}

/// No input makes the layer crash or throw: every prefix of a valid input, and random byte
/// mutations of it, end in a status with a message (run under ASan/UBSan in CI).
TEST(design_json_robustness, TruncatedAndMutatedInputsNeverCrash) {
  const std::string valid = dj::to_text(base_game());
  for (std::size_t len = 0; len < valid.size(); ++len) {
    const auto r = dj::parse_design_input(std::string_view(valid).substr(0, len));
    EXPECT_FALSE(r.ok()) << len;
    EXPECT_NE(r.message().find("malformed JSON"), std::string::npos) << len << ": " << r.message();
  }
  std::mt19937 rng(20261212);
  const std::string alphabet = "0123456789-+.eE[]{},:\" \nabtrufnl\\\x01\xff";
  int parsed_ok = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string s = valid;
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = rng() % s.size();
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0: s[pos] = c; break;
        case 1: s.insert(pos, 1, c); break;
        default: s.erase(pos, 1); break;
      }
    }
    const auto r = dj::parse_design_input(s);
    EXPECT_FALSE(r.ok() && !r.message().empty());
    EXPECT_TRUE(r.ok() || !r.message().empty()) << s;
    if (!r.ok()) continue;
    ++parsed_ok;
    Status status = Status::invalid_input;
    const Json out = dj::solve_to_json(r.value(), status);
    EXPECT_EQ(out.contains("error"), status != Status::ok) << s;
    EXPECT_NO_THROW((void)dj::to_text(out));
  }
  EXPECT_GT(parsed_ok, 0);
}

// ---- rig -----------------------------------------------------------------------------------

lqdg::RigConfig paper_4state_config() {
  lqdg::RigConfig cfg = lqdg::default_rig_config();
  cfg.design.augmentation = lqdg::Augmentation::paper_4state;
  cfg.design.game[0].q = {7.91, 0.01, 631.85, 214.28};
  cfg.design.game[1].q = {9853.09, 0.12, 0.01, 873.93};
  cfg.design.game[2].q = {1.81e-4, 4.5e-4, 3e-6, 1.7e-5};
  return cfg;
}

TEST(design_json_rig, JsonTableAndHeaderOfTheDefaultRig) {
  const lqdg::RigConfig cfg = lqdg::default_rig_config();
  const auto design = lqdg::host::design_rig_double(cfg, true);
  ASSERT_TRUE(design.ok());
  const Json j = Json::parse(dj::to_text(lqdg::host::rig_to_json(design, cfg, "rig.toml")));
  EXPECT_EQ(j.at("dt").get<double>(), 0.002);
  EXPECT_EQ(j.at("ok"), true);
  EXPECT_EQ(j.at("config"), "rig.toml");
  ASSERT_EQ(j.at("axes").size(), 3U);
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    SCOPED_TRACE(axis);
    const Json& ax = j.at("axes").at(axis);
    EXPECT_EQ(ax.at("lqdg").at("K").at(0).size(), 3U);
    EXPECT_EQ(ax.at("lqdg").at("Kd").at(0).size(), 3U);
    EXPECT_EQ(ax.at("lqir").at("K").at(0).size(), 3U);
    EXPECT_FALSE(ax.at("lqir").contains("Kd"));
    EXPECT_EQ(ax.at("lqr").at("K").at(0).size(), 2U);
    EXPECT_EQ(ax.at("lqdg").at("time"), "discrete");
    EXPECT_GT(ax.at("rd_margin").get<double>(), 0.0);
    EXPECT_LT(ax.at("rd_min").get<double>(), ax.at("rd").get<double>());
  }
  // The reference's rig cases were made with the paper's Table 1 weights
  // (config/paper-table1.toml): designed with those, the rig JSON carries the reference's
  // smallest admissible R_d and roll game gain at 2 ms.
  lqdg::RigConfig paper = cfg;
  paper.design.model = lqdg::DesignModel::double_integrator;  // as config/paper-table1.toml
  paper.design.game[0] = {{7.91, 631.86, 214.28, 0.0}, 1.0, 1.2577};
  paper.design.game[1] = {{9853.09, 0.13, 873.93, 0.0}, 1.0, 55.0};
  paper.design.game[2] = {{1.81e-4, 4.53e-4, 1.7e-5, 0.0}, 1.0, 1.2577};
  for (std::size_t a = 0; a < 3; ++a) {
    paper.design.lqr[a] = {{paper.design.game[a].q[0], paper.design.game[a].q[1]}, 1.0};
  }
  const auto paper_design = lqdg::host::design_rig_double(paper, true);
  ASSERT_TRUE(paper_design.ok());
  const Json pj = Json::parse(dj::to_text(lqdg::host::rig_to_json(paper_design, paper, "paper.toml")));
  const double roll_s_min = find_case("gamma_rig_roll_game_dt0.002").at("s_min").get<double>();
  EXPECT_NEAR(pj.at("axes").at("roll").at("rd_min").get<double>(), roll_s_min * 1.2577,
              2e-4 * roll_s_min * 1.2577);
  expect_matrix_near(pj.at("axes").at("roll").at("lqdg").at("K"),
                     find_case("rig_roll_game_dt0.002").at("K"), 1e-7, "roll lqdg K");
  // The shipped R_d = 4 R; on the double integrator the bound is near R (E = B, small dt).
  EXPECT_NEAR(j.at("axes").at("roll").at("rd").get<double>(), 16.0, 0.0);
  EXPECT_GT(j.at("axes").at("roll").at("rd_min").get<double>(), 4.0);
  EXPECT_LT(j.at("axes").at("roll").at("rd_min").get<double>(), 4.3);

  const std::string table = lqdg::host::rig_table(design, cfg, "rig.toml");
  for (const char* s : {"roll axis", "pitch axis", "yaw axis", "lqdg  ok", "lqir  ok", "lqr   ok",
                        "Kd = [", "smallest admissible R_d", "all 9 designs ok"})
    EXPECT_NE(table.find(s), std::string::npos) << s << "\n" << table;

  const lqdg::host::Result<std::string> made =
      lqdg::host::rig_gains_header(design, cfg, "dir/rig.toml\nnext\\");
  ASSERT_TRUE(made.ok()) << made.message();
  const std::string& header = *made;
  for (const char* s : {"namespace lqdg::generated", "kLoopPeriodS = 0.002", "namespace roll",
                        "kLqdgKd{{", "kLqrKByAxis", "Generated by lqdg-design", "dir/rig.toml?next\\'"})
    EXPECT_NE(header.find(s), std::string::npos) << s << "\n" << header;
}

TEST(design_json_rig, FailedDesignsArePrintedAndNoHeaderIsWritten) {
  const lqdg::RigConfig cfg = paper_4state_config();
  const auto design = lqdg::host::design_rig_double(cfg, true);
  ASSERT_FALSE(design.ok());
  const std::string table = lqdg::host::rig_table(design, cfg, "paper.toml");
  EXPECT_NE(table.find("lqdg  FAILED  not_stabilizable"), std::string::npos) << table;
  EXPECT_NE(table.find("lqr   ok"), std::string::npos) << table;
  EXPECT_NE(table.find("6 of 9 designs FAILED"), std::string::npos) << table;
  const Json j = lqdg::host::rig_to_json(design, cfg, "paper.toml");
  EXPECT_EQ(j.at("ok"), false);
  EXPECT_EQ(j.at("axes").at("roll").at("lqdg").at("error"), "not_stabilizable");
  EXPECT_TRUE(j.at("axes").at("roll").at("rd_min").is_null());
  EXPECT_TRUE(j.at("axes").at("roll").at("lqr").contains("K"));
  const lqdg::host::Result<std::string> header =
      lqdg::host::rig_gains_header(design, cfg, "paper.toml");
  EXPECT_FALSE(header.ok());
  EXPECT_NE(header.message().find("6 of 9 designs failed"), std::string::npos) << header.message();
}

// ---- hostile structure: refused while parsing, with bounded memory and time -----------------

std::string repeated(const std::string& s, std::size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (std::size_t i = 0; i < n; ++i) out += s;
  return out;
}

// The issue's case: "A" nests a list 100,000 deep before valid B, Q, R. It died with SIGSEGV
// (the ordered object copied the deep value recursively when it grew for "B").
TEST(design_json_hostile, ADeeplyNestedValueBeforeALaterKeyIsRefused) {
  const std::string text = R"({"kind": "lqr", "time": "continuous", "A": )" +
                           repeated("[", 100'000) + repeated("]", 100'000) +
                           R"(, "B": [[0], [1]], "Q": [[1, 0], [0, 1]], "R": [[1]]})";
  const auto r = dj::parse_design_input(text);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "\"A\": nested 5 levels deep or more; a design problem is an object "
                         "of matrices, each a list of rows of numbers");
  // the same depth inside an unclosed document, and objects nested instead of lists
  EXPECT_NE(dj::parse_design_input(R"({"A": )" + repeated("[", 100'000)).message().find(
                "nested 5 levels deep"),
            std::string::npos);
  EXPECT_NE(dj::parse_design_input(repeated(R"({"A": )", 100'000)).message().find(
                "nested 5 levels deep"),
            std::string::npos);
}

TEST(design_json_hostile, TheNestingAMatrixNeedsIsStillReadAndExplained) {
  // three levels (object, matrix, row) are a problem; a fourth is the row's entry being a list
  const auto r = dj::parse_design_input(
      R"({"kind": "lqr", "time": "discrete", "A": [[[1]]], "B": [[1]], "Q": [[1]], "R": [[1]]})");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("\"A\"[0][0] must be a number, got a list"), std::string::npos)
      << r.message();
}

TEST(design_json_hostile, LongListsManyKeysAndManyValuesAreRefusedEarly) {
  const auto long_list = dj::parse_design_input(R"({"kind": "lqr", "A": [)" +
                                                repeated("0, ", 5'000'000) + "0]}");
  EXPECT_EQ(long_list.message(), "\"A\": a list of more than 64 entries; a matrix has at most 12 "
                                 "rows of at most 12 numbers");
  // A million distinct keys: refused at the 33rd (the duplicate check was quadratic: minutes).
  std::string keys = "{";
  for (int i = 0; i < 1'000'000; ++i) keys += (i ? ",\"k" : "\"k") + std::to_string(i) + "\":1";
  keys += "}";
  EXPECT_EQ(dj::parse_design_input(keys).message(),
            "an object with more than 32 keys (allowed: kind, time, A, B, E, Q, R, Rd, dt)");
  // 64 x 64 lists of 64 are within each bound but not within the total
  const std::string row = "[" + repeated("0,", 63) + "0]";
  const std::string matrix = "[" + repeated(row + ",", 63) + row + "]";
  std::string many = "{";
  for (int i = 0; i < 30; ++i) many += (i ? ",\"m" : "\"m") + std::to_string(i) + "\":" + matrix;
  many += "}";
  EXPECT_EQ(dj::parse_design_input(many).message(),
            "more than 100000 values; a design problem has at most a few hundred numbers");
  // and a duplicate key is still found (and named), in the root and nested
  EXPECT_EQ(dj::parse_design_input(R"({"A": [], "A": []})").message(),
            "duplicate key \"A\" (every key may appear only once)");
}

TEST(design_json_hostile, TheLargestProblemIsWithinEveryBound) {
  // 12 states, 4 inputs, 4 disturbances: the largest problem the solvers take.
  Json j = Json::object();
  j["kind"] = "game";
  j["time"] = "discrete";
  const auto eye = [](int n, double d) {
    Json m = Json::array();
    for (int i = 0; i < n; ++i) {
      Json r = Json::array();
      for (int k = 0; k < n; ++k) r.push_back(i == k ? d : 0.0);
      m.push_back(r);
    }
    return m;
  };
  const auto ones = [](int n, int m, double v) {
    Json out = Json::array();
    for (int i = 0; i < n; ++i) out.push_back(Json(std::vector<double>(static_cast<std::size_t>(m), v)));
    return out;
  };
  j["A"] = eye(12, 0.5);
  j["B"] = ones(12, 4, 1.0);
  j["E"] = ones(12, 4, 0.1);
  j["Q"] = eye(12, 1.0);
  j["R"] = eye(4, 1.0);
  j["Rd"] = eye(4, 100.0);
  const auto r = dj::parse_design_input(dj::to_text(j));
  EXPECT_TRUE(r.ok()) << r.message();
}

TEST(design_json_hostile, MessagesQuoteLongTokensByTheirStart) {
  const std::string huge_number = R"({"A": [[)" + std::string(2'000'000, '9') + "]]}";
  const auto r = dj::parse_design_input(huge_number);
  ASSERT_FALSE(r.ok());
  EXPECT_LT(r.message().size(), 1000U) << r.message().substr(0, 200);
  const auto bad_literal = dj::parse_design_input(R"({"A": )" + std::string(2'000'000, 't') + "}");
  ASSERT_FALSE(bad_literal.ok());
  EXPECT_LT(bad_literal.message().size(), 1000U);
}

}  // namespace

// ---- design flags: designs that solve but would fly badly (issue 15) ------------------------

namespace design_flags_tests {

std::vector<std::string> flags_of(const lqdg::RigConfig& cfg) {
  return lqdg::host::design_flags(lqdg::host::design_rig_double(cfg, false), cfg);
}

bool any_has(const std::vector<std::string>& flags, const std::string& what) {
  return std::any_of(flags.begin(), flags.end(),
                     [&](const std::string& f) { return f.find(what) != std::string::npos; });
}

std::string joined(const std::vector<std::string>& flags) {
  std::string s;
  for (const std::string& f : flags) s += f + "\n";
  return s;
}

TEST(design_flags, TheShippedRigHasNone) {
  const lqdg::RigConfig cfg = lqdg::default_rig_config();
  const auto design = lqdg::host::design_rig_double(cfg, false);
  EXPECT_TRUE(lqdg::host::design_flags(design, cfg).empty())
      << joined(lqdg::host::design_flags(design, cfg));
  const Json j = lqdg::host::rig_to_json(design, cfg, "rig.toml");
  EXPECT_EQ(j.at("flags"), Json::array());
  EXPECT_EQ(lqdg::host::rig_table(design, cfg, "rig.toml").find("flags"), std::string::npos);
}

TEST(design_flags, AnAngleGainBeyondTheRotorsAuthorityIsFlaggedSaturated) {
  lqdg::RigConfig cfg = lqdg::default_rig_config();
  cfg.design.lqr[0].q = {1.0, 1e9};  // roll LQR: 1 deg of angle error asks for far too much
  const auto design = lqdg::host::design_rig_double(cfg, false);
  ASSERT_TRUE(design.lqr[0].ok());
  const double per_degree = std::abs(design.lqr[0].K(0, 1)) * 3.14159265358979323846 / 180.0;
  const double authority = lqdg::axis_torque_authority(cfg, 0);
  ASSERT_GT(per_degree, authority);  // the premise, from the design itself
  const std::vector<std::string> flags = lqdg::host::design_flags(design, cfg);
  EXPECT_TRUE(any_has(flags, "roll lqr: a 1 deg angle error alone demands")) << joined(flags);
  EXPECT_FALSE(any_has(flags, "pitch")) << joined(flags);
  // and the report says it, in the table and the JSON
  EXPECT_NE(lqdg::host::rig_table(design, cfg, "r.toml").find("flags (the designs solve, but would "
                                                                "fly badly):\n  - roll lqr: "),
            std::string::npos);
  const Json j = lqdg::host::rig_to_json(design, cfg, "r.toml");
  ASSERT_FALSE(j.at("flags").empty());
  EXPECT_NE(j.at("flags").at(0).get<std::string>().find("roll lqr"), std::string::npos);
}

TEST(design_flags, ASlowModeIsFlaggedWithItsTimeConstant) {
  lqdg::RigConfig cfg = lqdg::default_rig_config();
  cfg.design.lqr[1].q = {1e-6, 1e-6};  // pitch LQR: hardly any weight, barely stabilised
  cfg.design.lqr[1].r = 100.0;
  const auto design = lqdg::host::design_rig_double(cfg, false);
  ASSERT_TRUE(design.lqr[1].ok());
  double slowest = 1e300;  // the time constant, from the eigenvalues: dt / |ln |z||
  const auto poles1 = design.lqr[1].controller_eigenvalues();
  for (Eigen::Index i = 0; i < poles1.size(); ++i) {
    slowest = std::min(slowest, -std::log(std::abs(poles1(i))));
  }
  ASSERT_GT(cfg.loop.period_s / slowest, lqdg::host::kSlowModeTimeConstantS);
  const std::vector<std::string> flags = lqdg::host::design_flags(design, cfg);
  EXPECT_TRUE(any_has(flags, "pitch lqr: its slowest closed-loop mode has a time constant of "))
      << joined(flags);
}

TEST(design_flags, AModeFasterThanTheLoopPeriodIsFlagged) {
  lqdg::RigConfig cfg = lqdg::default_rig_config();
  cfg.design.lqr[2].q = {1e4, 1e4};  // yaw LQR: near dead-beat
  cfg.design.lqr[2].r = 1e-3;
  const auto design = lqdg::host::design_rig_double(cfg, false);
  ASSERT_TRUE(design.lqr[2].ok());
  double fastest = 0.0;  // |ln |z|| per period: above 1, faster than one period
  const auto poles2 = design.lqr[2].controller_eigenvalues();
  for (Eigen::Index i = 0; i < poles2.size(); ++i) {
    fastest = std::max(fastest, -std::log(std::abs(poles2(i))));
  }
  ASSERT_GT(fastest, 1.0);
  const std::vector<std::string> flags = lqdg::host::design_flags(design, cfg);
  EXPECT_TRUE(any_has(flags, "yaw lqr: a closed-loop mode with a time constant of ")) << joined(flags);
}

}  // namespace design_flags_tests
