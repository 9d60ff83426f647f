// printf-style formatting into std::string for the host libraries' messages and reports.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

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

/// A value from the command line or a file as a message quotes it: whole up to `max`
/// characters, else its first `max` (never half a UTF-8 sequence) and "... (N bytes)";
/// control characters and bytes that are not UTF-8 shown as \xHH, so that a hostile value can
/// neither flood the terminal nor drive it.
[[nodiscard]] std::string quoted_prefix(std::string_view s, std::size_t max = 80);

/// A path as a message quotes it: quoted_prefix() to PATH_MAX (4096), so that a real path is
/// always shown whole and a megabyte of argument is not.
[[nodiscard]] std::string quoted_path(std::string_view path);

/// `message` with every whitespace-separated word longer than 80 characters replaced by its
/// quoted_prefix(), and at most about 2000 characters in all: a message that quotes what it
/// refused (a library's, CLI11's) stays readable however long the refused value was.
[[nodiscard]] std::string bounded_message(std::string_view message);

}  // namespace lqdg::host
