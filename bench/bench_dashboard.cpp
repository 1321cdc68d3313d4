// bench_dashboard: the time of the named dashboard queries (issue 3) on a large database made
// directly with SQL (no signals): N crossings (default 100) with Y years (default 10) of daily
// rollups each, plus one year of passages with their metrics for each crossing (default 100 a
// day: 3.65 million passages, empty acceleration BLOBs).
//   bench_dashboard --extension build/railcm.so [--db PATH] [--crossings N] [--years Y]
//                   [--per-day P] [--rounds R] [--reuse]
// --reuse times an existing database made by an earlier run with the same sizes. Prints, per
// query, the median, min and max of R runs (each prepares the statement and steps every row),
// the row count and the ratio to the 50 ms target, then the query plans. Asserts nothing.
#include <sqlite3.h>

#include "bench/bench_support.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace {

using railcm::bench::die;
using railcm::bench::exec;
using railcm::bench::load_average;
using railcm::bench::seconds_since;

// Runs sql to the end; returns the row count.
long long run(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) die(std::string("prepare: ") + sqlite3_errmsg(db));
  long long rows = 0;
  int rc;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) ++rows;
  if (rc != SQLITE_DONE) die(std::string("step: ") + sqlite3_errmsg(db));
  sqlite3_finalize(st);
  return rows;
}

void print_plan(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, ("EXPLAIN QUERY PLAN " + sql).c_str(), -1, &st, nullptr) != SQLITE_OK) return;
  while (sqlite3_step(st) == SQLITE_ROW) {
    std::printf("    %s\n", reinterpret_cast<const char*>(sqlite3_column_text(st, 3)));
  }
  sqlite3_finalize(st);
}

void make(sqlite3* db, int crossings, int years, int per_day) {
  const auto start = std::chrono::steady_clock::now();
  exec(db, "PRAGMA journal_mode = WAL; PRAGMA foreign_keys = ON; SELECT railcm_migrate();");
  exec(db, "PRAGMA synchronous = OFF; BEGIN;");
  // Crossings C000..C099: designs and line speeds as the fixtures mix them.
  exec(db, "WITH RECURSIVE k(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM k WHERE i + 1 < " + std::to_string(crossings) +
               ") INSERT INTO crossings (crossing_id, location, name, design, direction, radius, installed_year, "
               "sensor_range_g, fs, sensor_offset, line_speed) SELECT printf('C%03d', i), 'bench', printf('C%03d', i), "
               "CASE i % 3 WHEN 0 THEN 'EV-60E' ELSE 'UIC60' END, CASE i % 2 WHEN 0 THEN 'facing' ELSE 'trailing' END, "
               "1200, 2010 + i % 10, CASE i % 4 WHEN 0 THEN 100 ELSE 50 END, 2000, 0.5, "
               "CASE i % 3 WHEN 0 THEN 44.4444 WHEN 1 THEN 52.7778 ELSE 36.1111 END FROM k");
  // The last day is 2025-12-31; the rollups go back `years` years, the passages one year.
  const long long last_day = 1767139200;  // 2025-12-31T00:00:00Z
  const long long days = 365LL * years;
  exec(db, "WITH RECURSIVE d(k) AS (SELECT 0 UNION ALL SELECT k + 1 FROM d WHERE k + 1 < " + std::to_string(days) +
               ") INSERT INTO crossing_daily (crossing_id, sensor_id, train_type, day, passages, saturated, comparable, "
               "speed_mean, c_u_mean, c_u_median, c_u_p95, c_v_mean, c_v_median, c_v_p95, c_a_mean, c_a_median, c_a_p95, "
               "peak_u_mean) "
               "SELECT c.crossing_id, c.primary_sensor_id, 'X2', " + std::to_string(last_day) + " - k * 86400, " +
               std::to_string(per_day) +
               ", abs(random()) % 3, " + std::to_string(per_day * 6 / 10) +
               ", c.line_speed, 2e-5, 2e-5, 3e-5, 0.01 + (abs(random()) % 1000) * 1e-5, 0.01 + (abs(random()) % 1000) * 1e-5, "
               "0.02, 6, 6, 9, 8e-4 FROM crossings AS c, d ORDER BY c.crossing_id, k DESC");
  // One year of passages per crossing, evenly spread, with their metrics.
  const long long n = 365LL * per_day;
  exec(db, "WITH RECURSIVE k(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM k WHERE i + 1 < " + std::to_string(n) +
               ") INSERT INTO passages (crossing_id, sensor_id, t_start, fs, train_type, accel) "
               "SELECT c.crossing_id, c.primary_sensor_id, " + std::to_string(last_day + 86400 - 365 * 86400) + " + i * " +
               std::to_string(86400.0 / per_day) + " + (abs(random()) % 1000) * 1e-3, 2000, 'X2', x'' "
               "FROM crossings AS c, k ORDER BY c.crossing_id, i");
  exec(db, "INSERT INTO passage_metrics (passage_id, method_version, train_type, flags, saturated, speed, t0, t1, "
           "peak_u, peak_v, peak_a, c_u, c_v, c_a) "
           "SELECT p.passage_id, 1, CASE WHEN abs(random()) % 10 = 0 THEN 'other' ELSE 'X2' END, 0, "
           "abs(random()) % 50 = 0, c.line_speed * (0.9 + (abs(random()) % 2000) * 1e-4), 3.1, 3.4, "
           "8e-4, 0.02, 40, 2e-5, 0.005 + (abs(random()) % 1000) * 2e-5, 6 "
           "FROM passages AS p JOIN crossings AS c USING (crossing_id)");
  // A few interventions and alerts, as a real database has.
  exec(db, "INSERT INTO maintenance_log (crossing_id, t, kind) SELECT crossing_id, " + std::to_string(last_day) +
               " - (abs(random()) % 3000) * 86400, 'grinding' FROM crossings");
  exec(db, "INSERT OR IGNORE INTO alert_rules (rule_id, name, kind, metric, threshold) "
           "VALUES (1, 'C_v up 50 % on its baseline', 'baseline', 'c_v', 1.5)");
  exec(db, "INSERT INTO alerts (rule_id, crossing_id, severity, opened_at, value, threshold, passages, closed_at) "
           "SELECT 1, crossing_id, 'warning', " + std::to_string(last_day) + " - 40 * 86400, 1.6, 1.5, 40, "
           "CASE WHEN rowid % 5 = 0 THEN NULL ELSE " + std::to_string(last_day) + " - 10 * 86400 END FROM crossings");
  exec(db, "COMMIT; PRAGMA synchronous = FULL;");
  std::printf("made in %.1f s\n", seconds_since(start));
}

}  // namespace

int main(int argc, char** argv) {
  std::string extension, path = "/tmp/railcm-bench-dashboard.db";
  int crossings = 100, years = 10, per_day = 100, rounds = 20;
  bool reuse = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) die("missing value after " + arg);
      return argv[++i];
    };
    if (arg == "--extension") extension = value();
    else if (arg == "--db") path = value();
    else if (arg == "--crossings") crossings = std::atoi(value().c_str());
    else if (arg == "--years") years = std::atoi(value().c_str());
    else if (arg == "--per-day") per_day = std::atoi(value().c_str());
    else if (arg == "--rounds") rounds = std::atoi(value().c_str());
    else if (arg == "--reuse") reuse = true;
    else die("unknown option " + arg);
  }
  if (extension.empty() || crossings < 1 || years < 1 || per_day < 1 || rounds < 1) {
    die("usage: bench_dashboard --extension build/railcm.so [--db PATH] [--crossings N] [--years Y] [--per-day P] "
        "[--rounds R] [--reuse]");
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
  std::printf("bench_dashboard: %d crossings, %d years of daily rollups, %d passages a day for one year each; "
              "SQLite %s; load average %s\n", crossings, years, per_day, sqlite3_libversion(), load_average().c_str());
  if (!reuse) make(db, crossings, years, per_day);
  exec(db, "SELECT railcm_migrate()");  // brings an older --reuse database (and its views) up to date
  std::printf("rows: crossing_daily %lld, passages %lld, passage_metrics %lld\n",
              static_cast<long long>(run(db, "SELECT 1 FROM crossing_daily")),
              static_cast<long long>(run(db, "SELECT 1 FROM passages")),
              static_cast<long long>(run(db, "SELECT 1 FROM passage_metrics")));
  sqlite3_close(db);
  // The dashboards read without the extension (Grafana's plugin cannot load one).
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) die("cannot reopen " + path);
  const std::string one = "C042";
  const std::string year_ago = "(SELECT max(day) - 364 * 86400 FROM crossing_daily WHERE crossing_id = '" + one + "')";
  const std::vector<std::pair<std::string, std::string>> queries = {
      {"latest state of all crossings", "SELECT * FROM v_crossing_latest"},
      {"one crossing's daily series over a year",
       "SELECT * FROM v_crossing_daily WHERE crossing_id = '" + one + "' AND time >= " + year_ago + " ORDER BY time"},
      {"the ranking", "SELECT * FROM v_crossing_ranking"},
      {"the 20 closest to the line speed, one crossing",
       "SELECT * FROM v_closest_passages WHERE crossing_id = '" + one + "' ORDER BY closeness"},
  };
  std::printf("\n%-48s %10s %10s %10s %7s %9s\n", "query", "median ms", "min ms", "max ms", "rows", "/ 50 ms");
  for (const auto& [name, sql] : queries) {
    run(db, sql);  // warm the page cache
    std::vector<double> ms;
    long long rows = 0;
    for (int r = 0; r < rounds; ++r) {
      const auto start = std::chrono::steady_clock::now();
      rows = run(db, sql);
      ms.push_back(1e3 * seconds_since(start));
    }
    std::sort(ms.begin(), ms.end());
    const double median = ms[ms.size() / 2];
    std::printf("%-48s %10.2f %10.2f %10.2f %7lld %9.2f\n", name.c_str(), median, ms.front(), ms.back(), rows, median / 50.0);
  }
  std::printf("\nquery plans:\n");
  for (const auto& [name, sql] : queries) {
    std::printf("  %s: %s\n", name.c_str(), sql.c_str());
    print_plan(db, sql);
  }
  std::printf("load average after: %s\n", load_average().c_str());
  sqlite3_close(db);
  return 0;
}
