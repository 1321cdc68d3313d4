#include "core/calib/parallel_for_each.hpp"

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

namespace railcm::calib {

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
    use_one_numerics_thread();  // no OpenMP team inside each parallel simulation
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
        // Woken by a finished item and by the last worker leaving (else the end of the items
        // would wait out the 50 ms, once per call: a calibration makes hundreds of calls).
        ready.wait_for(lock, std::chrono::milliseconds(50),
                       [&] { return !completed.empty() || (running == 0 && (next.load() >= n || stopping.load())); });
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
      } else if (idle) {
        break;
      }
      // Polled after every finished item too: items that finish faster than they are reported
      // would otherwise keep the queue from ever being empty, and stop() from being asked.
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

}  // namespace railcm::calib
