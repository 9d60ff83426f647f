// quoted_prefix, quoted_path and bounded_message: a message quotes a bad value by a bounded
// prefix, never whole, and never passes control bytes or broken UTF-8 to the terminal.
#include <gtest/gtest.h>

#include <string>

#include "lqdg/host/text_format.hpp"

namespace lqdg::host {
namespace {

TEST(QuotedPrefix, ShortValuesWholeLongOnesByTheirStartAndLength) {
  EXPECT_EQ(quoted_prefix("roll:10"), "roll:10");
  EXPECT_EQ(quoted_prefix(std::string(80, 'x')), std::string(80, 'x'));
  const std::string mb(1'000'000, 'y');
  const std::string q = quoted_prefix(mb);
  EXPECT_EQ(q, std::string(80, 'y') + "... (1000000 bytes)");
  EXPECT_EQ(quoted_prefix("abcdef", 3), "abc... (6 bytes)");
}

TEST(QuotedPrefix, NeverCutsAUtf8SequenceAndEscapesWhatIsNotText) {
  // 80 two-byte characters are 80 characters, shown whole; the 81st starts the cut.
  std::string s;
  for (int i = 0; i < 81; ++i) s += "\xC3\xA9";  // é
  const std::string q = quoted_prefix(s);
  EXPECT_EQ(q.substr(0, 160), s.substr(0, 160));
  EXPECT_EQ(q.substr(160), "... (162 bytes)");
  EXPECT_EQ(quoted_prefix("a\x1b[31mb"), "a\\x1B[31mb");
  EXPECT_EQ(quoted_prefix("a\nb\x7f"), "a\\x0Ab\\x7F");
  EXPECT_EQ(quoted_prefix("\xC3"), "\\xC3");              // a sequence cut short
  EXPECT_EQ(quoted_prefix("\xC0\xAF"), "\\xC0\\xAF");     // overlong '/'
  EXPECT_EQ(quoted_prefix("\xED\xA0\x80"), "\\xED\\xA0\\x80");  // a surrogate
  EXPECT_EQ(quoted_prefix("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");  // above U+10FFFF
  EXPECT_EQ(quoted_prefix("\xF0\x9F\x98\x80"), "\xF0\x9F\x98\x80");      // U+1F600 is fine
}

TEST(QuotedPath, RealPathsWholeAMegabyteNot) {
  const std::string deep = "/" + std::string(300, 'd') + "/rig.toml";
  EXPECT_EQ(quoted_path(deep), deep);
  EXPECT_LT(quoted_path(std::string(1'000'000, 'p')).size(), 4200U);
}

TEST(BoundedMessage, LongWordsAreCutTheRestKept) {
  EXPECT_EQ(bounded_message("--duration: abc is not a number"),
            "--duration: abc is not a number");
  const std::string m = bounded_message("The following argument was not expected: " +
                                        std::string(1'000'000, 'z'));
  EXPECT_EQ(m, "The following argument was not expected: " + std::string(80, 'z') +
                   "... (1000000 bytes)");
  std::string many;
  for (int i = 0; i < 10'000; ++i) many += "word ";
  const std::string cut = bounded_message(many);
  EXPECT_LT(cut.size(), 2100U);
  EXPECT_NE(cut.find("(message cut)"), std::string::npos);
}

}  // namespace
}  // namespace lqdg::host
