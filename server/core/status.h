// Status and StatusOr<T>: how recoverable failures travel in Flatland.
//
// A Status is OK or carries a code, a message and optionally the subject it is about
// (a config key, a file:line, a message field) so callers can add context without
// re-parsing text. Broken invariants are not Statuses: they abort via FLATLAND_CHECK.
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>

#include "core/check.h"

namespace flatland {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // bad input from a file, a flag or a client
  kNotFound,         // a file, key or entity that does not exist
  kOutOfRange,       // a value outside the allowed range (e.g. goal outside the map)
  kFailedPrecondition,
  kUnavailable,       // try again later (queue full, peer gone)
  kDataLoss,          // corrupt or truncated stored data
  kPermissionDenied,  // missing or wrong token, lease held by another client
  kResourceExhausted,
  kInternal,
};

std::string_view statusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  Status(StatusCode code, std::string message, std::string subject = {})
      : code_(code), message_(std::move(message)), subject_(std::move(subject)) {
    FLATLAND_CHECK(code != StatusCode::kOk, "a non-OK Status needs a non-OK code");
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // What the error is about, e.g. the config key "mapping.cell_size_m"; empty if unknown.
  const std::string& subject() const { return subject_; }

  // Returns a copy whose message is prefixed by `context` ("file.yaml:12: ...").
  Status withContext(std::string_view context) const;
  // Returns a copy with `subject` set (keeps the message).
  Status withSubject(std::string subject) const;

  // "INVALID_ARGUMENT: message" or "OK".
  std::string toString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::string subject_;
};

inline Status okStatus() { return Status(); }
inline Status invalidArgument(std::string msg, std::string subject = {}) {
  return Status(StatusCode::kInvalidArgument, std::move(msg), std::move(subject));
}
inline Status notFound(std::string msg) { return Status(StatusCode::kNotFound, std::move(msg)); }
inline Status outOfRange(std::string msg) {
  return Status(StatusCode::kOutOfRange, std::move(msg));
}
inline Status failedPrecondition(std::string msg) {
  return Status(StatusCode::kFailedPrecondition, std::move(msg));
}
inline Status unavailable(std::string msg) {
  return Status(StatusCode::kUnavailable, std::move(msg));
}
inline Status dataLoss(std::string msg) { return Status(StatusCode::kDataLoss, std::move(msg)); }
inline Status permissionDenied(std::string msg) {
  return Status(StatusCode::kPermissionDenied, std::move(msg));
}
inline Status resourceExhausted(std::string msg) {
  return Status(StatusCode::kResourceExhausted, std::move(msg));
}
inline Status internalError(std::string msg) {
  return Status(StatusCode::kInternal, std::move(msg));
}

std::ostream& operator<<(std::ostream& os, const Status& status);

// Either a value of T or a non-OK Status.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    FLATLAND_CHECK(!status_.ok(), "StatusOr built from an OK Status");
  }

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }

  const T& value() const& {
    FLATLAND_CHECK(ok(), "value() on an error StatusOr: " + status().toString());
    return *value_;
  }
  T& value() & {
    FLATLAND_CHECK(ok(), "value() on an error StatusOr: " + status().toString());
    return *value_;
  }
  T&& value() && {
    FLATLAND_CHECK(ok(), "value() on an error StatusOr: " + status().toString());
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  Status status_;  // OK exactly when value_ holds a value
  std::optional<T> value_;
};

}  // namespace flatland

#define FLATLAND_STATUS_CONCAT_INNER(a, b) a##b
#define FLATLAND_STATUS_CONCAT(a, b) FLATLAND_STATUS_CONCAT_INNER(a, b)

// Returns from the enclosing function if `expr` (a Status) is not OK.
#define RETURN_IF_ERROR(expr)                            \
  do {                                                   \
    ::flatland::Status flatland_status_ = (expr);        \
    if (!flatland_status_.ok()) return flatland_status_; \
  } while (false)

// `ASSIGN_OR_RETURN(auto x, makeX());` declares x from a StatusOr or returns its error.
#define ASSIGN_OR_RETURN(lhs, expr) \
  ASSIGN_OR_RETURN_IMPL(FLATLAND_STATUS_CONCAT(flatland_statusor_, __LINE__), lhs, expr)
#define ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                          \
  if (!tmp.ok()) return tmp.status();         \
  lhs = std::move(tmp).value()
