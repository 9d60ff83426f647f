// The command-line conventions every program shares (CLI11): numeric flags that refuse NaN and
// the infinities and state their range in --help, one way to parse and exit, and the exit code
// of a usage error.
//
//   double step = 0.001;
//   app.add_option("--step", step, "simulation step")
//       ->check(cli::number(0.0002, 0.01, "s"))->capture_default_str();
//   if (const auto rc = cli::parse(app, argc, argv)) return *rc;
//
// --help then shows `--step FLOAT:[0.0002, 0.01] s=0.001`. CLI11's own range validators let
// NaN through (every comparison with NaN is false) and echo a bad value whole; these quote at
// most a bounded prefix of it (quoted_prefix, text_format.hpp).
//
// No program's options live here: the programs define their own; this is the shared part.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

namespace lqdg::host::cli {

/// Exit code of every program for a bad command line (unknown flag, bad value, missing
/// argument): 2, as for any other bad input. --help and --version exit 0.
inline constexpr int kExitUsage = 2;

/// Which ends of a number's range belong to it.
enum class Ends : std::uint8_t { closed, open_low, open_high, open };

/// A finite number in [lo, hi] (or the open interval `ends` says); NaN, the infinities and
/// anything that is not a number are refused. --help shows the range and `unit`.
[[nodiscard]] CLI::Validator number(double lo, double hi, std::string_view unit = {},
                                    Ends ends = Ends::closed);

/// An integer in [lo, hi] (no fraction, no exponent); --help shows the range and `unit`.
[[nodiscard]] CLI::Validator integer(std::int64_t lo, std::int64_t hi,
                                     std::string_view unit = {});

/// "[0.0002, 0.01] s", "(0, 86400] s": a range as --help and the messages state it.
[[nodiscard]] std::string range_text(double lo, double hi, std::string_view unit, Ends ends);

/// Parses the command line. Returns nothing when the program should go on, or the exit code
/// it should return: 0 after --help or --version (printed on stdout), kExitUsage after a
/// usage error, which is printed on stderr as "<program>: <message>" with every long word of
/// the message cut to a bounded prefix.
[[nodiscard]] std::optional<int> parse(CLI::App& app, int argc, const char* const* argv);

}  // namespace lqdg::host::cli
