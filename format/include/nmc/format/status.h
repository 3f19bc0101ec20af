// nmc::Status — one must-use status type for every layer below tools/.
// Codes are stable: they are part of the library's API and never renumbered.
#pragma once

#include <cstdint>
#include <new>
#include <string>
#include <type_traits>
#include <utility>

namespace nmc {

enum class StatusCode : int {
  kOk = 0,
  kNeedMoreInput = 1,      // the only non-fatal code: feed more bytes
  kTruncated = 2,          // input ended before the stream did
  kCorrupt = 3,            // invalid data
  kUnsupportedVersion = 4, // format version not supported
  kUnsupportedFeature = 5, // feature not supported
  kLimitExceeded = 6,      // a configured limit was hit
  kInvalidArgument = 7,    // bad caller input
  kIoError = 8,            // file system error
};

const char* status_code_name(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status ok() { return Status(); }

  bool is_ok() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "corrupt: base mesh chunk: face 3 repeats vertex 7"
  std::string to_string() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// printf-style constructor of a failed Status. In debug builds the file and
// line are appended, so a failure can be traced to the check that made it.
Status make_failure(StatusCode code, const char* file, int line, const char* fmt, ...)
    __attribute__((format(printf, 4, 5)));

#define NMC_FAILURE(code, ...) ::nmc::make_failure(::nmc::StatusCode::code, __FILE__, __LINE__, __VA_ARGS__)

#define NMC_RETURN_IF_ERROR(expr)          \
  do {                                     \
    ::nmc::Status nmc_status_ = (expr);    \
    if (!nmc_status_.is_ok()) return nmc_status_; \
  } while (0)

// StatusOr<T>: a value or a failed Status. T need not be default-constructible.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    if (status_.is_ok()) status_ = Status(StatusCode::kInvalidArgument, "StatusOr built from an ok Status");
  }
  StatusOr(T value) : has_value_(true) { new (&storage_) T(std::move(value)); }  // NOLINT
  StatusOr(const StatusOr& o) : status_(o.status_), has_value_(o.has_value_) {
    if (has_value_) new (&storage_) T(*o);
  }
  StatusOr(StatusOr&& o) noexcept : status_(std::move(o.status_)), has_value_(o.has_value_) {
    if (has_value_) new (&storage_) T(std::move(*o));
  }
  StatusOr& operator=(StatusOr o) {
    reset();
    status_ = std::move(o.status_);
    has_value_ = o.has_value_;
    if (has_value_) new (&storage_) T(std::move(*o));
    return *this;
  }
  ~StatusOr() { reset(); }

  bool is_ok() const { return has_value_; }
  const Status& status() const { return status_; }
  T& value() & { return *reinterpret_cast<T*>(&storage_); }
  const T& value() const& { return *reinterpret_cast<const T*>(&storage_); }
  T&& value() && { return std::move(*reinterpret_cast<T*>(&storage_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  void reset() {
    if (has_value_) value().~T();
    has_value_ = false;
  }
  Status status_;
  bool has_value_ = false;
  typename std::aligned_storage<sizeof(T), alignof(T)>::type storage_;
};

#define NMC_CONCAT_INNER_(a, b) a##b
#define NMC_CONCAT_(a, b) NMC_CONCAT_INNER_(a, b)
#define NMC_ASSIGN_OR_RETURN(lhs, expr) NMC_ASSIGN_OR_RETURN_IMPL_(NMC_CONCAT_(nmc_so_, __LINE__), lhs, expr)
#define NMC_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                               \
  if (!tmp.is_ok()) return tmp.status();           \
  lhs = std::move(tmp).value()

}  // namespace nmc
