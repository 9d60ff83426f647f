// printf-style formatting into std::string for the host libraries' messages and reports.
#pragma once

#include <string>

namespace lqdg::host {

#if defined(__GNUC__)
#define LQDG_PRINTF_LIKE(fmt_arg, first_arg) __attribute__((format(printf, fmt_arg, first_arg)))
#else
#define LQDG_PRINTF_LIKE(fmt_arg, first_arg)
#endif

/// The formatted text (at most 1023 characters; longer output is cut).
[[nodiscard]] std::string format(const char* fmt, ...) LQDG_PRINTF_LIKE(1, 2);

/// Appends the formatted text to `out` (at most 1023 characters per call).
void appendf(std::string& out, const char* fmt, ...) LQDG_PRINTF_LIKE(2, 3);

/// The shortest exact decimal form of `x` (17 significant digits, always with a '.', an 'e' or
/// "nan"/"inf"): what JSON output and the generated gains header write.
[[nodiscard]] std::string exact_number(double x);

}  // namespace lqdg::host
