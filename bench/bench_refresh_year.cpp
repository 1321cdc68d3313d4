// bench_refresh_year: cm_refresh() throughput on one year of passages of one crossing (issue 3):
// 36,500 recordings (100 a day) of 8 s at 2 kHz of a 7-car X2 over a UIC60 crossing at about
// 160 km/h. Synthesizing 36,500 recordings would take longer than the refresh itself, so a pool
// of distinct recordings (default 500, fixtures/synth, as bench_passage_chain make-db makes
// them) is synthesized and stored under distinct passage rows in turn: every row is computed in
// full by the refresh (no caching of equal BLOBs exists), but the data hold only --pool distinct
// signals.
//   bench_refresh_year --extension build/railcm.so [--db PATH] [--passages N] [--pool K]
//                      [--seed S] [--batch B] [--reuse] [--rules FILE] [--compare-chain]
// --reuse keeps the database and clears its metrics, rollups and alerts before timing. Either
// way the WAL is checkpointed and emptied before the timer starts.
// --rules FILE reads alert rules (e.g. sql/alert_rules.sql) into the database first, so that the
// refresh's alert evaluation has rules to evaluate (the database is made without any).
// --compare-chain then runs the chain alone on the same passages, right after the refresh: the
// pool's recordings read once (pass the --pool the database was made with), one passage computed
// untimed (FFT plans), then railcm::compute_passage_metrics on every passage on as many threads
// as cm_refresh uses, no SQL; the difference is the refresh's own cost, measured at the same
// load (it includes the refresh's FFT planning, about 0.3 s).
// Prints the refresh's wall and CPU time, passages per second, ms per passage and the ratio to
// the 20 s target, with the load average. Asserts nothing.
#include <sqlite3.h>
#include <sys/resource.h>

#include "bench/bench_support.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/monitor/passage_metrics.hpp"
#include "fixtures/synth/passage_synth.hpp"
#include "fixtures/synth/train_layout.hpp"

namespace {

constexpr double kFs = 2000;
constexpr double kRecordSeconds = 8;
constexpr double kLineSpeed = 44.4444;  // 160 km/h
constexpr double kEpoch = 1767225600;   // 2026-01-01T00:00:00Z

using railcm::bench::die;
using railcm::bench::exec;
using railcm::bench::load_average;
using railcm::bench::seconds_since;

// One 8 s recording of a 7-car X2 around the line speed (speed N(1, 0.03), drift +-1 %, power
// car leading or trailing, degradation 0.15-0.35, the fixtures' noise and drift, +-100 g).
std::vector<float> synthesize_one(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  railcm::synth::PassageSpec spec;
  spec.train = "X2";
  spec.n_coaches = 5;
  spec.power_car_leading = unit(rng) < 0.5;
  spec.speed = kLineSpeed * std::clamp(1.0 + 0.03 * normal(rng), 0.9, 1.1);
  spec.speed_drift = 0.02 * (unit(rng) - 0.5);
  spec.support = "stiff";
  spec.facing = true;
  spec.degradation = 0.15 + 0.2 * unit(rng);
  spec.sensor_position = 0.6;
  spec.noise_rms = 0.02 + 0.03 * unit(rng);
  spec.drift_amplitude = 0.01 + 0.04 * unit(rng);
  spec.range_g = 100;
  spec.fs = kFs;
  spec.seed = seed;
  railcm::bench::fit_record(spec, kRecordSeconds, 1.8 + 0.6 * unit(rng));
  railcm::synth::Passage passage;
  if (auto s = railcm::synth::synthesize(spec, passage); !s.ok()) die("synthesize: " + s.message());
  if (passage.accel.size() != static_cast<size_t>(kRecordSeconds * kFs)) die("a recording is not 16000 samples");
  return passage.accel;
}

// CPU seconds (user + system) of the whole process so far.
double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// The chain alone on `passages` passages, passage i being pool recording i % pool size (as the
// rows are stored), on cm_refresh's number of threads taking the next passage as they finish.
void compare_chain(sqlite3* db, long passages, long pool_size, double refresh_seconds, double refresh_cpu) {
  std::vector<railcm::Vec> pool;
  sqlite3_stmt* read = nullptr;
  if (sqlite3_prepare_v2(db, "SELECT accel FROM passages ORDER BY passage_id LIMIT ?1", -1, &read, nullptr) != SQLITE_OK) {
    die(std::string("prepare: ") + sqlite3_errmsg(db));
  }
  sqlite3_bind_int64(read, 1, std::min(passages, pool_size));
  while (sqlite3_step(read) == SQLITE_ROW) {
    const auto* samples = static_cast<const float*>(sqlite3_column_blob(read, 0));
    const int n = sqlite3_column_bytes(read, 0) / 4;
    railcm::Vec accel(n);
    for (int k = 0; k < n; ++k) accel[k] = samples[k];
    pool.push_back(std::move(accel));
  }
  sqlite3_finalize(read);
  railcm::PassageInput input;
  input.fs = kFs;
  input.range_g = 100;
  const unsigned n_threads = std::max(1u, std::min<unsigned>(std::thread::hardware_concurrency(), 8));
  std::atomic<long> next{0}, measured{0};
  {
    // Plans this copy of core/'s FFTs (the extension has its own copy, planned by the refresh,
    // which the refresh's time includes: about 1e9 instructions, 0.3 s, once).
    railcm::PassageMetrics m;
    (void)railcm::compute_passage_metrics(pool.front(), input, m);
  }
  const std::string load_before = load_average();
  const double cpu_before = cpu_seconds();
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  for (unsigned t = 0; t < n_threads; ++t) {
    threads.emplace_back([&]() {
      for (long i; (i = next++) < passages;) {
        railcm::PassageMetrics m;
        if (railcm::compute_passage_metrics(pool[static_cast<size_t>(i) % pool.size()], input, m).ok() && m.c_v) ++measured;
      }
    });
  }
  for (auto& t : threads) t.join();
  const double seconds = seconds_since(start), cpu = cpu_seconds() - cpu_before;
  std::printf("chain alone (compute_passage_metrics, %u threads, no SQL) on the same %ld passages: %.1f s wall, "
              "%.1f s CPU, %.0f passages/s, %ld with C_v; load average before %s, after %s\n",
              n_threads, passages, seconds, cpu, passages / seconds, measured.load(), load_before.c_str(),
              load_average().c_str());
  std::printf("the refresh's own cost: %.1f s wall (%.0f %% of the refresh), %.1f s CPU\n", refresh_seconds - seconds,
              100.0 * (refresh_seconds - seconds) / refresh_seconds, refresh_cpu - cpu);
}

}  // namespace

int main(int argc, char** argv) {
  std::string extension, path = "/tmp/railcm-bench-year.db", rules;
  long passages = 36500, pool_size = 500, batch = 0;
  uint64_t seed = 1;
  bool reuse = false, chain = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) die("missing value after " + arg);
      return argv[++i];
    };
    if (arg == "--extension") extension = value();
    else if (arg == "--db") path = value();
    else if (arg == "--passages") passages = std::atol(value().c_str());
    else if (arg == "--pool") pool_size = std::atol(value().c_str());
    else if (arg == "--seed") seed = std::strtoull(value().c_str(), nullptr, 10);
    else if (arg == "--batch") batch = std::atol(value().c_str());
    else if (arg == "--reuse") reuse = true;
    else if (arg == "--rules") rules = value();
    else if (arg == "--compare-chain") chain = true;
    else die("unknown option " + arg);
  }
  if (extension.empty() || passages < 1 || pool_size < 1 || batch < 0) {
    die("usage: bench_refresh_year --extension build/railcm.so [--db PATH] [--passages N] [--pool K] [--seed S] "
        "[--batch B] [--reuse] [--rules FILE] [--compare-chain]");
  }
  if (!reuse) {
    for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  }
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) die("cannot open " + path);
  sqlite3_db_config(db, SQLITE_DBCONFIG_ENABLE_LOAD_EXTENSION, 1, nullptr);
  char* error = nullptr;
  if (sqlite3_load_extension(db, extension.c_str(), nullptr, &error) != SQLITE_OK) {
    die("cannot load " + extension + ": " + (error ? error : "?"));
  }
  std::printf("bench_refresh_year: %ld passages of 8 s at 2 kHz (7-car X2, one UIC60 crossing, 160 km/h), "
              "%ld distinct recordings; %u hardware threads; load average %s\n",
              passages, pool_size, std::thread::hardware_concurrency(), load_average().c_str());
  // As sql/schema.sql makes a database: incremental auto-vacuum, WAL, the migrations.
  exec(db, "PRAGMA auto_vacuum = INCREMENTAL; PRAGMA journal_mode = WAL; PRAGMA foreign_keys = ON; SELECT railcm_migrate();");
  if (!reuse) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::vector<float>> pool(static_cast<size_t>(pool_size));
    std::vector<std::thread> workers;
    const unsigned n_threads = std::max(1u, std::thread::hardware_concurrency());
    for (unsigned t = 0; t < n_threads; ++t) {
      workers.emplace_back([&, t]() {
        for (size_t k = t; k < pool.size(); k += n_threads) pool[k] = synthesize_one(seed * 1000003ULL + k);
      });
    }
    for (auto& w : workers) w.join();
    const double synth_s = seconds_since(start);
    exec(db, "INSERT INTO crossings (crossing_id, location, name, design, direction, radius, installed_year, "
             "sensor_range_g, fs, sensor_offset, line_speed) VALUES ('BENCH', 'bench', 'BENCH', 'UIC60', 'facing', "
             "1200, 2012, 100, 2000, 0.6, 44.4444)");
    exec(db, "BEGIN");
    sqlite3_stmt* insert = nullptr;
    if (sqlite3_prepare_v2(db, "INSERT INTO passages (crossing_id, t_start, fs, train_type, accel, source) "
                               "VALUES ('BENCH', ?1, 2000, 'X2', ?2, ?3)", -1, &insert, nullptr) != SQLITE_OK) {
      die(std::string("prepare: ") + sqlite3_errmsg(db));
    }
    const double step = 365.0 * 86400.0 / static_cast<double>(passages);
    for (long i = 0; i < passages; ++i) {
      const auto& accel = pool[static_cast<size_t>(i % pool_size)];
      sqlite3_bind_double(insert, 1, kEpoch + std::floor(i * step * 1000.0) / 1000.0);
      sqlite3_bind_blob(insert, 2, accel.data(), static_cast<int>(accel.size() * sizeof(float)), SQLITE_STATIC);
      const std::string source = "pool-" + std::to_string(i % pool_size);
      sqlite3_bind_text(insert, 3, source.c_str(), -1, SQLITE_TRANSIENT);
      if (sqlite3_step(insert) != SQLITE_DONE) die(std::string("insert: ") + sqlite3_errmsg(db));
      sqlite3_reset(insert);
    }
    sqlite3_finalize(insert);
    exec(db, "COMMIT");
    std::printf("made: %ld recordings synthesized in %.1f s, %ld passages stored in %.1f s in total\n", pool_size,
                synth_s, passages, seconds_since(start));
  } else {
    exec(db, "DELETE FROM passage_metrics; DELETE FROM crossing_daily; DELETE FROM alerts; DELETE FROM alert_state;");
  }
  if (!rules.empty()) {
    std::ifstream file(rules);
    if (!file) die("cannot read " + rules);
    const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    exec(db, text);
    std::printf("alert rules from %s\n", rules.c_str());
  }
  // Both ways start the refresh on an empty WAL: otherwise its first commits would also copy the
  // pages of the making or the clearing into the database (a --reuse run's clearing leaves about
  // as many pages in the WAL as the refresh then writes), which is not the refresh's work.
  exec(db, "PRAGMA wal_checkpoint(TRUNCATE)");
  const std::string sql = batch > 0 ? "SELECT cm_refresh(" + std::to_string(batch) + ")" : "SELECT cm_refresh()";
  const std::string load_before = load_average();
  const double cpu_before = cpu_seconds();
  const auto start = std::chrono::steady_clock::now();
  sqlite3_stmt* refresh = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &refresh, nullptr) != SQLITE_OK) die(std::string("prepare: ") + sqlite3_errmsg(db));
  if (sqlite3_step(refresh) != SQLITE_ROW) die(std::string("cm_refresh: ") + sqlite3_errmsg(db));
  const double seconds = seconds_since(start), cpu = cpu_seconds() - cpu_before;
  std::printf("%s -> %s\n", sql.c_str(), reinterpret_cast<const char*>(sqlite3_column_text(refresh, 0)));
  sqlite3_finalize(refresh);
  const long long measured = [&] {
    sqlite3_stmt* q = nullptr;
    sqlite3_prepare_v2(db, "SELECT count(*) FROM passage_metrics WHERE c_v IS NOT NULL", -1, &q, nullptr);
    sqlite3_step(q);
    const long long n = sqlite3_column_int64(q, 0);
    sqlite3_finalize(q);
    return n;
  }();
  std::printf("\nrefresh of %ld passages: %.1f s wall, %.1f s CPU, %.0f passages/s, %.2f ms per passage (wall), "
              "%lld with C_v; target 20 s: %.2f x the target\n",
              passages, seconds, cpu, passages / seconds, 1e3 * seconds / passages, measured, seconds / 20.0);
  std::printf("load average before %s, after %s\n", load_before.c_str(), load_average().c_str());
  if (chain) compare_chain(db, passages, pool_size, seconds, cpu);
  sqlite3_close(db);
  return 0;
}
