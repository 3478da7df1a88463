#pragma once

#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>
#include <variant>

namespace glocal {

// Why an expected failure happened, in words for the operator.
struct Error {
  std::string reason;
};

// The value of an operation that can fail in an expected way, or the reason it failed.
// Reading the value of a failed result is an invariant violation and aborts.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    CheckOk();
    return std::get<0>(v_);
  }
  const T& value() const& {
    CheckOk();
    return std::get<0>(v_);
  }
  T&& value() && {
    CheckOk();
    return std::get<0>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const std::string& reason() const {
    static const std::string kNone;
    return ok() ? kNone : std::get<1>(v_).reason;
  }
  const Error& error() const { return std::get<1>(v_); }

 private:
  void CheckOk() const {
    if (!ok()) {
      std::cerr << "glocal: value() of a failed Result: " << std::get<1>(v_).reason << std::endl;
      std::abort();
    }
  }
  std::variant<T, Error> v_;
};

// An invariant violation (DESIGN.md §5: errors): prints the message and aborts.
[[noreturn]] inline void Die(const std::string& message) {
  std::cerr << "glocal: " << message << std::endl;
  std::abort();
}

// Success or a reason, for operations without a value.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : reason_(std::move(error.reason)), ok_(false) {}  // NOLINT
  static Status Ok() { return {}; }

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string reason_;
  bool ok_ = true;
};

}  // namespace glocal
