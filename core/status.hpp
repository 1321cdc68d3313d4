// Status: the outcome of a core operation, with a message for people.
// core/ never throws for bad input; it returns a Status whose message names
// what was wrong and the value found. ext/ prefixes the SQL function name.
#pragma once

#include <string>
#include <utility>

namespace railcm {

class Status {
 public:
  // What kind of failure, for a caller that reports it in its own terms (ext/ maps them to
  // SQLITE_ERROR, SQLITE_TOOBIG, SQLITE_NOMEM and SQLITE_INTERRUPT).
  enum class Kind { kOk, kInvalid, kTooLarge, kOutOfMemory, kInterrupted };

  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(Kind::kInvalid, std::move(message)); }
  // An input larger than a documented limit (core/recording_limits.hpp).
  static Status TooLarge(std::string message) { return Status(Kind::kTooLarge, std::move(message)); }
  static Status OutOfMemory(std::string message) { return Status(Kind::kOutOfMemory, std::move(message)); }
  static Status Interrupted(std::string message) { return Status(Kind::kInterrupted, std::move(message)); }

  bool ok() const { return kind_ == Kind::kOk; }
  explicit operator bool() const { return ok(); }
  Kind kind() const { return kind_; }
  const std::string& message() const { return message_; }

 private:
  Status() = default;
  Status(Kind kind, std::string message) : kind_(kind), message_(std::move(message)) {}
  Kind kind_ = Kind::kOk;
  std::string message_;
};

// Propagates a failed Status to the caller.
#define RAILCM_RETURN_IF_ERROR(expr)            \
  do {                                          \
    ::railcm::Status railcm_status_ = (expr);   \
    if (!railcm_status_.ok()) return railcm_status_; \
  } while (0)

}  // namespace railcm
