// Expected failures (a malformed file, a bad option) travel as values; broken contracts
// inside the program are bugs and abort (PX_ASSERT). Model: draco core/status_or.h.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <utility>

namespace px {

// An error message, one line, naming what was wrong and where ("file.ply: byte 812: ...").
class Status {
 public:
  Status() = default;
  static Status error(std::string message) { return Status(std::move(message)); }
  bool ok() const { return !message_.has_value(); }
  const std::string& message() const { return *message_; }

 private:
  explicit Status(std::string message) : message_(std::move(message)) {}
  std::optional<std::string> message_;
};

inline Status ok_status() { return {}; }

// A value or the Status that explains why there is none.
template <typename T>
class StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}            // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {}    // NOLINT
  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }

 private:
  Status status_;
  std::optional<T> value_;
};

[[noreturn]] inline void panic(const char* file, int line, const char* what) {
  std::fprintf(stderr, "parallax: internal error at %s:%d: %s\n", file, line, what);
  std::abort();
}

}  // namespace px

#define PX_ASSERT(cond) \
  do { if (!(cond)) ::px::panic(__FILE__, __LINE__, #cond); } while (0)

#define PX_RETURN_IF_ERROR(expr) \
  do { ::px::Status px_status_ = (expr); if (!px_status_.ok()) return px_status_; } while (0)

#define PX_CONCAT_INNER_(a, b) a##b
#define PX_CONCAT_(a, b) PX_CONCAT_INNER_(a, b)
// PX_ASSIGN_OR_RETURN(auto x, f()): x = f().value(), or return f()'s Status.
#define PX_ASSIGN_OR_RETURN(lhs, expr) \
  PX_ASSIGN_OR_RETURN_IMPL_(PX_CONCAT_(px_or_, __LINE__), lhs, expr)
#define PX_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()
