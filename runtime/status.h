#pragma once
// Recoverable failures: a Status or a Result<T> carrying a message that names the input and what
// is wrong with it. No exception crosses a module's public API; wrappers turn third-party
// exceptions and bool results into these. Broken invariants are MACHTEX_CHECK (check.h) instead.

#include <optional>
#include <string>
#include <utility>

namespace machtex {

class [[nodiscard]] Status {
 public:
  Status() = default;  // success
  static Status ok() { return Status(); }
  static Status error(std::string message) { return Status(std::move(message), true); }

  bool is_ok() const { return !failed_; }
  explicit operator bool() const { return !failed_; }
  const std::string& message() const { return message_; }

  // Prefixes the message with context ("cameras.json: " + message); no-op on success.
  Status& prefix(const std::string& context) {
    if (failed_) message_ = context + ": " + message_;
    return *this;
  }

 private:
  Status(std::string message, bool failed) : message_(std::move(message)), failed_(failed) {}
  std::string message_;
  bool failed_ = false;
};

// Either a value or an error message. Construct from a T (success) or from a failed Status.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}                  // NOLINT: implicit on purpose
  Result(Status status) : status_(std::move(status)) {           // NOLINT
    if (status_.is_ok()) status_ = Status::error("internal: Result built from an ok Status");
  }

  bool is_ok() const { return value_.has_value(); }
  explicit operator bool() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  const std::string& message() const { return status_.message(); }

  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() & { return *value_; }
  const T& operator*() const& { return *value_; }
  T&& operator*() && { return std::move(*value_); }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace machtex

// Returns early from a function returning Status or Result<...> when `expr` (a Status) failed.
#define MACHTEX_RETURN_IF_ERROR(expr)           \
  do {                                          \
    ::machtex::Status machtex_status_ = (expr); \
    if (!machtex_status_) return machtex_status_; \
  } while (0)
