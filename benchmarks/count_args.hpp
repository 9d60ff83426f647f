// The command line of the callgrind counters (lqdg-loop-count, lqdg-can-count,
// lqdg-design-count): `PROGRAM [MODE [N]]`, MODE one of the program's modes (default: the
// first), N the number of calls (default 10000), a positive decimal integer written out in
// full: "10x", "1e4", "-5" or a number beyond `long` is an error, not a truncated count.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

namespace lqdg::bench {

struct CountArgs {
  std::string_view mode;
  long n = 10000;
};

/// The mode and N, or nullopt after printing what is wrong and the usage to stderr (the
/// caller then exits with status 2).
inline std::optional<CountArgs> count_args(int argc, char** argv, const char* program,
                                           std::initializer_list<std::string_view> modes) {
  std::string list;
  for (const std::string_view m : modes) list += (list.empty() ? "" : "|") + std::string(m);
  const auto fail = [&](const std::string& why) {
    std::fprintf(stderr, "%s: %s\nusage: %s %s [N > 0]\n", program, why.c_str(), program,
                 list.c_str());
    return std::nullopt;
  };
  if (argc > 3) return fail("too many arguments");
  CountArgs a;
  a.mode = argc > 1 ? std::string_view(argv[1]) : *modes.begin();
  if (std::find(modes.begin(), modes.end(), a.mode) == modes.end()) {
    return fail("unknown mode '" + std::string(a.mode) + "'");
  }
  if (argc > 2) {
    const std::string_view s(argv[2]);
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), a.n);
    if (ec != std::errc{} || end != s.data() + s.size() || a.n <= 0) {
      return fail("N must be a positive integer, not '" + std::string(s) + "'");
    }
  }
  return a;
}

}  // namespace lqdg::bench
