// cm_retention([options_json]): drops the recordings that the retention policies
// (retention_policies, migration 12) no longer keep, and gives their space back. A dropped
// passage keeps its row, metrics, rollups and alert evidence: accel becomes NULL and
// recording_state 'dropped'. Per crossing the policy is its own row, else the row for all
// (crossing_id NULL); without either nothing of that crossing is dropped. A recording is kept
// when any of these holds:
//   - it is younger than keep_days, counted back from `now`;
//   - it has no metrics of the current method yet (it is still to be computed);
//   - keep_alert_evidence and it lies inside an alert episode of its crossing (from the
//     episode's window start to its close, or to `now` while open);
//   - it is one of the keep_closest_per_month comparable passages (X2 cabin-car bogie measured,
//     unsaturated, within ±5 % of the line speed) closest to the line speed in its crossing and
//     calendar month (UTC), the paper's selection;
//   - it lies within keep_around_interventions_days of an intervention of its crossing.
// Options (JSON object): dry_run (true: count, change nothing), now (Unix s, default the
// current time), keep_days (a one-off keep_days for every crossing; the policies' other rules
// still apply, their defaults where a crossing has no policy), batch_size (recordings dropped
// per transaction, default 500). Each batch is one transaction: a kill loses nothing committed
// and a rerun finishes the job. Afterwards, on a database with auto_vacuum = INCREMENTAL, the
// freed pages go back to the file system (PRAGMA incremental_vacuum). Returns a JSON summary:
// dropped, kept (recordings still stored), dry_run, freed_pages, vacuum ('incremental', or
// 'needed': the database must be vacuumed once with auto_vacuum = INCREMENTAL first).
// SQLITE_DIRECTONLY; refuses inside an open transaction or a statement that writes.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "core/format.hpp"
#include "core/io/options.hpp"
#include "core/recording_limits.hpp"
#include "core/version.hpp"
#include "ext/functions.hpp"
#include "ext/passage_sql.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr double kDay = 86400.0;
constexpr long long kDefaultBatch = 500;

struct RetentionOptions {
  bool dry_run = false;
  double now = 0;
  bool one_off_keep_days = false;
  double keep_days = 0;
  long long batch = kDefaultBatch;
};

// The options, in the one options layer (core/io/options.hpp).
std::span<const OptionSpec> retention_option_specs() {
  static const std::vector<OptionSpec> specs = {
      {"dry_run", OptionType::kBool, false, "count what would be dropped, change nothing"},
      {"now", OptionType::kNumber, NoValue{}, "the instant keep_days counts back from (default: the current time)",
       kMinStartTime, kMaxStartTime, "s"},
      {"keep_days", OptionType::kNumber, NoValue{}, "a one-off keep_days for every crossing", 0, 1e6, "days"},
      {"batch_size", OptionType::kInteger, static_cast<double>(kDefaultBatch), "recordings dropped per transaction",
       1, 100000},
  };
  return specs;
}

RetentionOptions parse_options(const Call& call) {
  RetentionOptions o;
  o.now = static_cast<double>(std::chrono::duration_cast<std::chrono::seconds>(
                                  std::chrono::system_clock::now().time_since_epoch()).count());
  if (!call.has(0)) return o;
  Options options;
  const Status s = railcm::parse_options(call.text(0, "options_json"), retention_option_specs(), options);
  if (!s.ok()) call.fail_arg(0, "options_json", s.message());
  o.dry_run = options.boolean("dry_run");
  if (options.given("now")) o.now = options.number("now");
  o.one_off_keep_days = options.given("keep_days");
  if (o.one_off_keep_days) o.keep_days = options.number("keep_days");
  o.batch = options.integer("batch_size");
  return o;
}

// The recordings to drop, in passage order: those of every crossing with a policy (or the
// one-off keep_days) that none of the policy's rules keeps.
std::vector<long long> recordings_to_drop(const Call& call, sqlite3* db, const RetentionOptions& o) {
  // One row per crossing: its policy's rules (its own row, else the row for all, else the
  // defaults when only the one-off keep_days applies); crossings with no rule drop nothing.
  const std::string policies =
      "WITH policy AS ("
      " SELECT c.crossing_id,"
      "  CASE WHEN ?3 THEN ?4 ELSE coalesce(own.keep_days, base.keep_days) END AS keep_days,"
      "  coalesce(own.keep_alert_evidence, base.keep_alert_evidence, 1) AS evidence,"
      "  coalesce(own.keep_closest_per_month, base.keep_closest_per_month, 20) AS closest,"
      "  coalesce(own.keep_around_interventions_days, base.keep_around_interventions_days, 7) AS around"
      " FROM crossings AS c"
      " LEFT JOIN retention_policies AS own ON own.crossing_id = c.crossing_id"
      " LEFT JOIN (SELECT * FROM retention_policies WHERE crossing_id IS NULL ORDER BY policy_id LIMIT 1) AS base"
      " WHERE ?3 OR own.policy_id IS NOT NULL OR base.policy_id IS NOT NULL),"
      // The comparable X2 passages ranked by closeness to the X2 reference speed (the line speed
      // unless the crossing names another), per sensor and month.
      " reference AS (SELECT c.crossing_id, " + reference_speed_sql("c.crossing_id", "'X2'") + " AS speed"
      "  FROM crossings AS c),"
      " ranked AS ("
      " SELECT p.passage_id, row_number() OVER (PARTITION BY p.crossing_id, p.sensor_id,"
      "   strftime('%Y-%m', p.t_start, 'unixepoch') ORDER BY abs(m.speed - c.speed), p.passage_id) AS closeness"
      " FROM passages AS p JOIN passage_metrics AS m USING (passage_id) JOIN reference AS c USING (crossing_id)"
      " WHERE m.saturated = 0 AND m.train_type = 'X2' AND m.c_v IS NOT NULL AND c.speed > 0"
      "   AND abs(m.speed / c.speed - 1) <= 0.05)"
      " SELECT p.passage_id FROM passages AS p"
      " JOIN policy AS r USING (crossing_id)"
      " JOIN passage_metrics AS m USING (passage_id)"
      " LEFT JOIN ranked AS k USING (passage_id)"
      " WHERE p.accel IS NOT NULL AND r.keep_days IS NOT NULL AND m.method_version >= ?2"
      "   AND p.t_start < ?1 - r.keep_days * 86400"
      "   AND NOT (r.evidence AND EXISTS (SELECT 1 FROM alerts AS a WHERE a.crossing_id = p.crossing_id"
      "        AND p.t_start >= a.window_start AND p.t_start <= coalesce(a.closed_at, ?1)))"
      "   AND NOT (k.closeness IS NOT NULL AND k.closeness <= r.closest)"
      "   AND NOT EXISTS (SELECT 1 FROM maintenance_log AS ml WHERE ml.crossing_id = p.crossing_id"
      "        AND abs(ml.t - p.t_start) <= r.around * 86400)"
      " ORDER BY p.passage_id";
  Statement q(call, db, policies);
  sqlite3_bind_double(q.get(), 1, o.now);
  sqlite3_bind_int(q.get(), 2, kMethodVersion);
  sqlite3_bind_int(q.get(), 3, o.one_off_keep_days ? 1 : 0);
  sqlite3_bind_double(q.get(), 4, o.keep_days);
  std::vector<long long> ids;
  while (q.step()) ids.push_back(sqlite3_column_int64(q.get(), 0));
  return ids;
}

// Drops the recordings in batches, each one transaction; returns how many were dropped.
long long drop_recordings(const Call& call, sqlite3* db, const std::vector<long long>& ids, long long batch) {
  const bool terminal = isatty(STDERR_FILENO);
  Statement drop(call, db,
                 "UPDATE passages SET accel = NULL, recording_state = 'dropped' WHERE passage_id = ?1 "
                 "AND accel IS NOT NULL");
  long long dropped = 0;
  for (size_t first = 0; first < ids.size(); first += static_cast<size_t>(batch)) {
    if (interrupted(db)) {
      call.fail("interrupted after " + std::to_string(dropped) + " of " + std::to_string(ids.size()) +
                    " recordings dropped; those are committed, and the next call finishes the job",
                SQLITE_INTERRUPT);
    }
    Transaction txn(call, db);
    long long in_batch = 0;
    const size_t last = std::min(ids.size(), first + static_cast<size_t>(batch));
    for (size_t k = first; k < last; ++k) {
      drop.reset();
      sqlite3_bind_int64(drop.get(), 1, ids[k]);
      drop.step();
      in_batch += sqlite3_changes(db);
    }
    txn.commit();
    dropped += in_batch;  // counted once committed
    if (terminal) {
      std::fprintf(stderr, "\rcm_retention: %zu/%zu recordings dropped   ", last, ids.size());
      std::fflush(stderr);
    }
  }
  if (terminal && !ids.empty()) std::fputc('\n', stderr);
  return dropped;
}

void cm_retention(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  const RetentionOptions o = parse_options(call);
  require_autocommit(call, db);
  const UntrustedSchema untrusted(db);
  const MinimumBusyTimeout busy_wait(call, db);
  const std::vector<long long> ids = recordings_to_drop(call, db, o);
  const long long dropped = o.dry_run ? 0 : drop_recordings(call, db, ids, o.batch);
  const FreedPages freed = give_back_free_pages(call, db, o.dry_run);
  const long long stored = query_int(call, db, "SELECT count(*) FROM passages WHERE accel IS NOT NULL");
  const long long kept = o.dry_run ? stored - static_cast<long long>(ids.size()) : stored;
  call.result_text("{\"dropped\":" + std::to_string(o.dry_run ? static_cast<long long>(ids.size()) : dropped) +
                   ",\"kept\":" + std::to_string(kept) + ",\"dry_run\":" + (o.dry_run ? "true" : "false") +
                   "," + freed.json() + "}");
}

}  // namespace

const std::vector<ScalarFunction>& retention_functions() {
  static const std::vector<ScalarFunction> table = {
      {"cm_retention", guarded<cm_retention>, 0, 1, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
