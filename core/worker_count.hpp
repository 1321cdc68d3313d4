// How many worker threads a parallel job uses: one rule for the refresh, the reference sets and
// the calibration.
#pragma once

#include <algorithm>
#include <cstddef>
#include <thread>

namespace railcm {

// The most threads any job starts (the ceiling of the procedures' `threads` option).
inline constexpr long long kMaxWorkerThreads = 64;

// `requested` threads (0 or less: one per core the system reports), at most kMaxWorkerThreads and
// at most `items` (no idle worker), at least one.
inline unsigned worker_count(long long requested, size_t items) {
  const long long cores = std::max(1u, std::thread::hardware_concurrency());
  const long long t = std::min({requested > 0 ? requested : cores, kMaxWorkerThreads,
                                static_cast<long long>(std::max<size_t>(items, 1))});
  return static_cast<unsigned>(std::max<long long>(t, 1));
}

}  // namespace railcm
