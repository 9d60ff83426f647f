// printf-style formatting into std::string for the host libraries' messages and reports.
#pragma once

#include <string>

namespace lqdg::host {

/// The formatted text (at most 1023 characters; longer output is cut).
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
[[nodiscard]] std::string format(const char* fmt, ...);

/// Appends the formatted text to `out` (at most 1023 characters per call).
#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
void appendf(std::string& out, const char* fmt, ...);

/// The shortest exact decimal form of `x` (17 significant digits, always with a '.', an 'e' or
/// "nan"/"inf"): what JSON output and the generated gains header write.
[[nodiscard]] std::string exact_number(double x);

}  // namespace lqdg::host
