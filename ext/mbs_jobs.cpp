// Shared machinery of the long-running mbs_* procedures (ext/mbs_jobs.hpp).
#include "ext/mbs_jobs.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

#include "core/version.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {

std::string reference_code_version() {
  return std::string(kVersion) + "+ref" + std::to_string(kReferenceMethodVersion);
}

void report_progress(const Call& call, sqlite3* db, long long request_id, long long done, long long total) {
  if (request_id <= 0) return;
  Statement update(call, db, "UPDATE mbs_requests SET done = ?2, total = ?3, updated_at = ?4 WHERE request_id = ?1");
  sqlite3_bind_int64(update.get(), 1, request_id);
  sqlite3_bind_int64(update.get(), 2, done);
  sqlite3_bind_int64(update.get(), 3, total);
  sqlite3_bind_double(update.get(), 4, unix_now());
  update.step();
}


std::function<bool()> interrupt_poll(sqlite3* db, StopToken& token) {
  return [db, &token] {
    if (!interrupted(db)) return false;
    token.request_stop();
    return true;
  };
}

Status run_interruptible(sqlite3* db, const std::function<Status(const StopToken*)>& f) {
  StopToken token;
  Status status = Status::Ok();
  const bool complete = calib::parallel_for_each(
      1, 1, [&](size_t) { status = calib::status_catching([&] { return f(&token); }); }, [](size_t) {},
      interrupt_poll(db, token));
  if (!complete || token.stop_requested()) return Status::Interrupted(kInterruptedMessage);
  return status;
}

double unix_now() {
  return static_cast<double>(std::chrono::duration_cast<std::chrono::microseconds>(
                                 std::chrono::system_clock::now().time_since_epoch()).count()) / 1e6;
}

}  // namespace railcm::ext
