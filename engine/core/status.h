// Status and StatusOr: the error model of every engine call that can fail on input.
// Codes mirror the canonical gRPC/absl codes (same names and numbers) so the server maps them
// one-to-one (server/convert/status.h). Library code never aborts on bad input.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace symscan {

enum class StatusCode {
  kOk = 0,
  kCancelled = 1,
  kInvalidArgument = 3,
  kNotFound = 5,
  kResourceExhausted = 8,
  kFailedPrecondition = 9,
  kAborted = 10,  // a concurrency conflict; retrying may succeed
  kUnimplemented = 12,
  kInternal = 13,
  kUnavailable = 14,  // the service is shutting down or unreachable; retry later or elsewhere
  kDataLoss = 15,
};

// Name of a code, e.g. "INVALID_ARGUMENT".
const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }
  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "INVALID_ARGUMENT: message".
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgumentError(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
inline Status FailedPreconditionError(std::string m) { return {StatusCode::kFailedPrecondition, std::move(m)}; }
inline Status AbortedError(std::string m) { return {StatusCode::kAborted, std::move(m)}; }
inline Status CancelledError(std::string m) { return {StatusCode::kCancelled, std::move(m)}; }
inline Status ResourceExhaustedError(std::string m) { return {StatusCode::kResourceExhausted, std::move(m)}; }
inline Status InternalError(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
inline Status NotFoundError(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
inline Status UnimplementedError(std::string m) { return {StatusCode::kUnimplemented, std::move(m)}; }
inline Status DataLossError(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
inline Status UnavailableError(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }

// Either a value or a non-OK status.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(Status status) : data_(std::move(status)) {  // NOLINT: implicit by design
    assert(!std::get<Status>(data_).ok() && "StatusOr constructed from OK status");
    if (std::get<Status>(data_).ok()) data_ = Status(StatusCode::kInternal, "StatusOr from OK status");
  }
  StatusOr(T value) : data_(std::move(value)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(data_); }
  Status status() const { return ok() ? Status::Ok() : std::get<Status>(data_); }
  T& value() & { return std::get<T>(data_); }
  const T& value() const& { return std::get<T>(data_); }
  T&& value() && { return std::get<T>(std::move(data_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<Status, T> data_;
};

// InvalidArgument "<name> must be in [min, max], got <value>" unless min <= value <= max: the
// one form every option bound a user can set is reported in (CLI, service and engine alike).
Status CheckRange(const char* name, long long value, long long min, long long max);

}  // namespace symscan

// Returns early from the enclosing function when `expr` yields a non-OK Status.
#define SYMSCAN_RETURN_IF_ERROR(expr)          \
  do {                                         \
    ::symscan::Status symscan_status_ = (expr); \
    if (!symscan_status_.ok()) return symscan_status_; \
  } while (0)

#define SYMSCAN_CONCAT_INNER_(a, b) a##b
#define SYMSCAN_CONCAT_(a, b) SYMSCAN_CONCAT_INNER_(a, b)
// Declares `lhs` from a StatusOr expression, returning its status on error.
#define SYMSCAN_ASSIGN_OR_RETURN(lhs, expr) \
  SYMSCAN_ASSIGN_OR_RETURN_IMPL_(SYMSCAN_CONCAT_(symscan_or_, __LINE__), lhs, expr)
#define SYMSCAN_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                   \
  if (!tmp.ok()) return tmp.status();                  \
  lhs = std::move(tmp).value()
