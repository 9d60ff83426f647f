// The host side's one error convention: a function that can fail returns Result<T>, which holds
// either the value or an Error saying why, as a sentence a person can act on.
//
// For anything read from a file the message has the form `file:line:col: key: reason` (the
// position and the key where they are known: `file: key: reason`, `file: reason`); for a flag,
// `--flag value: reason`. The core (include/lqdg) has its own, allocation-free equivalent,
// lqdg::Message; a host function that wraps a core refusal copies its text into an Error.
//
// std::expected is C++23 (not in GCC 12's C++20), hence this small type. Nothing here throws:
// reading value() of an error, or error() of a value, is a programming error caught by an
// assertion in debug builds.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace lqdg::host {

struct Error {
  std::string message;
};

/// An Error from its message.
[[nodiscard]] inline Error error(std::string message) { return Error{std::move(message)}; }

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit
  Result(Error e) : v_(std::in_place_index<1>, std::move(e)) {}      // NOLINT: implicit

  [[nodiscard]] bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  [[nodiscard]] T& value() & {
    assert(ok());
    return std::get<0>(v_);
  }
  [[nodiscard]] const T& value() const& {
    assert(ok());
    return std::get<0>(v_);
  }
  [[nodiscard]] T&& value() && {
    assert(ok());
    return std::get<0>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  [[nodiscard]] const Error& error() const {
    assert(!ok());
    return std::get<1>(v_);
  }
  /// The error's message ("" for a value).
  [[nodiscard]] const std::string& message() const {
    static const std::string kNone;
    return ok() ? kNone : std::get<1>(v_).message;
  }

 private:
  std::variant<T, Error> v_;
};

/// A Result without a value: success, or an Error.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error e) : error_(std::move(e)), ok_(false) {}  // NOLINT: implicit

  [[nodiscard]] bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  [[nodiscard]] const Error& error() const {
    assert(!ok_);
    return error_;
  }
  [[nodiscard]] const std::string& message() const { return error_.message; }

 private:
  Error error_;
  bool ok_ = true;
};

/// Success of a Result<void>.
[[nodiscard]] inline Result<void> ok() { return {}; }

}  // namespace lqdg::host
