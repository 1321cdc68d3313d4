// parallel_for_each: every item once, finished() on the calling thread only, stop() honoured,
// and an exception thrown by work() on a worker comes back on the calling thread (before, it
// left the worker and std::terminate ended the process: the sqlite3 shell running mbs_reference).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/calib/parallel_for_each.hpp"

namespace railcm::calib {
namespace {

TEST(ParallelForEach, EveryItemOnceAndFinishedOnTheCallingThread) {
  const size_t n = 200;
  std::vector<std::atomic<int>> runs(n);
  std::set<size_t> finished;
  const std::thread::id caller = std::this_thread::get_id();
  bool elsewhere = false;
  const bool complete = parallel_for_each(
      n, 3, [&](size_t i) { ++runs[i]; },
      [&](size_t i) {
        elsewhere = elsewhere || std::this_thread::get_id() != caller;
        EXPECT_TRUE(finished.insert(i).second) << "item " << i << " finished twice";
      },
      [] { return false; });
  EXPECT_TRUE(complete);
  EXPECT_FALSE(elsewhere);
  EXPECT_EQ(finished.size(), n);
  for (size_t i = 0; i < n; ++i) EXPECT_EQ(runs[i].load(), 1) << "item " << i;
}

TEST(ParallelForEach, StopStartsNoNewItem) {
  std::atomic<size_t> started{0};
  size_t reported = 0;
  const bool complete = parallel_for_each(
      10000, 2,
      [&](size_t) {
        ++started;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      },
      [&](size_t) { ++reported; }, [&] { return reported >= 5; });
  EXPECT_FALSE(complete);
  EXPECT_LT(started.load(), 10000u);
  EXPECT_EQ(reported, started.load());  // what started is still reported
}

TEST(ParallelForEach, AnExceptionInWorkComesBackOnTheCallingThread) {
  std::mutex mutex;
  std::set<size_t> finished;
  bool caught = false;
  try {
    parallel_for_each(
        100, 2,
        [](size_t i) {
          if (i == 17) throw std::runtime_error("item 17 failed");
        },
        [&](size_t i) {
          std::lock_guard<std::mutex> lock(mutex);
          finished.insert(i);
        },
        [] { return false; });
  } catch (const std::runtime_error& e) {
    caught = true;
    EXPECT_STREQ(e.what(), "item 17 failed");
  }
  EXPECT_TRUE(caught);
  EXPECT_EQ(finished.count(17), 0u) << "the failed item was reported as finished";
  EXPECT_LT(finished.size(), 100u);
}

}  // namespace
}  // namespace railcm::calib
