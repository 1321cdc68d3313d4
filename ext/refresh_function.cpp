// cm_refresh([batch_size [, progress]]): computes passage_metrics for every passage that has none or whose
// method version is older, in batches of batch_size passages (default 128), each batch one
// transaction (metrics and the daily rollups it touches), so that a kill at any moment loses
// nothing already committed and the next call resumes. The passages are computed on all cores
// by workers that live for the whole call, while the connection's thread reads the passages
// ahead of them and writes each batch as soon as all of its passages are computed (a pipeline:
// reading, computing and writing overlap). On a terminal it shows progress on stderr, and it calls
// the SQL function named by progress with (done, total) before the first batch and after each
// committed one (the Python package's refresh(conn, progress=...)). Returns a
// JSON summary.
// SQLITE_DIRECTONLY; refuses inside an open transaction or a statement that writes.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstdio>
#include <deque>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <thread>
#include <tuple>
#include <vector>

#include "core/monitor/passage_metrics.hpp"
#include "core/recording_limits.hpp"
#include "core/format.hpp"
#include "core/version.hpp"
#include "core/worker_count.hpp"
#include "ext/alert_evaluation.hpp"
#include "ext/connection_catalogue.hpp"
#include "ext/crossing_forecasts.hpp"
#include "ext/functions.hpp"
#include "ext/passage_sql.hpp"
#include "ext/refresh_lock.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr long long kDefaultBatch = 128;
constexpr double kComparableSpeedBand = 0.05;  // ± share of the reference speed (paper, section 6)
constexpr double kSecondsPerDay = 86400.0;
// Passages read but not yet computed, at most: enough to keep the workers busy while the
// connection's thread writes and commits a batch (a commit's fsync can take tens of ms), small
// enough to bound the decoded signals held (a 16,000-sample recording is 128 KB).
constexpr size_t kReadAhead = 64;
// The most workers computing passages (each holds its scratch memory for the whole refresh).
constexpr size_t kMaxRefreshWorkers = 8;
// The connection's thread is woken to read again once this few are left (and when a batch is
// complete), not after every passage: one wake-up per 32 passages instead of one each.
constexpr size_t kReadAgain = kReadAhead / 2;

struct Job {
  long long passage_id = 0;
  std::string crossing_id;
  std::string sensor_id;          // empty: the row names none (a database written without the triggers)
  double t_start = 0;
  Vec accel;  // handed back to the pool's spares once computed
  PassageInput input;
  bool valid_time = false;        // t_start within the limits: the passage has a day
  Eigen::Index accel_samples = 0;
  std::string decode_error;      // the row is outside the limits, or its recording unreadable
  PassageMetrics metrics;
  std::string error;             // the chain refused a parameter
  bool out_of_memory = false;    // the chain could not have its memory
};

void bind_optional(sqlite3_stmt* stmt, int index, const std::optional<double>& value) {
  if (value && std::isfinite(*value)) {
    sqlite3_bind_double(stmt, index, *value);
  } else {
    sqlite3_bind_null(stmt, index);
  }
}

double percentile(const std::vector<double>& sorted, double q) {  // linear, as numpy's default
  const double position = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<size_t>(std::floor(position));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (position - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

// Recomputes one sensor's rollups of one UTC day: one row per train type among its passages (one
// without metrics yet counts as 'unknown'), the statistics over the type's comparable passages
// (within the band of the type's reference speed at the crossing). The statements are prepared
// once per refresh.
class DailyRollup {
 public:
  DailyRollup(const Call& call, sqlite3* db)
      : clear_(call, db, "DELETE FROM crossing_daily WHERE crossing_id = ?1 AND sensor_id = ?2 AND day = ?3"),
        counts_(call, db,
                "SELECT coalesce(m.train_type, 'unknown') AS type, count(*), coalesce(sum(m.saturated), 0) "
                "FROM passages AS p LEFT JOIN passage_metrics AS m USING (passage_id) "
                "WHERE p.sensor_id = ?1 AND p.t_start >= ?2 AND p.t_start < ?2 + 86400 GROUP BY type"),
        values_(call, db,
                "SELECT train_type, speed, c_u, c_v, c_a, peak_u FROM ("
                "SELECT m.train_type, m.speed, m.c_u, m.c_v, m.c_a, m.peak_u, " +
                    reference_speed_sql("?4", "m.train_type") + " AS reference "
                "FROM passages AS p JOIN passage_metrics AS m USING (passage_id) "
                "WHERE p.sensor_id = ?1 AND p.t_start >= ?2 AND p.t_start < ?2 + 86400 "
                "AND m.saturated = 0 AND m.c_u IS NOT NULL AND m.c_v IS NOT NULL AND m.c_a IS NOT NULL) "
                "WHERE reference > 0 AND abs(speed / reference - 1) <= ?3"),
        write_(call, db,
               "INSERT OR REPLACE INTO crossing_daily (crossing_id, sensor_id, day, train_type, passages, saturated, "
               "comparable, speed_mean, c_u_mean, c_u_median, c_u_p95, c_v_mean, c_v_median, c_v_p95, "
               "c_a_mean, c_a_median, c_a_p95, peak_u_mean) "
               "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18)") {}

  void refresh(const std::string& crossing, const std::string& sensor, long long day) {
    for (auto& [type, t] : types_) {
      t.passages = t.saturated = 0;
      for (auto& column : t.columns) column.clear();
    }
    sqlite3_stmt* c = counts_.get();
    counts_.reset();
    sqlite3_bind_text(c, 1, sensor.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(c, 2, day);
    while (counts_.step()) {
      TypeRollup& t = types_[reinterpret_cast<const char*>(sqlite3_column_text(c, 0))];
      t.passages = sqlite3_column_int64(c, 1);
      t.saturated = sqlite3_column_int64(c, 2);
    }
    counts_.reset();
    sqlite3_stmt* v = values_.get();
    values_.reset();
    sqlite3_bind_text(v, 1, sensor.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(v, 2, day);
    sqlite3_bind_double(v, 3, kComparableSpeedBand);
    sqlite3_bind_text(v, 4, crossing.c_str(), -1, SQLITE_TRANSIENT);
    while (values_.step()) {
      TypeRollup& t = types_[reinterpret_cast<const char*>(sqlite3_column_text(v, 0))];
      for (int k = 0; k < 5; ++k) t.columns[k].push_back(sqlite3_column_double(v, k + 1));
    }
    values_.reset();
    sqlite3_stmt* d = clear_.get();
    clear_.reset();
    sqlite3_bind_text(d, 1, crossing.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(d, 2, sensor.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(d, 3, day);
    clear_.step();
    clear_.reset();
    for (auto& [type, t] : types_) {
      if (t.passages > 0) write(crossing, sensor, day, type, t);
    }
  }

 private:
  struct TypeRollup {
    long long passages = 0, saturated = 0;
    std::vector<double> columns[5];  // speed, c_u, c_v, c_a, peak_u of the comparable passages
  };

  void write(const std::string& crossing, const std::string& sensor, long long day, const std::string& type,
             TypeRollup& t) {
    sqlite3_stmt* w = write_.get();
    write_.reset();
    sqlite3_bind_text(w, 1, crossing.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 2, sensor.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(w, 3, day);
    sqlite3_bind_text(w, 4, type.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(w, 5, t.passages);
    sqlite3_bind_int64(w, 6, t.saturated);
    const size_t n = t.columns[0].size();
    sqlite3_bind_int64(w, 7, static_cast<long long>(n));
    auto mean = [&](const std::vector<double>& x) { double s = 0; for (double e : x) s += e; return s / x.size(); };
    if (n > 0) {
      sqlite3_bind_double(w, 8, mean(t.columns[0]));
      for (int k = 1; k <= 3; ++k) {
        std::vector<double>& sorted = t.columns[k];
        std::sort(sorted.begin(), sorted.end());
        sqlite3_bind_double(w, 9 + 3 * (k - 1), mean(sorted));
        sqlite3_bind_double(w, 10 + 3 * (k - 1), percentile(sorted, 0.5));
        sqlite3_bind_double(w, 11 + 3 * (k - 1), percentile(sorted, 0.95));
      }
      sqlite3_bind_double(w, 18, mean(t.columns[4]));
    }
    write_.step();
    write_.reset();
  }

  Statement clear_, counts_, values_, write_;
  // By type; kept across days (cleared, not freed), as the types of one sensor recur every day.
  std::map<std::string, TypeRollup> types_;
};

const char* flag_name(int bit) {
  switch (bit) {
    case kFlagTooShort: return "too_short";
    case kFlagNoAxles: return "no_axles";
    case kFlagNoCabinCar: return "no_cabin_car";
    case kFlagSpeedOutOfRange: return "speed_out_of_range";
    case kFlagNoisy: return "noisy";
    case kFlagSaturated: return "saturated";
    case kFlagUnknownTrain: return "unknown_train";
    case kFlagTypeDisagrees: return "type_disagrees";
    case kFlagTypeFromReport: return "type_from_report";
    default: return "no_reconstruction";
  }
}

struct Totals {
  long long done = 0, saturated = 0, measured = 0, errors = 0;
  std::map<std::string, long long> flags;
};

// One passage's row and recording, on the connection's thread.
class PassageReader {
 public:
  PassageReader(const Call& call, sqlite3* db, const TrainRecogniser* recogniser)
      // The recording is read only when its length is within the limit (length() of a BLOB
      // does not load it), so that no row can make the refresh hold more than that.
      : read_(call, db,
              "SELECT p.crossing_id, p.t_start, p.fs, coalesce(s.range_g, c.sensor_range_g), "
              "CASE WHEN typeof(p.accel) = 'blob' AND length(p.accel) <= ?2 THEN p.accel END, typeof(p.accel), "
              "length(p.accel), p.known_speed, p.known_t0, p.known_t1, p.sensor_id, p.train_type "
              "FROM passages AS p JOIN crossings AS c USING (crossing_id) "
              "LEFT JOIN sensors AS s ON s.sensor_id = p.sensor_id WHERE p.passage_id = ?1"),
        recogniser_(recogniser) {}

  void read(long long passage_id, Job& job) {
    job.passage_id = passage_id;
    sqlite3_stmt* r = read_.get();
    read_.reset();
    sqlite3_bind_int64(r, 1, passage_id);
    sqlite3_bind_int64(r, 2, 4 * kMaxRecordingSamples);
    if (!read_.step()) {
      job.decode_error = "passage has no crossing row";
      return;
    }
    job.crossing_id = reinterpret_cast<const char*>(sqlite3_column_text(r, 0));
    if (sqlite3_column_type(r, 10) != SQLITE_NULL) {
      job.sensor_id = reinterpret_cast<const char*>(sqlite3_column_text(r, 10));
    } else {
      job.sensor_id.clear();
    }
    job.decode_error = check_row(r, job);
    if (job.decode_error.empty()) {
      const std::string error =
          decode_float32(sqlite3_column_blob(r, 4), static_cast<size_t>(sqlite3_column_bytes(r, 4)), job.accel);
      if (!error.empty()) job.decode_error = "accel: " + error;
      job.accel_samples = job.accel.size();
    }
    if (sqlite3_column_type(r, 7) != SQLITE_NULL) job.input.known_speed = sqlite3_column_double(r, 7);
    job.input.recogniser = recogniser_;
    job.input.reported_train_type.clear();
    if (sqlite3_column_type(r, 11) == SQLITE_TEXT) {
      job.input.reported_train_type = reinterpret_cast<const char*>(sqlite3_column_text(r, 11));
    }
    if (sqlite3_column_type(r, 8) != SQLITE_NULL && sqlite3_column_type(r, 9) != SQLITE_NULL) {
      job.input.known_window = std::make_pair(sqlite3_column_double(r, 8), sqlite3_column_double(r, 9));
    }
    read_.reset();  // no read transaction held open between passages
  }

 private:
  // The row's time, rate and recording against the limits; empty when all hold.
  static std::string check_row(sqlite3_stmt* r, Job& job) {
    const bool numeric_time = sqlite3_column_type(r, 1) == SQLITE_INTEGER || sqlite3_column_type(r, 1) == SQLITE_FLOAT;
    job.t_start = sqlite3_column_double(r, 1);
    job.input.fs = sqlite3_column_double(r, 2);
    job.input.range_g = sqlite3_column_double(r, 3);
    if (!numeric_time || !start_time_within_limits(job.t_start)) {
      return "t_start = " + (numeric_time ? fmt_num(job.t_start) : std::string("a non-number")) +
             " is outside the Unix seconds from 1990-01-01 (" + fmt_num(kMinStartTime) + ") to 2100-01-01 (" +
             fmt_num(kMaxStartTime) + "); a time in milliseconds or microseconds since 1970 lies outside";
    }
    job.valid_time = true;
    if (!(job.input.fs >= kMinSampleRate && job.input.fs <= kMaxSampleRate)) {
      return "fs = " + fmt_num(job.input.fs) + " Hz is outside [" + fmt_num(kMinSampleRate) + ", " +
             fmt_num(kMaxSampleRate) + "] Hz";
    }
    const std::string type = reinterpret_cast<const char*>(sqlite3_column_text(r, 5));
    if (type == "null") return "accel is NULL: the recording was dropped before it was computed";
    if (type != "blob") return "accel is " + type + ", not a BLOB of float32 samples";
    const long long bytes = sqlite3_column_int64(r, 6);
    if (bytes / 4 > kMaxRecordingSamples) {
      return "accel " + over_recording_limit(bytes / 4);
    }
    return {};
  }

  Statement read_;
  const TrainRecogniser* recogniser_;
};

// Writes a computed batch's rows and the rollups of the days it touches, in one transaction.
class BatchWriter {
 public:
  BatchWriter(const Call& call, sqlite3* db, DailyRollup& rollup)
      : call_(call), db_(db), rollup_(rollup),
        write_(call, db,
               "INSERT OR REPLACE INTO passage_metrics (passage_id, method_version, train_type, flags, saturated, "
               "speed, t0, t1, peak_u, peak_v, peak_a, c_u, c_v, c_a, lambda1, lambda2, f_highpass, note, "
               "used_known, computed_at, error) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, "
               "?15, ?16, ?17, ?18, ?19, ?20, ?21)") {}

  void write(const std::vector<Job>& jobs, Totals& totals) {
    Transaction txn(call_, db_);
    std::set<std::tuple<std::string, std::string, long long>> days;  // crossing, sensor, day
    const double now = static_cast<double>(std::chrono::duration_cast<std::chrono::milliseconds>(
                           std::chrono::system_clock::now().time_since_epoch()).count()) / 1000.0;
    Totals batch;
    for (const Job& job : jobs) {
      const PassageMetrics& m = job.metrics;
      const std::string failure =
          !job.decode_error.empty() ? job.decode_error
          : job.out_of_memory       ? out_of_memory_computing(job.accel_samples)
                                    : job.error;
      sqlite3_stmt* w = write_.get();
      write_.reset();
      sqlite3_bind_int64(w, 1, job.passage_id);
      sqlite3_bind_int(w, 2, kMethodVersion);
      sqlite3_bind_text(w, 3, failure.empty() ? m.train_type.c_str() : "unknown", -1, SQLITE_TRANSIENT);
      sqlite3_bind_int(w, 4, failure.empty() ? m.flags : kFlagFailed);
      sqlite3_bind_int(w, 5, m.saturated ? 1 : 0);
      bind_optional(w, 6, m.speed);
      bind_optional(w, 7, m.window_t0);
      bind_optional(w, 8, m.window_t1);
      bind_optional(w, 9, m.peak_u);
      bind_optional(w, 10, m.peak_v);
      bind_optional(w, 11, m.peak_a);
      bind_optional(w, 12, m.c_u);
      bind_optional(w, 13, m.c_v);
      bind_optional(w, 14, m.c_a);
      sqlite3_bind_double(w, 15, job.input.lambda_long);
      sqlite3_bind_double(w, 16, job.input.lambda_short);
      bind_optional(w, 17, m.f_highpass);
      if (m.note.empty() || !failure.empty()) {
        sqlite3_bind_null(w, 18);
      } else {
        sqlite3_bind_text(w, 18, m.note.c_str(), -1, SQLITE_TRANSIENT);
      }
      sqlite3_bind_int(w, 19, (m.used_known_speed || m.used_known_window) ? 1 : 0);
      sqlite3_bind_double(w, 20, now);
      if (failure.empty()) {
        sqlite3_bind_null(w, 21);
      } else {
        sqlite3_bind_text(w, 21, failure.c_str(), -1, SQLITE_TRANSIENT);
      }
      write_.step();
      ++batch.done;
      batch.saturated += m.saturated;
      batch.measured += m.c_v.has_value();
      batch.errors += !failure.empty();
      for (int bit = 1; bit <= kFlagTypeFromReport; bit <<= 1) {
        if (failure.empty() && bit != kFlagFailed && (m.flags & bit)) ++batch.flags[flag_name(bit)];
      }
      if (!job.crossing_id.empty() && !job.sensor_id.empty() && job.valid_time) {
        days.emplace(job.crossing_id, job.sensor_id,
                     static_cast<long long>(std::floor(job.t_start / kSecondsPerDay) * kSecondsPerDay));
      }
    }
    write_.reset();
    for (const auto& [crossing, sensor, day] : days) rollup_.refresh(crossing, sensor, day);
    txn.commit();
    // Counted once committed: an interrupted batch is not in the summary.
    totals.done += batch.done;
    totals.saturated += batch.saturated;
    totals.measured += batch.measured;
    totals.errors += batch.errors;
    for (const auto& [name, count] : batch.flags) totals.flags[name] += count;
  }

 private:
  const Call& call_;
  sqlite3* db_;
  DailyRollup& rollup_;
  Statement write_;
};

// The passages of one batch: read on the connection's thread, computed by the workers, written
// by the connection's thread once all are computed.
struct Batch {
  std::vector<Job> jobs;
  size_t read = 0;      // jobs[0, read) are read and may be computed
  size_t claimed = 0;   // jobs[0, claimed) are taken by a worker
  size_t computed = 0;  // jobs finished
};

// glibc returns the free top of a heap to the system (and the next passage faults its pages in
// again) once it exceeds the trim threshold, which starts at 128 KiB and rises, with the mmap
// threshold, to twice the size of the largest mmapped block freed so far. Which blocks a refresh
// happens to free first decided between 5,600 and 920,000 page faults on the year's 36,500
// passages, 20.4 against 25.3 s (docs/benchmarks.md). Freeing one block of a
// passage's working set first raises both thresholds the way glibc's own dynamic rule does
// (mallopt(3): "the threshold is adjusted upward to the size of the freed block"), before the
// workers start; it changes nothing where they are already higher or fixed by the user.
void raise_malloc_trim_threshold() {
  constexpr size_t kWorkingSet = size_t{8} << 20;  // bytes: above a passage's buffers, in one block
  void* block = std::malloc(kWorkingSet);
  if (!block) return;
  static_cast<volatile unsigned char*>(block)[0] = 0;  // a block used, so that the pair is not elided
  std::free(block);
}

// Workers computing the read passages of the batches in flight, oldest batch first, one passage
// at a time: no static split, so that a slow passage, or a core taken by another process, leaves
// no worker idle while a read passage waits. They live for the whole refresh, so that their
// per-thread scratch memory (core/signal/scratch.hpp) is allocated and faulted in once, not once
// a batch. The connection's thread hands them work and takes finished batches through the
// members below, under `mutex`.
class ComputePool {
 public:
  // Starts up to `workers` threads: as many as the system gives (a thread's stack may not be had
  // under an address-space limit), failing only when it gives none.
  explicit ComputePool(unsigned workers) {
    raise_malloc_trim_threshold();
    spare.reserve(kReadAhead + workers);  // a worker's push_back below never allocates
    std::string refusal;
    for (unsigned w = 0; w < workers; ++w) {
      try {
        threads_.emplace_back([this] { run(); });
      } catch (const std::system_error& e) {
        refusal = e.what();
        break;
      }
    }
    if (threads_.empty()) throw SqlError("cm_refresh: cannot start a worker thread: " + refusal, SQLITE_NOMEM);
  }
  ~ComputePool() {  // also on an error or an interrupt: the workers finish their passage and stop
    {
      std::lock_guard<std::mutex> lock(mutex);
      stop_ = true;
    }
    work_ready.notify_all();
    for (auto& t : threads_) t.join();
  }
  ComputePool(const ComputePool&) = delete;
  ComputePool& operator=(const ComputePool&) = delete;

  std::mutex mutex;
  std::condition_variable work_ready;      // a passage was read
  std::condition_variable passage_done;    // a passage was computed
  std::deque<std::unique_ptr<Batch>> batches;  // in flight, oldest first
  size_t uncomputed = 0;                   // read, not yet computed
  // Recordings' buffers of computed passages, for the next ones read: one 128 KB allocation
  // (and its page faults) less per passage. At most kReadAhead + workers of them exist.
  std::vector<Vec> spare;

 private:
  // Whatever happens inside the chain is this passage's failure, never the refresh's: even a
  // message that cannot be allocated leaves the passage marked (out_of_memory), for the
  // connection's thread to word.
  static void compute(Job& job) noexcept {
    if (!job.decode_error.empty()) return;
    try {
      try {
        const Status s = compute_passage_metrics(job.accel, job.input, job.metrics);
        if (s.kind() == Status::Kind::kOutOfMemory) job.out_of_memory = true;
        else if (!s.ok()) job.error = s.message();
      } catch (const std::bad_alloc&) {
        job.out_of_memory = true;
      } catch (const std::exception& e) {
        job.error = std::string("internal error: ") + e.what();
      } catch (...) {
        job.error = "internal error";
      }
    } catch (...) {
      job.out_of_memory = true;
    }
    if (job.out_of_memory || !job.error.empty()) job.metrics = PassageMetrics();
  }

  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      if (stop_) return;
      Batch* batch = nullptr;
      for (const auto& b : batches) {
        if (b->claimed < b->read) {
          batch = b.get();
          break;
        }
      }
      if (!batch) {
        work_ready.wait(lock);
        continue;
      }
      Job& job = batch->jobs[batch->claimed++];
      lock.unlock();
      compute(job);
      lock.lock();
      spare.push_back(std::move(job.accel));
      job.accel = Vec();
      ++batch->computed;  // the batch stays in `batches` until this count reaches its size
      --uncomputed;
      // Only the connection's thread waits on it, for either of these.
      if (batch->computed == batch->jobs.size() || uncomputed == kReadAgain) passage_done.notify_one();
    }
  }

  bool stop_ = false;
  std::vector<std::thread> threads_;
};

// Refreshes todo in batches: reads the passages ahead on this (the connection's) thread, the
// pool computes them, and each batch is written in one transaction as soon as all of its
// passages are computed, in order. progress() is called after each committed batch.
template <class Progress>
void refresh_passages(const Call& call, sqlite3* db, const std::vector<long long>& todo, size_t batch_size,
                      DailyRollup& rollup, Totals& totals, Progress progress) {
  if (todo.empty()) return;
  if (interrupted(db)) throw SqlError("interrupted", SQLITE_INTERRUPT);
  const std::shared_ptr<const TrainCatalogue> catalogue = connection_catalogue(call, db);
  const TrainRecogniser recogniser(*catalogue);
  PassageReader reader(call, db, &recogniser);
  BatchWriter writer(call, db, rollup);
  const unsigned workers = worker_count(0, kMaxRefreshWorkers);
  ComputePool pool(workers);
  size_t next = 0;  // the next passage of todo to read
  std::unique_lock<std::mutex> lock(pool.mutex);
  for (;;) {
    if (!pool.batches.empty() && pool.batches.front()->computed == pool.batches.front()->jobs.size()) {
      std::unique_ptr<Batch> done = std::move(pool.batches.front());
      pool.batches.pop_front();
      lock.unlock();
      if (interrupted(db)) throw SqlError("interrupted", SQLITE_INTERRUPT);
      writer.write(done->jobs, totals);
      progress();
      lock.lock();
      continue;
    }
    if (next == todo.size() && pool.batches.empty()) break;
    if (next < todo.size() && pool.uncomputed < kReadAhead) {
      if (pool.batches.empty() || pool.batches.back()->read == pool.batches.back()->jobs.size()) {
        auto batch = std::make_unique<Batch>();
        batch->jobs.resize(std::min(todo.size() - next, batch_size));
        pool.batches.push_back(std::move(batch));
      }
      Batch& batch = *pool.batches.back();
      Job& job = batch.jobs[batch.read];  // no worker touches it before `read` is raised
      if (!pool.spare.empty()) {
        job.accel = std::move(pool.spare.back());
        pool.spare.pop_back();
      }
      lock.unlock();
      reader.read(todo[next], job);
      ++next;
      lock.lock();
      ++batch.read;
      ++pool.uncomputed;
      pool.work_ready.notify_one();
      continue;
    }
    pool.passage_done.wait(lock, [&] {
      const bool front_done = !pool.batches.empty() && pool.batches.front()->computed == pool.batches.front()->jobs.size();
      return front_done || (next < todo.size() && pool.uncomputed <= kReadAgain);
    });
  }
}

// Rolls up days found without a rollup, evaluates the alert rules and forecasts when each rule's
// level is reached (crossing_forecasts), in one transaction.
AlertCounts finish_refresh(const Call& call, sqlite3* db, DailyRollup& rollup, long long& forecasts) {
  Transaction txn(call, db);
  // Days with passages but no rollup (metrics imported from elsewhere, or a rollup table
  // emptied by hand) are rolled up too, so that the views never miss a day.
  std::vector<std::tuple<std::string, std::string, long long>> missing;
  {
    Statement days(call, db,
                   "SELECT DISTINCT p.crossing_id, p.sensor_id, CAST(p.t_start / 86400 AS INTEGER) * 86400 AS day "
                   "FROM passages AS p JOIN passage_metrics AS m USING (passage_id) "
                   "WHERE p.sensor_id IS NOT NULL AND " + start_time_within_limits_sql("p.t_start") +
                   " AND NOT EXISTS (SELECT 1 FROM crossing_daily AS d WHERE d.crossing_id = p.crossing_id "
                   "AND d.sensor_id = p.sensor_id AND d.day = CAST(p.t_start / 86400 AS INTEGER) * 86400)");
    while (days.step()) {
      missing.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(days.get(), 0)),
                           reinterpret_cast<const char*>(sqlite3_column_text(days.get(), 1)),
                           sqlite3_column_int64(days.get(), 2));
    }
  }
  for (const auto& [crossing, sensor, day] : missing) rollup.refresh(crossing, sensor, day);
  const AlertCounts alerts = evaluate_alerts(call, db);
  forecasts = refresh_forecasts(call, db);
  txn.commit();
  return alerts;
}

// cm_refresh's second argument: the name of an SQL function of two arguments, called as
// name(done, total). Checked here, before any work, so that a name of no such function fails
// at once.
std::string progress_sql(const Call& call, sqlite3* db) {
  const std::string name(call.text(1, "progress"));
  std::string sql = "SELECT \"";
  for (const char c : name) sql += c == '"' ? std::string("\"\"") : std::string(1, c);
  sql += "\"(?1, ?2)";
  sqlite3_stmt* probe = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &probe, nullptr);
  sqlite3_finalize(probe);
  if (rc != SQLITE_OK || name.empty() || name.find('\0') != std::string::npos) {
    call.fail_arg(1, "progress", "must name an SQL function of two arguments (done, total), found '" + name + "': " +
                                     (rc != SQLITE_OK ? sqlite3_errmsg(db) : "an empty name"));
  }
  return sql;
}

void cm_refresh(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  const long long batch = call.has(0) ? call.integer(0, "batch_size") : kDefaultBatch;
  if (batch < 1 || batch > 100000) call.fail_arg(0, "batch_size", "must be between 1 and 100000, found " + std::to_string(batch));
  std::optional<Statement> progress_call;
  if (call.has(1)) progress_call.emplace(call, db, progress_sql(call, db));
  require_autocommit(call, db);
  const UntrustedSchema untrusted(db);
  const MinimumBusyTimeout busy_wait(call, db);
  const bool terminal = isatty(STDERR_FILENO);
  const RefreshLock lock(call, db, [&] {
    if (terminal) std::fprintf(stderr, "cm_refresh: waiting for another refresh of this database to finish\n");
  });
  const auto start = std::chrono::steady_clock::now();
  std::vector<long long> todo;
  long long without_recording = 0;  // computed by an older method, recording dropped: kept as they are
  {
    // Sorted here rather than by ORDER BY, which makes SQLite scan the table's rows (a page each,
    // for rows with an 8 s recording: 0.12 s for a year) instead of a covering index (0.006 s).
    // A passage whose recording was dropped keeps the metrics it has: it cannot be computed
    // again, by a newer method or any other (counted in the summary).
    // The recording is looked at only for a passage that has (older) metrics (kRecordingDropped).
    Statement pending(call, db,
                      std::string("SELECT p.passage_id, m.passage_id IS NOT NULL AND ") + kRecordingDropped +
                      " FROM passages AS p LEFT JOIN passage_metrics AS m USING (passage_id) "
                      "WHERE m.passage_id IS NULL OR m.method_version < ?1");
    sqlite3_bind_int(pending.get(), 1, kMethodVersion);
    while (pending.step()) {
      if (sqlite3_column_int(pending.get(), 1)) {
        ++without_recording;
      } else {
        todo.push_back(sqlite3_column_int64(pending.get(), 0));
      }
    }
    std::sort(todo.begin(), todo.end());
  }
  Totals totals;
  AlertCounts alerts;
  long long forecasts = 0;
  DailyRollup rollup(call, db);
  // Ctrl-C in the shell (sqlite3_interrupt) makes the next statement fail: what the current
  // batch had written is rolled back by its Transaction, what earlier batches wrote stays, and
  // the passages computed for later batches are dropped.
  // The caller's progress function: (0, total) first, then (done, total) after each committed batch.
  const auto report = [&] {
    if (!progress_call) return;
    sqlite3_bind_int64(progress_call->get(), 1, totals.done);
    sqlite3_bind_int64(progress_call->get(), 2, static_cast<long long>(todo.size()));
    while (progress_call->step()) {
    }
    progress_call->reset();
  };
  try {
    report();
    refresh_passages(call, db, todo, static_cast<size_t>(batch), rollup, totals, [&] {
      report();
      if (!terminal) return;
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double rate = static_cast<double>(totals.done) / std::max(seconds, 1e-9);
      std::fprintf(stderr, "\rcm_refresh: %lld/%zu passages, %.0f/s, %.0f s left   ", totals.done, todo.size(), rate,
                   static_cast<double>(todo.size() - static_cast<size_t>(totals.done)) / std::max(rate, 1e-9));
      std::fflush(stderr);
    });
    if (terminal && !todo.empty()) std::fputc('\n', stderr);
    alerts = finish_refresh(call, db, rollup, forecasts);
  } catch (const SqlError&) {
    if (!interrupted(db)) throw;
    if (terminal) std::fputc('\n', stderr);
    call.fail("interrupted after " + std::to_string(totals.done) + " of " + std::to_string(todo.size()) +
              " passages; those are committed, and the next call resumes", SQLITE_INTERRUPT);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string json = "{\"done\":" + std::to_string(totals.done) + ",\"measured\":" + std::to_string(totals.measured) +
                     ",\"saturated\":" + std::to_string(totals.saturated) + ",\"errors\":" +
                     std::to_string(totals.errors) + ",\"flags\":{";
  bool first_flag = true;
  for (const auto& [name, count] : totals.flags) {
    json += (first_flag ? "\"" : ",\"") + name + "\":" + std::to_string(count);
    first_flag = false;
  }
  char tail[192];
  std::snprintf(tail, sizeof tail,
                "},\"skipped_without_recording\":%lld,\"alerts_opened\":%lld,\"alerts_closed\":%lld,"
                "\"forecasts\":%lld,\"seconds\":%.3f}",
                without_recording, alerts.opened, alerts.closed, forecasts, seconds);
  call.result_text(json + tail);
}

}  // namespace

const std::vector<ScalarFunction>& refresh_functions() {
  static const std::vector<ScalarFunction> table = {
      {"cm_refresh", guarded<cm_refresh>, 0, 2, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
