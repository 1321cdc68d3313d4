// mbs_process_requests([max_requests]): works through mbs_requests in request_id order. A
// request is claimed (status 'running', worker_pid, worker_started, worker_boot) in its own
// write transaction (BEGIN IMMEDIATE: two workers never claim the same row), run by
// run_reference / run_calibration with its progress written to the row as it goes, then marked
// 'done' with the result or 'failed' with the reason; a failure does not stop the others. A
// request left 'running' by a process that no longer exists (a killed worker) is resumed: the
// procedures skip what was committed. The claiming process is named by its pid, its start time
// (field 22 of /proc/PID/stat) and the boot id, so that a pid given to an unrelated process does
// not keep a dead worker's claim alive (docs/database.md, "Simulation requests"). A request is
// not claimed while another worker runs one for the same crossing: requests on one crossing run
// in request_id order and never compute the same run twice. An interrupt leaves the current
// request resumable. SQLITE_DIRECTONLY.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <new>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "ext/functions.hpp"
#include "ext/mbs_jobs.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

// Requests this process is working on now (several connections may call the function).
std::mutex active_mutex;
std::set<long long> active_requests;

// A process as /proc/PID/stat shows it.
struct ProcStat {
  bool exists = false;
  char state = '?';
  long long started = -1;  // field 22, clock ticks after boot
};

ProcStat proc_stat(long long pid) {
  ProcStat st;
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!in || !std::getline(in, line)) return st;
  // "pid (comm) state ppid ...": comm may hold spaces and parentheses; it ends at the last ')'.
  const size_t close = line.rfind(')');
  if (close == std::string::npos) return st;
  std::istringstream fields(line.substr(close + 1));
  std::string field;
  for (int k = 3; k <= 22 && fields >> field; ++k) {
    if (k == 3) st.state = field.empty() ? '?' : field[0];
    if (k == 22) {
      try {
        st.started = std::stoll(field);
      } catch (const std::exception&) {
        st.started = -1;
      }
    }
  }
  st.exists = true;
  return st;
}

// Unix time of the process start: btime of /proc/stat plus starttime ticks; NaN if unknown.
double process_start_unix(const ProcStat& st) {
  static const double boot = [] {
    std::ifstream in("/proc/stat");
    std::string key;
    double value = NAN;
    while (in >> key) {
      if (key == "btime") {
        in >> value;
        break;
      }
      in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    }
    return value;
  }();
  const long ticks = sysconf(_SC_CLK_TCK);
  if (st.started < 0 || ticks <= 0 || !std::isfinite(boot)) return NAN;
  return boot + static_cast<double>(st.started) / static_cast<double>(ticks);
}

// Read afresh at each use, not cached: a process forked after loading the extension is
// another process with its own pid and start time.
bool have_procfs() { return proc_stat(static_cast<long long>(getpid())).exists; }

long long own_start_time() { return proc_stat(static_cast<long long>(getpid())).started; }

const std::string& boot_id() {
  static const std::string id = [] {
    std::ifstream in("/proc/sys/kernel/random/boot_id");
    std::string text;
    std::getline(in, text);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    return text;
  }();
  return id;
}

// The claim of a 'running' request, as stored.
struct Claim {
  long long pid = 0;
  long long started = -1;  // -1: not stored (a claim from before migration 10)
  std::string boot;
  double updated_at = NAN;  // Unix s of the claim's last write (the claimer was alive then)
};

bool same_boot(const Claim& c) { return c.boot.empty() || boot_id().empty() || c.boot == boot_id(); }

// True when the claim is this process's (judged by pid alone without a stored start time).
bool claim_is_ours(const Claim& c) {
  if (c.pid != static_cast<long long>(getpid()) || !same_boot(c)) return false;
  return c.started < 0 || own_start_time() < 0 || c.started == own_start_time();
}

// True while the claiming process lives: same boot, a process with that pid that is not a
// zombie and that started when the claim says. Without procfs, kill(pid, 0) by pid alone.
bool claim_alive(const Claim& c) {
  if (c.pid <= 0 || !same_boot(c)) return false;
  if (!have_procfs()) return kill(static_cast<pid_t>(c.pid), 0) == 0 || errno == EPERM;
  const ProcStat st = proc_stat(c.pid);
  if (!st.exists || st.state == 'Z' || st.state == 'X') return false;
  if (c.started >= 0 && st.started >= 0) return st.started == c.started;
  // A claim without a start time (before migration 10): a process that started after the
  // claim's last write cannot have made it (2 s for btime's whole seconds and the tick).
  const double start = process_start_unix(st);
  return !(std::isfinite(start) && std::isfinite(c.updated_at) && start > c.updated_at + 2);
}

std::string column_text(sqlite3_stmt* s, int i) {
  const unsigned char* t = sqlite3_column_text(s, i);
  return t ? reinterpret_cast<const char*>(t) : "";
}

struct Claimed {
  long long id = 0;
  std::string kind, crossing_id, options;
};

// The next request to work on: the oldest pending one, or one whose worker is gone, unless a
// live worker runs a request for the same crossing (the next request of that crossing waits
// for it). Claimed in one write transaction: BEGIN IMMEDIATE serialises the claims of workers.
Claimed claim_next(const Call& call, sqlite3* db) {
  Claimed c;
  Transaction txn(call, db);
  {
    Statement q(call, db,
                "SELECT request_id, kind, crossing_id, coalesce(options, '{}'), status, worker_pid, worker_started, "
                "worker_boot, updated_at FROM mbs_requests WHERE status IN ('pending', 'running') ORDER BY request_id");
    std::set<std::string> busy;  // crossings a live worker (or another connection of ours) works on
    std::vector<Claimed> candidates;
    while (q.step()) {
      sqlite3_stmt* s = q.get();
      Claimed r;
      r.id = sqlite3_column_int64(s, 0);
      r.kind = column_text(s, 1);
      r.crossing_id = column_text(s, 2);
      r.options = column_text(s, 3);
      if (column_text(s, 4) == "running") {
        Claim claim;
        claim.pid = sqlite3_column_int64(s, 5);
        if (sqlite3_column_type(s, 6) != SQLITE_NULL) claim.started = sqlite3_column_int64(s, 6);
        claim.boot = column_text(s, 7);
        if (sqlite3_column_type(s, 8) != SQLITE_NULL) claim.updated_at = sqlite3_column_double(s, 8);
        bool taken = false;
        if (claim_is_ours(claim)) {
          std::lock_guard<std::mutex> lock(active_mutex);
          taken = active_requests.count(r.id) > 0;  // another connection of ours works on it
        } else {
          taken = claim_alive(claim);
        }
        if (taken) {
          busy.insert(r.crossing_id);
          continue;
        }
      }
      candidates.push_back(std::move(r));
    }
    for (Claimed& r : candidates) {
      if (busy.count(r.crossing_id)) continue;
      c = std::move(r);
      break;
    }
  }
  if (c.id > 0) {
    Statement u(call, db,
                "UPDATE mbs_requests SET status = 'running', worker_pid = ?2, worker_started = ?4, worker_boot = ?5, "
                "attempts = attempts + 1, error = NULL, started_at = coalesce(started_at, ?3), updated_at = ?3 "
                "WHERE request_id = ?1");
    sqlite3_bind_int64(u.get(), 1, c.id);
    sqlite3_bind_int64(u.get(), 2, static_cast<long long>(getpid()));
    sqlite3_bind_double(u.get(), 3, unix_now());
    if (own_start_time() >= 0) sqlite3_bind_int64(u.get(), 4, own_start_time());
    if (!boot_id().empty()) sqlite3_bind_text(u.get(), 5, boot_id().c_str(), -1, SQLITE_TRANSIENT);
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
              "worker_pid = CASE WHEN ?2 = 'pending' THEN NULL ELSE worker_pid END, "
              "worker_started = CASE WHEN ?2 = 'pending' THEN NULL ELSE worker_started END WHERE request_id = ?1");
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
    if (interrupted(db)) call.fail("interrupted before the next request", SQLITE_INTERRUPT);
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
                  "); it resumes with the next call", SQLITE_INTERRUPT);
      }
      finish(call, db, c.id, "failed", "", e.what());
      ++failed;
    } catch (const std::exception& e) {
      // Not an SQL error (std::bad_alloc from a huge request, say): this request fails, the
      // others go on.
      const bool out_of_memory = dynamic_cast<const std::bad_alloc*>(&e) != nullptr;
      finish(call, db, c.id, "failed", "",
             "mbs_process_requests: internal error: " + std::string(out_of_memory ? "out of memory" : e.what()));
      ++failed;
    }
  }
  call.result_text("{\"processed\":" + std::to_string(processed) + ",\"done\":" + std::to_string(succeeded) +
                   ",\"failed\":" + std::to_string(failed) + "}");
}

}  // namespace

const std::vector<ScalarFunction>& request_functions() {
  static const std::vector<ScalarFunction> table = {
      {"mbs_process_requests", guarded<mbs_process_requests>, 0, 1, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
