// mbs_process_requests([max_requests]): works through mbs_requests in request_id order. A
// request is claimed (status 'running', worker_pid) in its own transaction, run by
// run_reference / run_calibration with its progress written to the row as it goes, then marked
// 'done' with the result or 'failed' with the reason; a failure does not stop the others. A
// request left 'running' by a process that no longer exists (a killed worker) is resumed: the
// procedures skip what was committed. An interrupt puts the current request back to 'pending'.
// SQLITE_DIRECTONLY.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <mutex>
#include <set>
#include <string>

#include "ext/functions.hpp"
#include "ext/mbs_jobs.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

// Requests this process is working on now (several connections may call the function).
std::mutex active_mutex;
std::set<long long> active_requests;

bool process_alive(long long pid) {
  if (pid <= 0) return false;
  if (pid == static_cast<long long>(getpid())) return true;
  return kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

struct Claimed {
  long long id = 0;
  std::string kind, crossing_id, options;
};

// The next request to work on: the oldest pending one, or one whose worker is gone.
Claimed claim_next(const Call& call, sqlite3* db) {
  Claimed c;
  Transaction txn(call, db);
  {
    Statement q(call, db,
                "SELECT request_id, kind, crossing_id, coalesce(options, '{}'), status, worker_pid FROM mbs_requests "
                "WHERE status IN ('pending', 'running') ORDER BY request_id");
    while (q.step()) {
      sqlite3_stmt* s = q.get();
      const long long id = sqlite3_column_int64(s, 0);
      const std::string status = reinterpret_cast<const char*>(sqlite3_column_text(s, 4));
      if (status == "running") {
        const long long pid = sqlite3_column_int64(s, 5);
        if (pid == static_cast<long long>(getpid())) {
          std::lock_guard<std::mutex> lock(active_mutex);
          if (active_requests.count(id)) continue;  // another connection of ours works on it
        } else if (process_alive(pid)) {
          continue;
        }
      }
      c.id = id;
      c.kind = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
      c.crossing_id = reinterpret_cast<const char*>(sqlite3_column_text(s, 2));
      c.options = reinterpret_cast<const char*>(sqlite3_column_text(s, 3));
      break;
    }
  }
  if (c.id > 0) {
    Statement u(call, db,
                "UPDATE mbs_requests SET status = 'running', worker_pid = ?2, attempts = attempts + 1, error = NULL, "
                "started_at = coalesce(started_at, ?3), updated_at = ?3 WHERE request_id = ?1");
    sqlite3_bind_int64(u.get(), 1, c.id);
    sqlite3_bind_int64(u.get(), 2, static_cast<long long>(getpid()));
    sqlite3_bind_double(u.get(), 3, unix_now());
    u.step();
    std::lock_guard<std::mutex> lock(active_mutex);
    active_requests.insert(c.id);
  }
  txn.commit();
  return c;
}

void finish(const Call& call, sqlite3* db, long long id, const char* status, const std::string& result,
            const std::string& error) {
  Transaction txn(call, db);
  Statement u(call, db,
              "UPDATE mbs_requests SET status = ?2, result = ?3, error = ?4, finished_at = ?5, updated_at = ?5, "
              "worker_pid = CASE WHEN ?2 = 'pending' THEN NULL ELSE worker_pid END WHERE request_id = ?1");
  sqlite3_bind_int64(u.get(), 1, id);
  sqlite3_bind_text(u.get(), 2, status, -1, SQLITE_STATIC);
  if (!result.empty()) sqlite3_bind_text(u.get(), 3, result.c_str(), -1, SQLITE_TRANSIENT);
  if (!error.empty()) sqlite3_bind_text(u.get(), 4, error.c_str(), -1, SQLITE_TRANSIENT);
  if (std::string(status) != "pending") sqlite3_bind_double(u.get(), 5, unix_now());
  u.step();
  txn.commit();
}

struct ActiveGuard {
  long long id;
  ~ActiveGuard() {
    std::lock_guard<std::mutex> lock(active_mutex);
    active_requests.erase(id);
  }
};

void mbs_process_requests(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  require_autocommit(call, db);
  const long long max_requests = call.has(0) ? call.integer(0, "max_requests") : 0;
  if (max_requests < 0) call.fail_arg(0, "max_requests", "must be >= 0 (0: all), found " + std::to_string(max_requests));
  long long processed = 0, succeeded = 0, failed = 0;
  while (max_requests == 0 || processed < max_requests) {
    if (interrupted(db)) call.fail("interrupted before the next request");
    const Claimed c = claim_next(call, db);
    if (c.id == 0) break;
    ActiveGuard guard{c.id};
    ++processed;
    try {
      std::string result;
      if (c.kind == "reference") {
        result = run_reference(call, db, c.crossing_id, c.options, c.id);
      } else if (c.kind == "calibrate") {
        result = run_calibration(call, db, c.crossing_id, c.options, c.id);
      } else {
        throw SqlError("unknown request kind '" + c.kind + "'");
      }
      finish(call, db, c.id, "done", result, "");
      ++succeeded;
    } catch (const SqlError& e) {
      if (interrupted(db)) {
        // The connection refuses every statement until this call returns, so the row stays
        // 'running' with our pid: the next call (or, once this process is gone, any worker)
        // resumes it, skipping what was committed.
        call.fail("interrupted in request " + std::to_string(c.id) + " (" + e.what() +
                  "); it resumes with the next call");
      }
      finish(call, db, c.id, "failed", "", e.what());
      ++failed;
    }
  }
  call.result_text("{\"processed\":" + std::to_string(processed) + ",\"done\":" + std::to_string(succeeded) +
                   ",\"failed\":" + std::to_string(failed) + "}");
}

}  // namespace

const std::vector<ScalarFunction>& request_functions() {
  static const std::vector<ScalarFunction> table = {
      {"mbs_process_requests", guarded<mbs_process_requests>, 0, 1, kCostly},
  };
  return table;
}

}  // namespace railcm::ext
