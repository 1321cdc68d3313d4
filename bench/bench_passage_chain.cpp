// The per-passage chain (speed, saturation, cabin-car window, displacement, three indicators)
// computed in SQL with the railcm extension: the C++ half of bench/passage_chain, which runs it
// beside the same chain in numpy/SciPy (bench/passage_chain_numpy.py) and prints the table.
//
//   bench_passage_chain make-db DB --passages N --seed S
//       N synthesized 8 s recordings of a 7-car X2 (power car + 5 coaches + cabin car) at
//       150-170 km/h, 2 kHz, into passages(passage_id, fs, range_g, accel) and their truth
//       into truth(passage_id, speed, cabin_t0, cabin_t1, cabin_t_center, clipped, ...).
//   bench_passage_chain serve DB EXTENSION
//       reads commands from stdin, one per line, and answers each with one JSON line:
//         metrics   one pass of SELECT cm_metrics(accel, fs, range_g) FROM passages
//         chain     one pass of the chain of separate functions (cm_speed, cm_saturated,
//                   cm_cabin_bogie, cm_displacement, cm_indicator x3), see kChainSql
//         core      compute_passage_metrics on the decoded blobs, no SQL (the floor)
//         metrics2  the metrics pass split over two threads, one connection each (by passage_id % 2)
//         stages    the steps of compute_passage_metrics timed one by one (see run_stages)
//         kernels   microseconds per call of the chain's kernels (see run_kernels)
//         dump      the latest metrics and chain results, one JSON line per passage, then {"done":1}
//         quit
//       so that a driver can interleave rounds of this and of another implementation.
//   bench_passage_chain once DB EXTENSION [metrics|chain|core] [LIMIT]
//       a cold and a warm pass over the first LIMIT passages, each timed; the warm one runs in
//       profiled_pass (for valgrind --tool=callgrind --toggle-collect).
#include <sqlite3.h>

#include <algorithm>
#include <numbers>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/monitor/bogie_detection.hpp"
#include "core/monitor/indicator.hpp"
#include "core/monitor/motion_reconstruction.hpp"
#include "core/monitor/passage_metrics.hpp"
#include "core/monitor/saturation.hpp"
#include "core/monitor/train_layout.hpp"
#include "core/monitor/train_speed.hpp"
#include "core/signal/butterworth.hpp"
#include "core/signal/fft.hpp"
#include "core/signal/integrate.hpp"
#include "core/signal/two_rate_integrate.hpp"
#include "core/signal/zero_phase.hpp"
#include "bench/bench_support.hpp"
#include "fixtures/synth/passage_synth.hpp"
#include "fixtures/synth/train_layout.hpp"

namespace {

static_assert(std::endian::native == std::endian::little, "blobs are little-endian float32");

constexpr double kRecordSeconds = 8.0;
constexpr double kFs = 2000.0;
constexpr double kRangeG = 100.0;

// The chain of separate functions, as an analyst would write it. MATERIALIZED keeps SQLite from
// flattening the CTEs, which would evaluate cm_speed and cm_cabin_bogie once per reference.
constexpr const char* kChainSql = R"sql(
WITH s AS MATERIALIZED (
  SELECT passage_id, accel, fs, range_g, cm_speed(accel, fs) AS speed
  FROM passages WHERE passage_id % ?1 = ?2),
w AS MATERIALIZED (
  SELECT passage_id, accel, fs, speed, cm_saturated(accel, range_g) AS saturated,
         cm_cabin_bogie(accel, fs, speed) AS cabin
  FROM s),
c AS MATERIALIZED (
  SELECT passage_id, accel, fs, speed, saturated, cabin,
         CASE WHEN saturated = 0 AND cabin IS NOT NULL THEN cabin ->> 't0' END AS t0,
         CASE WHEN saturated = 0 AND cabin IS NOT NULL THEN cabin ->> 't1' END AS t1
  FROM w)
SELECT passage_id, speed, saturated, cabin,
       ts_max_abs(ts_slice(cm_displacement(accel, fs, speed), fs, t0, t1)) AS peak_u_raw,
       cm_indicator(accel, fs, speed, 1.0, 0.2, 'u', t0, t1) AS c_u,
       cm_indicator(accel, fs, speed, 1.0, 0.2, 'v', t0, t1) AS c_v,
       cm_indicator(accel, fs, speed, 1.0, 0.2, 'a', t0, t1) AS c_a
FROM c ORDER BY passage_id
)sql";

constexpr const char* kMetricsSql =
    "SELECT passage_id, cm_metrics(accel, fs, range_g) FROM passages WHERE passage_id % ?1 = ?2 "
    "ORDER BY passage_id";

using railcm::bench::die;
using railcm::bench::exec;
using railcm::bench::seconds_since;

sqlite3* open_db(const std::string& path, bool writable, const std::string& extension) {
  sqlite3* db = nullptr;
  const int flags = writable ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE : SQLITE_OPEN_READONLY;
  if (sqlite3_open_v2(path.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    die("cannot open " + path + ": " + (db ? sqlite3_errmsg(db) : "out of memory"));
  }
  if (!extension.empty()) {
    sqlite3_db_config(db, SQLITE_DBCONFIG_ENABLE_LOAD_EXTENSION, 1, nullptr);
    char* error = nullptr;
    if (sqlite3_load_extension(db, extension.c_str(), nullptr, &error) != SQLITE_OK) {
      const std::string message = error ? error : "unknown error";
      sqlite3_free(error);
      die("cannot load " + extension + ": " + message);
    }
  }
  return db;
}

// ---------------------------------------------------------------------------------------------
// make-db

int make_db(const std::string& path, int passages, uint64_t seed) {
  sqlite3* db = open_db(path, true, "");
  exec(db, "DROP TABLE IF EXISTS passages; DROP TABLE IF EXISTS truth;"
           "CREATE TABLE passages(passage_id INTEGER PRIMARY KEY, fs REAL, range_g REAL, accel BLOB);"
           "CREATE TABLE truth(passage_id INTEGER PRIMARY KEY, speed REAL, cabin_t0 REAL, cabin_t1 REAL,"
           " cabin_t_center REAL, clipped INTEGER, support TEXT, degradation REAL,"
           " power_car_leading INTEGER, samples INTEGER);"
           "BEGIN;");
  sqlite3_stmt* insert_passage = nullptr;
  sqlite3_stmt* insert_truth = nullptr;
  if (sqlite3_prepare_v2(db, "INSERT INTO passages VALUES (?1, ?2, ?3, ?4)", -1, &insert_passage, nullptr) != SQLITE_OK ||
      sqlite3_prepare_v2(db, "INSERT INTO truth VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)", -1, &insert_truth,
                         nullptr) != SQLITE_OK) {
    die(std::string("prepare: ") + sqlite3_errmsg(db));
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int clipped = 0, with_cabin = 0;
  for (int id = 1; id <= passages; ++id) {
    railcm::synth::PassageSpec spec;
    spec.train = "X2";
    spec.n_coaches = 5;
    spec.power_car_leading = unit(rng) < 0.5;
    spec.speed = (150.0 + 20.0 * unit(rng)) / 3.6;
    spec.speed_drift = 0.02 * (unit(rng) - 0.5);
    spec.support = unit(rng) < 0.5 ? "stiff" : "soft";
    spec.facing = unit(rng) < 0.5;
    spec.degradation = 0.1 + 0.6 * unit(rng);  // below the level that clips at 100 g
    spec.noise_rms = 0.05;
    spec.drift_amplitude = 0.05;
    spec.range_g = kRangeG;
    spec.fs = kFs;
    spec.seed = seed * 1000003ULL + static_cast<uint64_t>(id);
    railcm::bench::fit_record(spec, kRecordSeconds, 1.8 + 0.6 * unit(rng));  // exactly 8 s
    railcm::synth::Passage passage;
    if (auto s = railcm::synth::synthesize(spec, passage); !s.ok()) die("passage " + std::to_string(id) + ": " + s.message());
    if (passage.accel.size() != static_cast<size_t>(kRecordSeconds * kFs)) {
      die("passage " + std::to_string(id) + " has " + std::to_string(passage.accel.size()) + " samples, not 16000");
    }
    sqlite3_bind_int(insert_passage, 1, id);
    sqlite3_bind_double(insert_passage, 2, kFs);
    sqlite3_bind_double(insert_passage, 3, kRangeG);
    sqlite3_bind_blob(insert_passage, 4, passage.accel.data(), static_cast<int>(passage.accel.size() * 4), SQLITE_STATIC);
    if (sqlite3_step(insert_passage) != SQLITE_DONE) die(std::string("insert: ") + sqlite3_errmsg(db));
    sqlite3_reset(insert_passage);

    sqlite3_bind_int(insert_truth, 1, id);
    sqlite3_bind_double(insert_truth, 2, passage.mean_speed);
    if (passage.cabin_bogie >= 0) {
      const auto& b = passage.bogies[static_cast<size_t>(passage.cabin_bogie)];
      sqlite3_bind_double(insert_truth, 3, b.t0);
      sqlite3_bind_double(insert_truth, 4, b.t1);
      sqlite3_bind_double(insert_truth, 5, b.t_center);
      ++with_cabin;
    } else {
      for (int k = 3; k <= 5; ++k) sqlite3_bind_null(insert_truth, k);
    }
    sqlite3_bind_int(insert_truth, 6, passage.clipped ? 1 : 0);
    sqlite3_bind_text(insert_truth, 7, spec.support.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(insert_truth, 8, spec.degradation);
    sqlite3_bind_int(insert_truth, 9, spec.power_car_leading ? 1 : 0);
    sqlite3_bind_int(insert_truth, 10, static_cast<int>(passage.accel.size()));
    if (sqlite3_step(insert_truth) != SQLITE_DONE) die(std::string("insert: ") + sqlite3_errmsg(db));
    sqlite3_reset(insert_truth);
    clipped += passage.clipped ? 1 : 0;
  }
  sqlite3_finalize(insert_passage);
  sqlite3_finalize(insert_truth);
  exec(db, "COMMIT;");
  sqlite3_close(db);
  std::printf("{\"made\":%d,\"clipped\":%d,\"with_cabin\":%d,\"samples\":%d,\"fs\":%g}\n", passages, clipped,
              with_cabin, static_cast<int>(kRecordSeconds * kFs), kFs);
  return 0;
}

// ---------------------------------------------------------------------------------------------
// Timed passes

struct ChainRow {
  double speed = NAN, peak_u_raw = NAN, c_u = NAN, c_v = NAN, c_a = NAN;
  int saturated = -1;
  std::string cabin;  // JSON or empty for NULL
};

struct Results {
  std::map<int, std::string> metrics;  // passage_id -> cm_metrics JSON
  std::map<int, ChainRow> chain;
};

double column_or_nan(sqlite3_stmt* st, int i) {
  return sqlite3_column_type(st, i) == SQLITE_NULL ? NAN : sqlite3_column_double(st, i);
}

std::string column_text(sqlite3_stmt* st, int i) {
  const unsigned char* text = sqlite3_column_text(st, i);
  return text ? reinterpret_cast<const char*>(text) : "";
}

// One pass of a query over the passages with passage_id % modulus == residue; returns the rows seen.
int run_query(sqlite3* db, const char* sql, int modulus, int residue, bool chain, Results* results) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) die(std::string("prepare: ") + sqlite3_errmsg(db));
  sqlite3_bind_int(st, 1, modulus);
  sqlite3_bind_int(st, 2, residue);
  int rows = 0, rc;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    const int id = sqlite3_column_int(st, 0);
    ++rows;
    if (!results) continue;
    if (chain) {
      ChainRow row;
      row.speed = column_or_nan(st, 1);
      row.saturated = sqlite3_column_int(st, 2);
      row.cabin = column_text(st, 3);
      row.peak_u_raw = column_or_nan(st, 4);
      row.c_u = column_or_nan(st, 5);
      row.c_v = column_or_nan(st, 6);
      row.c_a = column_or_nan(st, 7);
      results->chain[id] = row;
    } else {
      results->metrics[id] = column_text(st, 1);
    }
  }
  if (rc != SQLITE_DONE) die(std::string("query failed: ") + sqlite3_errmsg(db));
  sqlite3_finalize(st);
  return rows;
}

struct Blob {
  int id;
  double fs, range_g;
  std::vector<float> samples;
};

std::vector<Blob> load_blobs(sqlite3* db, int limit) {
  std::vector<Blob> blobs;
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, "SELECT passage_id, fs, range_g, accel FROM passages ORDER BY passage_id LIMIT ?1", -1,
                         &st, nullptr) != SQLITE_OK) {
    die(std::string("prepare: ") + sqlite3_errmsg(db));
  }
  sqlite3_bind_int(st, 1, limit);
  while (sqlite3_step(st) == SQLITE_ROW) {
    Blob b{sqlite3_column_int(st, 0), sqlite3_column_double(st, 1), sqlite3_column_double(st, 2), {}};
    const int bytes = sqlite3_column_bytes(st, 3);
    b.samples.resize(static_cast<size_t>(bytes) / 4);
    std::memcpy(b.samples.data(), sqlite3_column_blob(st, 3), b.samples.size() * 4);
    blobs.push_back(std::move(b));
  }
  sqlite3_finalize(st);
  return blobs;
}

// The core chain without SQL, on blobs already in memory (decoding to double included).
int run_core(const std::vector<Blob>& blobs) {
  int ok = 0;
  for (const Blob& b : blobs) {
    const railcm::Vec accel = Eigen::Map<const Eigen::VectorXf>(b.samples.data(), static_cast<Eigen::Index>(b.samples.size())).cast<double>();
    railcm::PassageInput input;
    input.fs = b.fs;
    input.range_g = b.range_g;
    railcm::PassageMetrics m;
    if (railcm::compute_passage_metrics(accel, input, m).ok() && m.c_a) ++ok;
  }
  return ok;
}

// Where the time goes: the steps of compute_passage_metrics called one by one through the public
// core API, each timed, summed over the passages. "reconstruction" is reconstruct_motion whole
// (given the bogies); the rows under it re-run its parts (the split that gives the 125 Hz search
// copy, the two-rate integrations at the chosen cut-off) so that the f_hp optimisation on the
// copy is what remains.
std::map<std::string, double> run_stages(const std::vector<Blob>& blobs) {
  using clock = std::chrono::steady_clock;
  std::map<std::string, double> t;
  auto lap = [&](const char* name, clock::time_point& since) {
    const auto now = clock::now();
    t[name] += std::chrono::duration<double>(now - since).count();
    since = now;
  };
  for (const Blob& b : blobs) {
    const double fs = b.fs;
    auto since = clock::now();
    const auto start = since;
    const railcm::Vec accel =
        Eigen::Map<const Eigen::VectorXf>(b.samples.data(), static_cast<Eigen::Index>(b.samples.size())).cast<double>();
    lap("decode", since);
    bool saturated = false;
    railcm::is_saturated(accel, b.range_g, saturated);
    lap("saturation", since);
    railcm::DetectionSignal detection;
    if (!railcm::make_detection_signal(accel, fs, detection).ok()) continue;
    lap("detection copy (333 Hz)", since);
    railcm::SpeedEstimate estimate;
    if (!railcm::estimate_train_speed(detection, railcm::kX2AxleSpacing, estimate).ok()) continue;
    const double v = estimate.speed;
    lap("speed", since);
    std::vector<railcm::BogiePassage> bogies;
    if (!railcm::detect_bogies(detection, v, railcm::kX2AxleSpacing, bogies).ok()) continue;
    lap("bogie detection", since);
    railcm::MotionReconstruction motion;
    const bool reconstructed = railcm::reconstruct_motion(accel, fs, v, bogies, motion).ok();
    lap("reconstruction", since);
    const railcm::TrainLayout layout = railcm::recognise_x2(bogies, static_cast<double>(accel.size()) / fs, v);
    lap("train layout", since);
    if (layout.cabin_bogie < 0 || !reconstructed) continue;
    const auto& cabin = bogies[static_cast<size_t>(layout.cabin_bogie)];
    railcm::Vec low;
    // As compute_passage_metrics: the window and a margin of 50 time constants.
    const double margin = railcm::kMarginTimeConstants /
                              (2.0 * std::numbers::pi * railcm::kPeakLowpass * std::sin(std::numbers::pi / 8.0)) + 1.0 / fs;
    const auto n = static_cast<double>(accel.size());
    const auto s0 = static_cast<Eigen::Index>(std::clamp(std::ceil((cabin.t0 - margin) * fs), 0.0, n));
    const auto s1 = static_cast<Eigen::Index>(std::clamp(std::ceil((cabin.t1 + margin) * fs), 0.0, n));
    railcm::lowpass(accel.segment(s0, s1 - s0), fs, railcm::kPeakLowpass, 4, low);
    railcm::lowpass(motion.displacement.segment(s0, s1 - s0), fs, railcm::kPeakLowpass, 4, low);
    railcm::lowpass(motion.velocity.segment(s0, s1 - s0), fs, railcm::kPeakLowpass, 4, low);
    lap("peaks (3 low-passes)", since);
    railcm::Indicators c;
    railcm::indicators(accel, fs, v, railcm::kIndicatorLambdaLong, railcm::kIndicatorLambdaShort, cabin.t0, cabin.t1, c);
    lap("indicators", since);
    t["total"] += std::chrono::duration<double>(clock::now() - start).count();
    // Parts of the reconstruction, re-run.
    since = clock::now();
    railcm::TwoRateIntegrator two_rate;
    two_rate.prepare(accel, fs, 16, 4);
    lap("  search copy (low part)", since);
    railcm::Vec velocity;
    two_rate.integrate(motion.f_highpass, low, velocity);
    lap("  two-rate integrations", since);
  }
  t["  f_hp optimisation (rest)"] =
      t["reconstruction"] - t["  search copy (low part)"] - t["  two-rate integrations"];
  return t;
}

// Microseconds per call of the kernels the chain is made of, on the first passage (median of
// `repeats` calls): what bounds the ratio to numpy/SciPy, and what an optimisation would save.
std::map<std::string, double> run_kernels(const Blob& b, int repeats) {
  using clock = std::chrono::steady_clock;
  const railcm::Vec accel =
      Eigen::Map<const Eigen::VectorXf>(b.samples.data(), static_cast<Eigen::Index>(b.samples.size())).cast<double>();
  const double fs = b.fs;
  railcm::Vec smoothed, coarse, coarser, y;
  railcm::lowpass(accel, fs, 100.0, 4, smoothed);
  coarse.resize(smoothed.size() / 8);
  for (Eigen::Index i = 0; i < coarse.size(); ++i) coarse[i] = smoothed[8 * i];
  railcm::lowpass(accel, fs, 25.0, 4, smoothed);
  coarser.resize(smoothed.size() / 32);
  for (Eigen::Index i = 0; i < coarser.size(); ++i) coarser[i] = smoothed[32 * i];
  auto median_us = [&](auto&& f) {
    std::vector<double> t;
    for (int r = 0; r < repeats + 1; ++r) {
      const auto start = clock::now();
      f();
      if (r > 0) t.push_back(1e6 * std::chrono::duration<double>(clock::now() - start).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  auto grid = [&](const railcm::Vec& x, double rate) {
    const double lo = std::log(0.1), hi = std::log(2.0);
    for (int k = 0; k < 10; ++k) railcm::integrate_fd(x, rate, 2, std::exp(lo + k * (hi - lo) / 9), 4, y);
  };
  std::map<std::string, double> t;
  t["bandpass 16000 samples, 44-222 Hz"] = median_us([&] { railcm::bandpass(accel, fs, 44.4, 222.2, 4, y); });
  t["integrate_fd 16000 at 2 kHz, f_hp 0.75 Hz"] = median_us([&] { railcm::integrate_fd(accel, fs, 2, 0.75, 4, y); });
  t["integrate_fd 16000 at 2 kHz, f_hp 22 Hz"] = median_us([&] { railcm::integrate_fd(accel, fs, 2, 22.0, 4, y); });
  t["integrate_fd 2000 at 250 Hz, f_hp 0.1 Hz"] = median_us([&] { railcm::integrate_fd(coarse, 250.0, 2, 0.1, 4, y); });
  t["integrate_fd 2000 at 250 Hz, f_hp 1 Hz"] = median_us([&] { railcm::integrate_fd(coarse, 250.0, 2, 1.0, 4, y); });
  t["grid of 10 f_hp, 2000 at 250 Hz"] = median_us([&] { grid(coarse, 250.0); });
  t["grid of 10 f_hp, 500 at 62.5 Hz"] = median_us([&] { grid(coarser, 62.5); });
  railcm::ComplexVec spectrum;
  const railcm::Vec long_signal = railcm::Vec::Random(65536);
  t["rfft + irfft, 65536"] = median_us([&] {
    railcm::rfft(long_signal, spectrum);
    railcm::irfft(spectrum, 65536, y);
  });
  double sink = 0;
  t["highpass gain, 32769 bins (tan)"] = median_us([&] {
    for (int k = 1; k <= 32768; ++k) sink += railcm::butter_highpass_power_gain(k * fs / 65536, fs, 22.0, 4);
  });
  if (sink == 42) std::printf(" ");
  return t;
}

std::string json_double(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

void print_timing(const char* mode, int passages, double seconds, const std::string& extra = "") {
  std::printf("{\"mode\":\"%s\",\"passages\":%d,\"seconds\":%.9f%s}\n", mode, passages, seconds, extra.c_str());
  std::fflush(stdout);
}

int serve(const std::string& path, const std::string& extension) {
  sqlite3* db = open_db(path, false, extension);
  sqlite3* second = open_db(path, false, extension);
  const std::vector<Blob> blobs = load_blobs(db, 1 << 30);
  if (blobs.empty()) die(path + " holds no passages");
  Results results;
  std::string command;
  while (std::getline(std::cin, command)) {
    if (command == "metrics") {
      results.metrics.clear();
      const auto start = std::chrono::steady_clock::now();
      const int n = run_query(db, kMetricsSql, 1, 0, false, &results);
      print_timing("metrics", n, seconds_since(start));
    } else if (command == "chain") {
      results.chain.clear();
      const auto start = std::chrono::steady_clock::now();
      const int n = run_query(db, kChainSql, 1, 0, true, &results);
      print_timing("chain", n, seconds_since(start));
    } else if (command == "core") {
      const auto start = std::chrono::steady_clock::now();
      const int ok = run_core(blobs);
      print_timing("core", static_cast<int>(blobs.size()), seconds_since(start), ",\"with_indicators\":" + std::to_string(ok));
    } else if (command == "metrics2") {
      int rows[2] = {0, 0};
      double busy[2] = {0, 0};
      const auto start = std::chrono::steady_clock::now();
      std::thread other([&] {
        const auto t = std::chrono::steady_clock::now();
        rows[1] = run_query(second, kMetricsSql, 2, 1, false, nullptr);
        busy[1] = seconds_since(t);
      });
      {
        const auto t = std::chrono::steady_clock::now();
        rows[0] = run_query(db, kMetricsSql, 2, 0, false, nullptr);
        busy[0] = seconds_since(t);
      }
      other.join();
      print_timing("metrics2", rows[0] + rows[1], seconds_since(start),
                   ",\"thread_seconds\":[" + json_double(busy[0]) + "," + json_double(busy[1]) + "]");
    } else if (command == "stages") {
      const std::map<std::string, double> t = run_stages(blobs);
      std::string extra = ",\"stages\":{";
      for (const auto& [name, seconds] : t) extra += (extra.back() == '{' ? "\"" : ",\"") + name + "\":" + json_double(seconds);
      print_timing("stages", static_cast<int>(blobs.size()), t.count("total") ? t.at("total") : 0.0, extra + "}");
    } else if (command == "kernels") {
      const std::map<std::string, double> t = run_kernels(blobs.front(), 20);
      std::string extra = ",\"kernels\":{";
      for (const auto& [name, us] : t) extra += (extra.back() == '{' ? "\"" : ",\"") + name + "\":" + json_double(us);
      print_timing("kernels", 1, 0.0, extra + "}");
    } else if (command == "dump") {
      for (const auto& [id, json] : results.metrics) {
        std::printf("{\"result\":\"metrics\",\"passage_id\":%d,\"value\":%s}\n", id, json.empty() ? "null" : json.c_str());
      }
      for (const auto& [id, r] : results.chain) {
        std::printf("{\"result\":\"chain\",\"passage_id\":%d,\"speed\":%s,\"saturated\":%d,\"cabin\":%s,"
                    "\"peak_u_raw\":%s,\"c_u\":%s,\"c_v\":%s,\"c_a\":%s}\n",
                    id, json_double(r.speed).c_str(), r.saturated, r.cabin.empty() ? "null" : r.cabin.c_str(),
                    json_double(r.peak_u_raw).c_str(), json_double(r.c_u).c_str(), json_double(r.c_v).c_str(),
                    json_double(r.c_a).c_str());
      }
      std::printf("{\"done\":1}\n");
      std::fflush(stdout);
    } else if (command == "quit") {
      break;
    } else if (!command.empty()) {
      std::printf("{\"error\":\"unknown command %s\"}\n", command.c_str());
      std::fflush(stdout);
    }
  }
  sqlite3_close(second);
  sqlite3_close(db);
  return 0;
}

// A separate function so that callgrind can collect only the second, warm pass:
//   valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*profiled_pass*' ...
__attribute__((noinline)) int profiled_pass(sqlite3* db, const std::string& sql, bool chain,
                                            const std::vector<Blob>* blobs) {
  volatile int n = blobs ? run_core(*blobs) : run_query(db, sql.c_str(), 1, 0, chain, nullptr);
  return n;  // through a volatile, so that the calls above are not tail calls (callgrind toggles on return)
}

// Two passes over the first `limit` passages: a cold one (FFTW plans, scratch buffers), then a
// warm one through profiled_pass.
int once(const std::string& path, const std::string& extension, const std::string& mode, int limit) {
  sqlite3* db = open_db(path, false, extension);
  std::vector<Blob> blobs;
  std::string sql;
  if (mode == "core") {
    blobs = load_blobs(db, limit);
  } else if (mode == "metrics" || mode == "chain") {
    exec(db, ("CREATE TEMP VIEW first_passages AS SELECT * FROM passages ORDER BY passage_id LIMIT " +
              std::to_string(limit)).c_str());
    sql = mode == "metrics" ? kMetricsSql : kChainSql;
    const std::string from = "FROM passages";
    sql.replace(sql.find(from), from.size(), "FROM first_passages");
  } else {
    die("once: mode must be metrics, chain or core");
  }
  const bool chain = mode == "chain";
  const std::vector<Blob>* core = mode == "core" ? &blobs : nullptr;
  for (const char* pass : {"cold", "warm"}) {
    const auto start = std::chrono::steady_clock::now();
    const int n = std::string(pass) == "cold" ? (core ? run_core(blobs) : run_query(db, sql.c_str(), 1, 0, chain, nullptr))
                                              : profiled_pass(db, sql, chain, core);
    const int rows = core ? static_cast<int>(blobs.size()) : n;
    print_timing((mode + "_" + pass).c_str(), rows, seconds_since(start));
  }
  sqlite3_close(db);
  return 0;
}

int usage() {
  std::fprintf(stderr,
               "usage: bench_passage_chain make-db DB --passages N --seed S\n"
               "       bench_passage_chain serve DB EXTENSION   (commands on stdin: metrics chain core metrics2 dump quit)\n"
               "       bench_passage_chain once DB EXTENSION [metrics|chain|core] [LIMIT]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() >= 2 && args[0] == "make-db") {
    int passages = 200;
    uint64_t seed = 1;
    for (size_t i = 2; i + 1 < args.size(); i += 2) {
      if (args[i] == "--passages") passages = std::atoi(args[i + 1].c_str());
      else if (args[i] == "--seed") seed = std::strtoull(args[i + 1].c_str(), nullptr, 10);
      else return usage();
    }
    if (passages < 1) return usage();
    return make_db(args[1], passages, seed);
  }
  if (args.size() == 3 && args[0] == "serve") return serve(args[1], args[2]);
  if (args.size() >= 3 && args[0] == "once") {
    return once(args[1], args[2], args.size() > 3 ? args[3] : "metrics", args.size() > 4 ? std::atoi(args[4].c_str()) : 1 << 30);
  }
  return usage();
}
