// The one strict TOML reader (rig config and SIL scenarios): every refusal is
// `file:line:col: key: reason`, at the value (or the table of a missing key), and the first
// error is the one kept.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "lqdg/host/toml_reader.hpp"

namespace lqdg::host {
namespace {

constexpr std::array<const char*, 3> kColours{"red", "green", "blue"};

/// Reads [t] of `text` with every kind of read, the way a loader does; the error or "".
struct Read {
  double x = 1.5;
  int n = 7;
  std::uint64_t seed = 3;
  std::string name = "default";
  std::size_t colour = 0;
  std::array<double, 3> v{0, 0, 0};
  std::vector<int> items;
  std::string error;
};

Read read(const std::string& text, Need need = Need::optional) {
  Read r;
  Result<TomlDocument> doc = TomlDocument::parse(text, "t.toml");
  if (!doc) {
    r.error = doc.message();
    return r;
  }
  TomlTable t = doc->root().table("t", need);
  const bool ok = doc->root().only({"t", "item"}) &&
                  t.only({"x", "n", "seed", "name", "colour", "v"}) &&
                  t.number("x", r.x, need, "metres") && t.integer("n", r.n, need, "a count") &&
                  t.integer("seed", r.seed, need, "a seed") &&
                  t.string("name", r.name, need, "a name") &&
                  t.choice("colour", kColours, r.colour, need, "colour") &&
                  t.numbers("v", r.v, need, "[x, y, z]", "a coordinate") &&
                  doc->root().tables("item", [&](TomlTable& it) {
                    int k = 0;
                    if (!it.only({"k"}) || !it.integer("k", k, Need::required, "a number")) {
                      return false;
                    }
                    r.items.push_back(k);
                    return true;
                  });
  EXPECT_EQ(ok, !doc->failed());
  if (!ok) r.error = doc->error().message;
  return r;
}

TEST(TomlReader, ReadsEveryKindOfValue) {
  const Read r = read("[t]\nx = 2\nn = -4\nseed = 9\nname = \"a\"\ncolour = \"blue\"\n"
                      "v = [1, 2.5, -3]\n[[item]]\nk = 1\n[[item]]\nk = 2\n");
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.x, 2.0);
  EXPECT_EQ(r.n, -4);
  EXPECT_EQ(r.seed, 9U);
  EXPECT_EQ(r.name, "a");
  EXPECT_EQ(r.colour, 2U);
  EXPECT_EQ(r.v, (std::array<double, 3>{1.0, 2.5, -3.0}));
  EXPECT_EQ(r.items, (std::vector<int>{1, 2}));
}

TEST(TomlReader, OptionalKeysAndTablesKeepTheirDefaults) {
  const Read r = read("");
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.x, 1.5);
  EXPECT_EQ(r.n, 7);
  EXPECT_EQ(r.seed, 3U);
  EXPECT_EQ(r.name, "default");
}

TEST(TomlReader, EveryRefusalNamesFileLineColumnKeyAndReason) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[t]\nxx = 1\n", "t.toml:2:1: t.xx: unknown key (valid in [t]: x, n, seed, name, colour, v)"},
      {"[u]\n", "t.toml:1:2: u: unknown table (valid in the top level: t, item)"},
      {"[t]\nx = \"1\"\n",
       "t.toml:2:5: t.x: expected a number (metres), got a string; write it without quotes, e.g. "
       "0.5 or 1e-3"},
      {"[t]\nn = 1.0\n",
       "t.toml:2:5: t.n: expected an integer (a count), got a floating-point number; write it "
       "without a decimal point, e.g. 10"},
      {"[t]\nn = 3000000000\n", "t.toml:2:5: t.n: integer out of range (a count), got 3000000000"},
      {"[t]\nseed = -1\n", "t.toml:2:8: t.seed: must be >= 0 (a seed), got -1"},
      {"[t]\ncolour = \"pink\"\n",
       "t.toml:2:10: t.colour: unknown colour 'pink'; valid values are \"red\", \"green\", "
       "\"blue\""},
      {"[t]\nv = [1, 2]\n",
       "t.toml:2:5: t.v: expected an array of 3 numbers [x, y, z], got 2 entries; give exactly 3"},
      {"[t]\nv = [1, \"b\", 3]\n",
       "t.toml:2:9: t.v[1]: expected a number (a coordinate), got a string; write it without "
       "quotes, e.g. 0.5 or 1e-3"},
      {"t = 1\n", "t.toml:1:5: t: expected a table [t], got an integer"},
      {"[[item]]\nk = 1\n[[item]]\nj = 2\n",
       "t.toml:4:1: item[1].j: unknown key (valid in [item[1]]: k)"},
      {"[[item]]\n", "t.toml:1:1: item[0].k: missing required key; add 'k = <a number>' to "
                     "[item[0]]"},
      {"[t\n", "t.toml:1:3: TOML syntax error: Error while parsing table header: expected ']', "
               "saw '\\n'"},
  };
  for (const auto& [text, want] : cases) EXPECT_EQ(read(text).error, want) << text;
}

TEST(TomlReader, MissingRequiredKeysAndTablesSayWhatToAdd) {
  EXPECT_EQ(read("", Need::required).error,
            "t.toml: t: missing required table; add a [t] section");
  EXPECT_EQ(read("[t]\n", Need::required).error,
            "t.toml:1:1: t.x: missing required key; add 'x = <metres>' to [t]");
  EXPECT_EQ(read("[t]\nx = 1\nn = 1\nseed = 1\nname = \"a\"\n", Need::required).error,
            "t.toml:1:1: t.colour: missing required key; add 'colour = \"red\"' to [t] (valid "
            "values: \"red\", \"green\", \"blue\")");
}

TEST(TomlReader, TheFirstErrorIsKeptAndLaterReadsFail) {
  Result<TomlDocument> doc = TomlDocument::parse("[t]\nx = \"a\"\ny = \"b\"\n", "t.toml");
  ASSERT_TRUE(doc.ok());
  TomlTable t = doc->root().table("t", Need::required);
  double x = 0, y = 0;
  EXPECT_FALSE(t.number("x", x, Need::required, "m"));
  EXPECT_FALSE(t.number("y", y, Need::required, "m"));
  EXPECT_EQ(doc->error().message.rfind("t.toml:2:5: t.x:", 0), 0U) << doc->error().message;
}

TEST(TomlReader, ALaterCheckIsReportedAtTheValuesPosition) {
  Result<TomlDocument> doc = TomlDocument::parse("[t]\n\n  v = [1, 2, 3]\nx = 4\n", "t.toml");
  ASSERT_TRUE(doc.ok());
  TomlTable t = doc->root().table("t", Need::required);
  std::array<double, 3> v{};
  double x = 0;
  ASSERT_TRUE(t.numbers("v", v, Need::required, "[x, y, z]", "a coordinate"));
  ASSERT_TRUE(t.number("x", x, Need::required, "m"));
  // A check that names an element, the array, or a key never read.
  {
    Result<TomlDocument> d2 = TomlDocument::parse("[t]\nx = 4\n", "t.toml");
    ASSERT_TRUE(d2.ok());
    EXPECT_FALSE(d2->fail_at("t.nothing", "is wrong"));
    EXPECT_EQ(d2->error().message, "t.toml: t.nothing: is wrong");
  }
  EXPECT_FALSE(doc->fail_at("t.v[2]", "must be positive"));
  EXPECT_EQ(doc->error().message, "t.toml:3:14: t.v[2]: must be positive");
}

// ---- what toml++ 3.3 cannot take: refused before it parses ---------------------------------

std::string parts(const std::string& part, std::size_t n) {
  std::string s = part;
  for (std::size_t i = 1; i < n; ++i) s += "." + part;
  return s;
}

// A dotted key of 300,000 parts (600 KB, under the 1 MiB file limits) overflowed the stack in
// toml++ (SIGSEGV) when loading a config or a scenario.
TEST(TomlReaderHostile, DeepDottedKeysAndNestingAreRefusedWithThePosition) {
  EXPECT_EQ(TomlDocument::parse(parts("a", 300'000) + " = 1\n", "t.toml").message(),
            "t.toml:1:128: a dotted key of more than 64 parts; nothing in a configuration or a "
            "scenario is nested that deep");
  EXPECT_EQ(TomlDocument::parse("x = 1\n[" + parts("a", 300'000) + "]\n", "t.toml").message(),
            "t.toml:2:129: a dotted key of more than 64 parts; nothing in a configuration or a "
            "scenario is nested that deep");
  // quoted parts count too: refused at the 64th dot ("q". is 4 bytes: offset 4 * 63 + 3)
  EXPECT_EQ(TomlDocument::parse(parts("\"q\"", 100) + " = 1", "t.toml").message().substr(0, 50),
            "t.toml:1:256: a dotted key of more than 64 parts; ");
  EXPECT_EQ(TomlDocument::parse("a." + parts("'q'", 99) + " = 1", "t.toml").message().substr(0, 50),
            "t.toml:1:254: a dotted key of more than 64 parts; ");
  const Result<TomlDocument> most = TomlDocument::parse(parts("\"q\"", 64) + " = 1", "t.toml");
  EXPECT_TRUE(most.ok()) << most.message();
  EXPECT_NE(TomlDocument::parse("a = " + std::string(100'000, '['), "t.toml").message().find(
                "t.toml:1:69: arrays or inline tables nested more than 64 deep"),
            std::string::npos);
  EXPECT_NE(TomlDocument::parse("a = " + std::string(100'000, '{'), "t.toml").message().find(
                "nested more than 64 deep"),
            std::string::npos);
}

TEST(TomlReaderHostile, WhatLooksNestedInsideStringsAndCommentsIsNotCounted) {
  const std::string dots = parts("a", 200);
  const std::string text = "[" + parts("k", 64) + "]\n"   // 64 parts: the most there is
                           "s = \"" + dots + "\"\n"
                           "l = '" + dots + "'\n"
                           "m = \"\"\"\n" + dots + "\n[[[[\"\"\"\n"
                           "n = '''" + dots + "\n[[[[{{{{'''\n"
                           "# " + dots + " [[[[[[\n"
                           "f = 1.5\n";
  const Result<TomlDocument> doc = TomlDocument::parse(text, "t.toml");
  EXPECT_TRUE(doc.ok()) << doc.message();
}

// toml++ 3.3 (Debian 12) reaches __builtin_unreachable classifying some non-ASCII characters
// as whitespace: undefined behaviour, found by tests/fuzz/fuzz_toml.cpp
// (marzer/tomlplusplus#190, #295). Outside strings and comments they are never valid TOML.
TEST(TomlReaderHostile, NonAsciiWhereTomlxxMishandlesItIsRefused) {
  EXPECT_EQ(TomlDocument::parse("\xcc\xaa", "t.toml").message(),
            "t.toml:1:1: a non-ASCII character outside a string or a comment (TOML allows them "
            "only in strings and comments)");
  EXPECT_NE(TomlDocument::parse("x = 1 \xc2\xb0\n", "t.toml").message().find(
                "t.toml:1:7: a non-ASCII character outside a string"),
            std::string::npos);
  EXPECT_NE(TomlDocument::parse("s = \"\"\"\\\n\xc2\xa7\"\"\"\n", "t.toml").message().find(
                "t.toml:2:1: a non-ASCII character right after a line-ending backslash"),
            std::string::npos);
  // where TOML allows them, they are read
  const Result<TomlDocument> ok = TomlDocument::parse(
      "\xef\xbb\xbf# r\xc3\xb4le \xc2\xb0\ns = \"\xc2\xb0" "C\"\nl = '\xc2\xa7'\n"
      "\"cl\xc3\xa9\" = 1\nm = \"\"\"\n\xc2\xa7\"\"\"\n",
      "t.toml");
  EXPECT_TRUE(ok.ok()) << ok.message();
}

TEST(TomlReaderHostile, MessagesQuoteLongKeysAndValuesByTheirStart) {
  const Read unknown_key = read("[t]\n" + std::string(500'000, 'k') + " = 1\n");
  EXPECT_LT(unknown_key.error.size(), 400U) << unknown_key.error.substr(0, 200);
  EXPECT_NE(unknown_key.error.find("(500000 bytes)"), std::string::npos) << unknown_key.error;
  const Read long_choice = read("[t]\ncolour = \"" + std::string(500'000, 'c') + "\"\n");
  EXPECT_LT(long_choice.error.size(), 400U) << long_choice.error.substr(0, 200);
}

}  // namespace
}  // namespace lqdg::host
