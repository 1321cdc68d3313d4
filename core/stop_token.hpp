// StopToken: a request from another thread that a long core operation (a simulation, an FRF
// sweep, a batch of calibration evaluations) stop early. core/ knows no database: the caller
// (ext/, which watches sqlite3_interrupt on its connection's thread) sets the token, and the
// time loop polls it beside its wall-clock check, returning Status "interrupted". Thread-safe:
// any thread may request_stop() while others poll.
#pragma once

#include <atomic>

#include "core/status.hpp"

namespace railcm {

class StopToken {
 public:
  void request_stop() { stop_.store(true, std::memory_order_relaxed); }
  bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> stop_{false};
};

// The one message of a stopped operation (ext/ and the tests look for it).
inline constexpr const char* kInterruptedMessage = "interrupted";

// Ok, or the "interrupted" error when a token is given and set.
inline Status check_stop(const StopToken* stop) {
  if (stop && stop->stop_requested()) return Status::Interrupted(kInterruptedMessage);
  return Status::Ok();
}

}  // namespace railcm
