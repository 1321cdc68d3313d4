// One refresh at a time per database file: cm_refresh holds an exclusive flock(2) on
// "<database>-refresh" for its whole call. A second refresh, from any connection or process,
// waits until the first returns (then finds only what was added since), instead of computing
// the same passages beside it. The kernel releases the lock when its holder exits, however it
// exits (SIGKILL included), so no stale lock is left behind. A database without a file (":memory:")
// needs none: only its one connection can reach it.
#pragma once

#include <functional>

#include "ext/sql_function.hpp"

namespace railcm::ext {

class RefreshLock {
 public:
  // Waits for the lock, calling on_wait() once when it has to wait, and polling `interrupted`
  // every 50 ms: an interrupt while waiting fails the call with SQLITE_INTERRUPT.
  RefreshLock(const Call& call, sqlite3* db, const std::function<void()>& on_wait);
  ~RefreshLock();
  RefreshLock(const RefreshLock&) = delete;
  RefreshLock& operator=(const RefreshLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace railcm::ext
