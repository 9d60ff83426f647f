// The core's one reason type: a sentence saying what failed and what to change, in fixed storage.
//
// Every refusal in the core carries one — a design that has no solution (RiccatiSolution), a
// configuration value that validate() refuses (ConfigCheck), a loop set-up without valid gains
// (LoopSetup) — so a program prints `x.message.c_str()` the same way whatever refused, and no
// reason is cut at a different length in a different place. No heap, no exceptions: it formats
// with vsnprintf into its own array, truncating (never overflowing) at kMessageCapacity − 1
// characters.
#pragma once

#include <cstdarg>
#include <cstddef>
#include <cstdio>
#include <cstring>

namespace lqdg {

inline constexpr std::size_t kMessageCapacity = 480;  ///< bytes, the terminating NUL included

class Message {
 public:
  /// Replaces the text with printf-style formatted output.
#if defined(__GNUC__)
  __attribute__((format(printf, 2, 3)))
#endif
  void set(const char* fmt, ...) {
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(text_, sizeof text_, fmt, args);
    va_end(args);
  }
  /// Appends printf-style formatted output (truncated at the capacity).
#if defined(__GNUC__)
  __attribute__((format(printf, 2, 3)))
#endif
  void append(const char* fmt, ...) {
    const std::size_t used = std::strlen(text_);
    if (used + 1 >= sizeof text_) return;
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(text_ + used, sizeof text_ - used, fmt, args);
    va_end(args);
  }
  void clear() { text_[0] = '\0'; }
  [[nodiscard]] const char* c_str() const { return text_; }
  [[nodiscard]] bool empty() const { return text_[0] == '\0'; }
  [[nodiscard]] static constexpr std::size_t capacity() { return kMessageCapacity; }

 private:
  char text_[kMessageCapacity] = {};
};

}  // namespace lqdg
