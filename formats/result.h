// Result types for everything that reads untrusted bytes: a value or a one-line error.
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace mepack {

// Success, or a one-line error message meant for the user ("truncated GLB: chunk past end").
class Status {
 public:
  Status() = default;
  static Status error(std::string message) {
    Status s;
    s.message_ = std::move(message);
    s.failed_ = true;
    return s;
  }
  bool ok() const { return !failed_; }
  const std::string& message() const { return message_; }

 private:
  std::string message_;
  bool failed_ = false;
};

template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design, as StatusOr
  Result(Status status) : status_(std::move(status)) {}  // NOLINT
  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  const std::string& error() const { return status_.message(); }
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T&& take() { return std::move(*value_); }

 private:
  std::optional<T> value_;
  Status status_;
};

#define MEPACK_RETURN_IF_ERROR(expr)        \
  do {                                      \
    ::mepack::Status status_ = (expr);      \
    if (!status_.ok()) return status_;      \
  } while (0)

}  // namespace mepack
