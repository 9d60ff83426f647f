// The programs' shared command-line conventions (lqdg/host/cli.hpp): every numeric flag refuses
// NaN, the infinities and non-numbers with a bounded message, states its range in --help, and a
// usage error exits 2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "lqdg/host/cli.hpp"

namespace lqdg::host::cli {
namespace {

/// Runs `args` through an app with one double flag --x in `range` and one integer flag --n
/// in [-1, 99]; returns parse()'s outcome and what it printed on stderr.
struct Outcome {
  std::optional<int> rc;
  std::string err, out;
  double x = 0.5;
  std::int64_t n = 0;
};
Outcome run(std::vector<std::string> args, const CLI::Validator& range) {
  Outcome o;
  CLI::App app{"test", "prog"};
  app.add_option("--x", o.x, "a number")->check(range)->capture_default_str();
  app.add_option("--n", o.n, "an integer")->check(integer(-1, 99, "us"));
  std::vector<const char*> argv{"prog"};
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream err, out;
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  o.rc = parse(app, static_cast<int>(argv.size()), argv.data());
  std::cerr.rdbuf(old_err);
  std::cout.rdbuf(old_out);
  o.err = err.str();
  o.out = out.str();
  return o;
}

TEST(CliNumber, TakesFiniteNumbersInRangeIncludingItsClosedEnds) {
  const CLI::Validator r = number(0.0, 10.0, "s");
  for (const char* ok : {"0", "10", "5.5", "+3", "1e-3"}) {
    SCOPED_TRACE(ok);
    const Outcome o = run({"--x", ok}, r);
    EXPECT_FALSE(o.rc.has_value()) << o.err;
  }
  EXPECT_DOUBLE_EQ(run({"--x", "+3"}, r).x, 3.0);
}

TEST(CliNumber, RefusesNanInfinitiesNonNumbersAndValuesOutsideWithExit2) {
  const CLI::Validator r = number(0.0, 10.0, "s", Ends::open_low);
  const std::vector<std::pair<std::string, std::string>> bad{
      {"nan", "not a finite number"},   {"NaN", "not a finite number"},
      {"-nan", "not a finite number"},  {"nan(0x1)", "not a finite number"},
      {"inf", "not a finite number"},   {"-inf", "not a finite number"},
      {"infinity", "not a finite number"}, {"1e400", "out of the range of a double"},
      {"abc", "not a number"},          {"", "not a number"},
      {" 5", "not a number"},           {"5s", "not a number"},
      {"0", "outside (0, 10] s"},       {"10.000001", "outside (0, 10] s"},
      {"-1", "outside (0, 10] s"}};
  for (const auto& [value, why] : bad) {
    SCOPED_TRACE(value);
    const Outcome o = run({"--x", value}, r);
    ASSERT_TRUE(o.rc.has_value());
    EXPECT_EQ(*o.rc, kExitUsage);
    EXPECT_NE(o.err.find("prog: --x: "), std::string::npos) << o.err;
    EXPECT_NE(o.err.find(why), std::string::npos) << o.err;
  }
}

TEST(CliInteger, WholeNumbersInRangeOnly) {
  const CLI::Validator r = number(0.0, 1.0);
  EXPECT_FALSE(run({"--n", "-1"}, r).rc.has_value());
  EXPECT_FALSE(run({"--n", "99"}, r).rc.has_value());
  for (const char* bad : {"100", "-2", "1.5", "1e2", "nan", "inf", "x", "99999999999999999999"}) {
    SCOPED_TRACE(bad);
    const Outcome o = run({"--n", bad}, r);
    ASSERT_TRUE(o.rc.has_value());
    EXPECT_EQ(*o.rc, kExitUsage);
    EXPECT_NE(o.err.find("[-1, 99] us"), std::string::npos) << o.err;
  }
}

TEST(CliHelp, StatesEveryRangeAndExits0) {
  const Outcome o = run({"--help"}, number(0.0002, 0.01, "s"));
  ASSERT_TRUE(o.rc.has_value());
  EXPECT_EQ(*o.rc, 0);
  EXPECT_NE(o.out.find("--x FLOAT:[0.0002, 0.01] s"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("--n INT:[-1, 99] us"), std::string::npos) << o.out;
  EXPECT_EQ(range_text(0, 86400, "s", Ends::open_low), "(0, 86400] s");
  EXPECT_EQ(range_text(-1, 1, "", Ends::open), "(-1, 1)");
}

TEST(CliUsageErrors, Exit2AndQuoteAMegabyteValueByItsStart) {
  const std::string mb(1'000'000, 'q');
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--x", mb}, std::vector<std::string>{mb},
        std::vector<std::string>{"--" + mb}, std::vector<std::string>{"--x"}}) {
    const Outcome o = run(args, number(0.0, 1.0));
    ASSERT_TRUE(o.rc.has_value());
    EXPECT_EQ(*o.rc, kExitUsage);
    EXPECT_LT(o.err.size(), 1000U) << o.err.substr(0, 200);
    EXPECT_EQ(o.err.rfind("prog: ", 0), 0U) << o.err.substr(0, 200);
  }
}

}  // namespace
}  // namespace lqdg::host::cli
