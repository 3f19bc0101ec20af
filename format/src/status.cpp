#include "nmc/format/status.h"

#include <cstdarg>
#include <cstdio>

namespace nmc {

const char* status_code_name(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kNeedMoreInput: return "need more input";
    case StatusCode::kTruncated: return "truncated";
    case StatusCode::kCorrupt: return "corrupt";
    case StatusCode::kUnsupportedVersion: return "unsupported version";
    case StatusCode::kUnsupportedFeature: return "unsupported feature";
    case StatusCode::kLimitExceeded: return "limit exceeded";
    case StatusCode::kInvalidArgument: return "invalid argument";
    case StatusCode::kIoError: return "i/o error";
  }
  return "unknown";
}

std::string Status::to_string() const {
  if (message_.empty()) return status_code_name(code_);
  return std::string(status_code_name(code_)) + ": " + message_;
}

Status make_failure(StatusCode code, const char* file, int line, const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  std::string message(buf);
#ifndef NDEBUG
  message += " [" + std::string(file) + ":" + std::to_string(line) + "]";
#else
  (void)file;
  (void)line;
#endif
  return Status(code, std::move(message));
}

}  // namespace nmc
