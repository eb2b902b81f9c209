#pragma once
// Expected<T>: the recoverable-error channel of every padface library.
//
// WHAT THIS REPRESENTS: either a value of type T or an Error carrying a
// message that a user can act on (it names the file, the field and what was
// wrong). Libraries return it instead of printing and carrying on; broken
// preconditions (programming errors) fail fast with PADFACE_CHECK instead.
//
// THREAD SAFETY: a plain value type.

#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <variant>

namespace padface {

struct Error {
  std::string message;
};

template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Expected(Error error) : v_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }

  // Requires ok().
  const T& value() const& { CheckOk(); return std::get<T>(v_); }
  T& value() & { CheckOk(); return std::get<T>(v_); }
  T&& value() && { CheckOk(); return std::get<T>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  // Requires !ok().
  const Error& error() const {
    if (ok()) {
      std::fprintf(stderr, "padface: Expected::error() called on a value\n");
      std::abort();
    }
    return std::get<Error>(v_);
  }

 private:
  void CheckOk() const {
    if (!ok()) {
      std::fprintf(stderr, "padface: Expected::value() on error: %s\n",
                   std::get<Error>(v_).message.c_str());
      std::abort();
    }
  }
  std::variant<T, Error> v_;
};

// Expected<void> equivalent.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT
  static Status Ok() { return Status(); }
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const { return error_; }

 private:
  Error error_;
  bool ok_ = true;
};

}  // namespace padface

// Fails fast on a broken precondition (a programming error, not bad input).
#define PADFACE_CHECK(cond, msg)                                             \
  do {                                                                       \
    if (!(cond)) {                                                           \
      std::fprintf(stderr, "padface: check failed at %s:%d: %s (%s)\n",      \
                   __FILE__, __LINE__, #cond, msg);                          \
      std::abort();                                                          \
    }                                                                        \
  } while (0)
