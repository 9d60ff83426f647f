// The programs' shared command-line conventions (lqdg/host/cli.hpp).
#include "lqdg/host/cli.hpp"

#include <charconv>
#include <cmath>
#include <iostream>
#include <system_error>

#include "lqdg/host/text_format.hpp"

namespace lqdg::host::cli {

namespace {

/// `s` without one leading '+' (CLI11 converts "+5"; std::from_chars does not take it).
std::string_view unsigned_text(std::string_view s) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  return s;
}

std::string with_unit(std::string text, std::string_view unit) {
  if (!unit.empty()) {
    text += ' ';
    text += unit;
  }
  return text;
}

}  // namespace

std::string range_text(double lo, double hi, std::string_view unit, Ends ends) {
  const bool open_lo = ends == Ends::open_low || ends == Ends::open;
  const bool open_hi = ends == Ends::open_high || ends == Ends::open;
  return with_unit(format("%c%.10g, %.10g%c", open_lo ? '(' : '[', lo, hi, open_hi ? ')' : ']'),
                   unit);
}

CLI::Validator number(double lo, double hi, std::string_view unit, Ends ends) {
  const std::string range = range_text(lo, hi, unit, ends);
  const bool open_lo = ends == Ends::open_low || ends == Ends::open;
  const bool open_hi = ends == Ends::open_high || ends == Ends::open;
  return CLI::Validator(
      [=](std::string& value) -> std::string {
        const std::string_view s = unsigned_text(value);
        double v = 0.0;
        const char* end = s.data() + s.size();
        const auto r = std::from_chars(s.data(), end, v);
        if (s.empty() || r.ec == std::errc::invalid_argument || r.ptr != end) {
          return quoted_prefix(value) + " is not a number; expected a number in " + range;
        }
        if (r.ec == std::errc::result_out_of_range) {
          return quoted_prefix(value) + " is out of the range of a double; expected " + range;
        }
        if (!std::isfinite(v)) {
          return quoted_prefix(value) + " is not a finite number; expected a number in " + range;
        }
        const bool low_ok = open_lo ? v > lo : v >= lo;
        const bool high_ok = open_hi ? v < hi : v <= hi;
        if (!low_ok || !high_ok) return quoted_prefix(value) + " is outside " + range;
        return {};
      },
      range);
}

CLI::Validator integer(std::int64_t lo, std::int64_t hi, std::string_view unit) {
  const std::string range = with_unit(format("[%lld, %lld]", static_cast<long long>(lo),
                                             static_cast<long long>(hi)),
                                      unit);
  return CLI::Validator(
      [=](std::string& value) -> std::string {
        const std::string_view s = unsigned_text(value);
        std::int64_t v = 0;
        const char* end = s.data() + s.size();
        const auto r = std::from_chars(s.data(), end, v);
        if (s.empty() || r.ec == std::errc::invalid_argument || r.ptr != end) {
          return quoted_prefix(value) + " is not a whole number; expected an integer in " + range;
        }
        if (r.ec == std::errc::result_out_of_range || v < lo || v > hi) {
          return quoted_prefix(value) + " is outside " + range;
        }
        return {};
      },
      range);
}

std::optional<int> parse(CLI::App& app, int argc, const char* const* argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // CLI11's other successes
    std::cerr << app.get_name() << ": " << bounded_message(e.what()) << "\n"
              << "Run with --help for more information.\n";
    return kExitUsage;
  }
  return std::nullopt;
}

}  // namespace lqdg::host::cli
