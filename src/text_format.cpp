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

namespace {

/// Length of the valid UTF-8 sequence at the start of `s` (0: not valid UTF-8 there).
std::size_t utf8_length(std::string_view s) {
  const auto b = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
  const unsigned char c = b(0);
  std::size_t n = 0;
  if (c < 0x80U) return 1;
  if (c >= 0xC2U && c <= 0xDFU) n = 2;
  else if (c >= 0xE0U && c <= 0xEFU) n = 3;
  else if (c >= 0xF0U && c <= 0xF4U) n = 4;
  else return 0;
  if (s.size() < n) return 0;
  for (std::size_t i = 1; i < n; ++i)
    if ((b(i) & 0xC0U) != 0x80U) return 0;
  // overlong three- and four-byte forms, surrogates, beyond U+10FFFF
  if (n == 3 && ((c == 0xE0U && b(1) < 0xA0U) || (c == 0xEDU && b(1) >= 0xA0U))) return 0;
  if (n == 4 && ((c == 0xF0U && b(1) < 0x90U) || (c == 0xF4U && b(1) >= 0x90U))) return 0;
  return n;
}

}  // namespace

std::string quoted_prefix(std::string_view s, std::size_t max) {
  std::string out;
  std::size_t i = 0, shown = 0;
  while (i < s.size() && shown < max) {
    const std::size_t n = utf8_length(s.substr(i));
    const auto c = static_cast<unsigned char>(s[i]);
    if (n == 0 || (n == 1 && (c < 0x20U || c == 0x7FU))) {
      appendf(out, "\\x%02X", static_cast<unsigned>(c));
      i += 1;
    } else {
      out.append(s.substr(i, n));
      i += n;
    }
    ++shown;
  }
  if (i < s.size()) appendf(out, "... (%zu bytes)", s.size());
  return out;
}

std::string quoted_path(std::string_view path) { return quoted_prefix(path, 4096); }

std::string bounded_message(std::string_view message) {
  constexpr std::size_t kWord = 80, kTotal = 2000;
  std::string out;
  std::size_t i = 0;
  while (i < message.size() && out.size() < kTotal) {
    const bool space = message[i] == ' ' || message[i] == '\n' || message[i] == '\t';
    if (space) {
      out += message[i++];
      continue;
    }
    std::size_t j = i;
    while (j < message.size() && message[j] != ' ' && message[j] != '\n' && message[j] != '\t') ++j;
    out += quoted_prefix(message.substr(i, j - i), kWord);
    i = j;
  }
  if (i < message.size()) out += " ... (message cut)";
  return out;
}

}  // namespace lqdg::host
