// printf-style formatting into std::string (lqdg/host/text_format.hpp).
#include "lqdg/host/text_format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace lqdg::host {

std::string format(const char* fmt, ...) {
  char buf[1024];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  if (n < 0) return std::string(fmt);
  return std::string(buf, std::min(static_cast<std::size_t>(n), sizeof buf - 1));
}

void appendf(std::string& out, const char* fmt, ...) {
  char buf[1024];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  if (n > 0) out.append(buf, std::min(static_cast<std::size_t>(n), sizeof buf - 1));
}

std::string exact_number(double x) {
  char buf[40];
  const int n = std::snprintf(buf, sizeof buf, "%.17g", x);
  std::string s(buf, static_cast<std::size_t>(std::max(n, 0)));
  if (std::isfinite(x) && s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

}  // namespace lqdg::host
