// Shared machinery of the long-running mbs_* procedures (ext/mbs_jobs.hpp).
#include "ext/mbs_jobs.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "core/calib/numerics_threads.hpp"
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

bool interrupted(sqlite3* db) { return sqlite3_exec(db, "SELECT 1", nullptr, nullptr, nullptr) == SQLITE_INTERRUPT; }

double unix_now() {
  return static_cast<double>(std::chrono::duration_cast<std::chrono::microseconds>(
                                 std::chrono::system_clock::now().time_since_epoch()).count()) / 1e6;
}

unsigned worker_threads(long long requested, size_t n) {
  long long t = requested > 0 ? requested : static_cast<long long>(std::max(1u, std::thread::hardware_concurrency()));
  t = std::min<long long>({t, 64, static_cast<long long>(std::max<size_t>(n, 1))});
  return static_cast<unsigned>(std::max<long long>(t, 1));
}

void require_autocommit(const Call& call, sqlite3* db) {
  if (!sqlite3_get_autocommit(db)) call.fail("refuses to run inside an open transaction: COMMIT or ROLLBACK first");
  for (sqlite3_stmt* s = sqlite3_next_stmt(db, nullptr); s; s = sqlite3_next_stmt(db, s)) {
    if (sqlite3_stmt_busy(s) && !sqlite3_stmt_readonly(s)) {
      call.fail(std::string("refuses to run inside a statement that writes: call it as SELECT ") + call.function() +
                "(...)");
    }
  }
}

bool parallel_for_each(size_t n, unsigned threads, const std::function<void(size_t)>& work,
                       const std::function<void(size_t)>& finished, const std::function<bool()>& stop) {
  std::atomic<size_t> next{0};
  std::atomic<bool> stopping{false};
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<size_t> completed;
  size_t running = 0;  // items started and not yet reported (under mutex)
  std::exception_ptr failure;  // the first exception out of work(), rethrown on this thread

  auto worker = [&] {
    calib::use_one_numerics_thread();  // no OpenMP team inside each parallel simulation
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (stopping.load()) return;
        ++running;
      }
      const size_t i = next.fetch_add(1);
      if (i >= n) {
        std::lock_guard<std::mutex> lock(mutex);
        --running;
        ready.notify_all();
        return;
      }
      // An exception must not leave a worker (std::terminate): it stops the others, and the
      // item is not reported as finished.
      std::exception_ptr thrown;
      try {
        work(i);
      } catch (...) {
        thrown = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (thrown) {
        if (!failure) failure = thrown;
        stopping = true;
        --running;
      } else {
        completed.push_back(i);
      }
      ready.notify_all();
    }
  };
  std::vector<std::thread> pool;
  threads = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(std::max<size_t>(n, 1))));
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  auto shutdown = [&] {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stopping = true;
    }
    for (auto& t : pool) t.join();
  };

  size_t reported = 0;
  bool stopped = false;
  try {
    for (;;) {
      size_t item = 0;
      bool have = false;
      bool idle = false;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait_for(lock, std::chrono::milliseconds(50), [&] { return !completed.empty(); });
        if (!completed.empty()) {
          item = completed.front();
          completed.pop_front();
          --running;
          have = true;
        }
        idle = completed.empty() && running == 0 && (next.load() >= n || stopping.load());
      }
      if (have) {
        finished(item);
        ++reported;
        continue;
      }
      if (idle) break;
      if (!stopped && stop()) {
        stopped = true;
        std::lock_guard<std::mutex> lock(mutex);
        stopping = true;
      }
    }
  } catch (...) {
    shutdown();
    throw;
  }
  shutdown();
  if (failure) std::rethrow_exception(failure);
  return !stopped && reported == n;
}

}  // namespace railcm::ext
