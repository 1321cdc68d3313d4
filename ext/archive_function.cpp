// cm_archive(options_json) moves recordings into an archive database; cm_restore(options_json)
// brings them back. The archive is a database file ATTACHed under a schema name, given as the
// option "archive"; it holds archive_info (its archive_id) and recordings (passage_id,
// crossing_id, sensor_id, t_start, fs, accel: a copy of each passage's identity and recording,
// readable on its own). The main database keeps every passage row, metric, rollup and alert;
// an archived passage's accel is NULL (recording_state 'dropped') and archived_recordings
// (migration 18) names its archive, size and checksum.
// A commit across attached WAL databases is not atomic, so each batch is two transactions in an
// order that a kill anywhere leaves whole: cm_archive copies into the archive and commits it,
// then, in the main database, drops each recording whose copy in the archive is byte for byte
// the same; cm_restore writes the archive's copy back into the main database only when its size
// and checksum are those recorded (the copy stays in the archive). Between the two, a recording
// is in both files; a rerun finishes the job.
// Options (JSON object): archive (schema name, required), from / to (Unix s: passages with
// from <= t_start < to; default all), crossing_id (default all), batch_size (default 200),
// dry_run (count, change nothing). Returns a JSON summary: cm_archive: archived, bytes, dry_run,
// freed_pages, vacuum; cm_restore: restored, mismatched (left archived: the archive's copy is
// not what was archived), missing (not in this archive file), dry_run. SQLITE_DIRECTONLY;
// refuses inside an open transaction or a statement that writes.
#include <unistd.h>

#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "core/io/options.hpp"
#include "core/recording_limits.hpp"
#include "ext/functions.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr long long kDefaultBatch = 200;

std::span<const OptionSpec> archive_option_specs() {
  static const std::vector<OptionSpec> specs = {
      {"archive", OptionType::kText, NoValue{}, "the schema name the archive database is attached under"},
      {"from", OptionType::kNumber, NoValue{}, "the first t_start moved", kMinStartTime, kMaxStartTime, "s"},
      {"to", OptionType::kNumber, NoValue{}, "the t_start from which on nothing is moved", kMinStartTime,
       kMaxStartTime, "s"},
      {"crossing_id", OptionType::kText, NoValue{}, "only this crossing's passages"},
      {"batch_size", OptionType::kInteger, static_cast<double>(kDefaultBatch), "recordings per transaction", 1,
       100000},
      {"dry_run", OptionType::kBool, false, "count what would be moved, change nothing"},
  };
  return specs;
}

struct ArchiveOptions {
  std::string schema;  // quoted for SQL
  double from = kMinStartTime, to = kMaxStartTime;
  std::string crossing;
  bool by_crossing = false, dry_run = false;
  long long batch = kDefaultBatch;
};

std::string quoted_identifier(const std::string& name) {
  std::string q = "\"";
  for (char c : name) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

ArchiveOptions parse_archive_options(const Call& call, sqlite3* db) {
  Options options;
  const Status s = parse_options(call.text(0, "options_json"), archive_option_specs(), options);
  if (!s.ok()) call.fail_arg(0, "options_json", s.message());
  if (!options.given("archive")) call.fail_arg(0, "options_json", "names no archive (the attached schema's name)");
  ArchiveOptions o;
  const std::string name = options.text("archive");
  if (name == "main" || name == "temp" || sqlite3_db_filename(db, name.c_str()) == nullptr) {
    call.fail_arg(0, "options_json",
                  "archive = '" + name + "' is not an attached database (ATTACH 'file.db' AS " + name + " first)");
  }
  o.schema = quoted_identifier(name);
  if (options.given("from")) o.from = options.number("from");
  if (options.given("to")) o.to = options.number("to");
  o.by_crossing = options.given("crossing_id");
  if (o.by_crossing) o.crossing = options.text("crossing_id");
  o.batch = options.integer("batch_size");
  o.dry_run = options.boolean("dry_run");
  return o;
}

// FNV-1a, 64 bits, as the signed integer SQLite stores.
long long checksum(const void* data, size_t bytes) {
  uint64_t h = 0xcbf29ce484222325ull;
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return static_cast<long long>(h);
}

// The archive's tables (made on first use) and its archive_id.
std::string archive_id(const Call& call, sqlite3* db, const ArchiveOptions& o) {
  const std::string s = o.schema;
  exec_or_fail(call, db,
               ("CREATE TABLE IF NOT EXISTS " + s + ".archive_info (archive_id TEXT NOT NULL);"
                "CREATE TABLE IF NOT EXISTS " + s + ".recordings (passage_id INTEGER PRIMARY KEY, "
                "crossing_id TEXT NOT NULL, sensor_id TEXT, t_start REAL NOT NULL, fs REAL NOT NULL, accel BLOB NOT NULL);"
                "INSERT INTO " + s + ".archive_info SELECT lower(hex(randomblob(16))) "
                "WHERE NOT EXISTS (SELECT 1 FROM " + s + ".archive_info)")
                   .c_str(),
               "making the archive's tables");
  Statement q(call, db, "SELECT archive_id FROM " + s + ".archive_info LIMIT 1");
  if (!q.step() || sqlite3_column_type(q.get(), 0) != SQLITE_TEXT) call.fail("the archive has no archive_id");
  return reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0));
}

void bind_range(sqlite3_stmt* st, const ArchiveOptions& o) {
  sqlite3_bind_double(st, 2, o.from);
  sqlite3_bind_double(st, 3, o.to);
  sqlite3_bind_int(st, 4, o.by_crossing ? 1 : 0);
  sqlite3_bind_text(st, 5, o.crossing.c_str(), -1, SQLITE_TRANSIENT);
}

void progress(const char* function, long long done, bool terminal) {
  if (!terminal) return;
  std::fprintf(stderr, "\r%s: %lld recordings   ", function, done);
  std::fflush(stderr);
}

void check_interrupt(const Call& call, sqlite3* db, long long done, const char* what) {
  if (interrupted(db)) {
    call.fail("interrupted after " + std::to_string(done) + " recordings " + what +
                  "; those are committed, and the next call finishes the job",
              SQLITE_INTERRUPT);
  }
}

// One batch of cm_archive: the copy committed in the archive, then the drop in the main file.
// Returns the recordings dropped; `last` becomes the last passage of the batch (unchanged when
// none is left).
long long archive_batch(const Call& call, sqlite3* db, const ArchiveOptions& o, const std::string& id,
                        long long& last, long long& bytes) {
  const std::string range =
      " FROM passages WHERE passage_id > ?1 AND accel IS NOT NULL AND t_start >= ?2 AND t_start < ?3"
      " AND (?4 = 0 OR crossing_id = ?5) ORDER BY passage_id LIMIT ?6";
  std::vector<long long> ids;
  {
    Transaction copy(call, db);
    Statement pick(call, db, "SELECT passage_id" + range);
    sqlite3_bind_int64(pick.get(), 1, last);
    bind_range(pick.get(), o);
    sqlite3_bind_int64(pick.get(), 6, o.batch);
    while (pick.step()) ids.push_back(sqlite3_column_int64(pick.get(), 0));
    if (ids.empty()) return 0;
    if (o.dry_run) {
      last = ids.back();
      return static_cast<long long>(ids.size());
    }
    Statement put(call, db, "INSERT OR REPLACE INTO " + o.schema + ".recordings (passage_id, crossing_id, sensor_id, "
                            "t_start, fs, accel) SELECT passage_id, crossing_id, sensor_id, t_start, fs, accel "
                            "FROM main.passages WHERE passage_id = ?1");
    for (long long p : ids) {
      put.reset();
      sqlite3_bind_int64(put.get(), 1, p);
      put.step();
    }
    copy.commit();  // the archive's commit: the main file is unchanged so far
  }
  Transaction drop(call, db);
  Statement same(call, db, "SELECT p.accel FROM main.passages AS p JOIN " + o.schema + ".recordings AS r "
                           "USING (passage_id) WHERE p.passage_id = ?1 AND p.accel IS NOT NULL AND r.accel = p.accel");
  Statement note(call, db, "INSERT OR REPLACE INTO main.archived_recordings (passage_id, archive_id, bytes, checksum) "
                           "VALUES (?1, ?2, ?3, ?4)");
  Statement clear(call, db, "UPDATE main.passages SET accel = NULL, recording_state = 'dropped' WHERE passage_id = ?1");
  long long dropped = 0;
  for (long long p : ids) {
    same.reset();
    sqlite3_bind_int64(same.get(), 1, p);
    if (!same.step()) continue;  // changed since the copy: left for the next call
    const void* data = sqlite3_column_blob(same.get(), 0);
    const size_t n = static_cast<size_t>(sqlite3_column_bytes(same.get(), 0));
    note.reset();
    sqlite3_bind_int64(note.get(), 1, p);
    sqlite3_bind_text(note.get(), 2, id.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(note.get(), 3, static_cast<long long>(n));
    sqlite3_bind_int64(note.get(), 4, checksum(data, n));
    note.step();
    bytes += static_cast<long long>(n);
    same.reset();
    clear.reset();
    sqlite3_bind_int64(clear.get(), 1, p);
    clear.step();
    ++dropped;
  }
  drop.commit();
  last = ids.back();
  return dropped;
}

void cm_archive(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  require_autocommit(call, db);
  const ArchiveOptions o = parse_archive_options(call, db);
  const UntrustedSchema untrusted(db);
  const MinimumBusyTimeout busy_wait(call, db);
  const std::string id = o.dry_run ? std::string() : archive_id(call, db, o);
  const bool terminal = isatty(STDERR_FILENO);
  long long archived = 0, bytes = 0;
  for (long long last = -1;;) {
    check_interrupt(call, db, archived, "archived");
    const long long before = last;
    archived += archive_batch(call, db, o, id, last, bytes);
    if (last == before) break;
    progress("cm_archive", archived, terminal);
  }
  if (terminal && archived > 0) std::fputc('\n', stderr);
  const FreedPages freed = give_back_free_pages(call, db, o.dry_run);
  call.result_text("{\"archived\":" + std::to_string(archived) + ",\"bytes\":" + std::to_string(bytes) +
                   ",\"dry_run\":" + (o.dry_run ? "true" : "false") + "," + freed.json() + "}");
}

struct RestoreSummary {
  long long restored = 0, mismatched = 0, missing = 0;
};

// One batch of cm_restore, one transaction of the main file: each archived passage of this
// archive in the range whose copy has the recorded size and checksum gets it back, its metrics
// kept (recording_rewrites). Returns false when none is left.
bool restore_batch(const Call& call, sqlite3* db, const ArchiveOptions& o, const std::string& id, long long& last,
                   RestoreSummary& summary) {
  Transaction txn(call, db);
  Statement pick(call, db,
                 "SELECT a.passage_id, a.bytes, a.checksum, r.accel FROM main.archived_recordings AS a "
                 "JOIN main.passages AS p USING (passage_id) LEFT JOIN " + o.schema + ".recordings AS r USING (passage_id) "
                 "WHERE a.passage_id > ?1 AND a.archive_id = ?7 AND p.t_start >= ?2 AND p.t_start < ?3 "
                 "AND (?4 = 0 OR p.crossing_id = ?5) ORDER BY a.passage_id LIMIT ?6");
  sqlite3_bind_int64(pick.get(), 1, last);
  bind_range(pick.get(), o);
  sqlite3_bind_int64(pick.get(), 6, o.batch);
  sqlite3_bind_text(pick.get(), 7, id.c_str(), -1, SQLITE_TRANSIENT);
  struct Back {
    long long passage_id;
    std::string accel;
  };
  std::vector<Back> back;
  bool any = false;
  while (pick.step()) {
    any = true;
    last = sqlite3_column_int64(pick.get(), 0);
    if (sqlite3_column_type(pick.get(), 3) != SQLITE_BLOB) {
      ++summary.missing;
      continue;
    }
    const void* data = sqlite3_column_blob(pick.get(), 3);
    const size_t n = static_cast<size_t>(sqlite3_column_bytes(pick.get(), 3));
    if (static_cast<long long>(n) != sqlite3_column_int64(pick.get(), 1) ||
        checksum(data, n) != sqlite3_column_int64(pick.get(), 2)) {
      ++summary.mismatched;
      continue;
    }
    ++summary.restored;
    if (!o.dry_run) back.push_back({last, std::string(static_cast<const char*>(data), n)});
  }
  pick.reset();
  Statement mark(call, db, "INSERT OR IGNORE INTO main.recording_rewrites (passage_id) VALUES (?1)");
  Statement put(call, db, "UPDATE main.passages SET accel = ?2, recording_state = 'stored' WHERE passage_id = ?1");
  Statement forget(call, db, "DELETE FROM main.archived_recordings WHERE passage_id = ?1");
  for (const Back& b : back) {
    for (sqlite3_stmt* st : {mark.get(), put.get(), forget.get()}) {
      sqlite3_reset(st);
      sqlite3_bind_int64(st, 1, b.passage_id);
    }
    sqlite3_bind_blob(put.get(), 2, b.accel.data(), static_cast<int>(b.accel.size()), SQLITE_STATIC);
    mark.step(), put.step(), forget.step();
  }
  exec_or_fail(call, db, "DELETE FROM main.recording_rewrites");
  txn.commit();
  return any;
}

void cm_restore(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  require_autocommit(call, db);
  const ArchiveOptions o = parse_archive_options(call, db);
  const UntrustedSchema untrusted(db);
  const MinimumBusyTimeout busy_wait(call, db);
  if (query_int(call, db, ("SELECT count(*) FROM " + o.schema + ".sqlite_master WHERE name = 'archive_info'").c_str()) ==
      0) {
    call.fail_arg(0, "options_json", "the attached database is not a railcm archive (no archive_info table)");
  }
  Statement q(call, db, "SELECT archive_id FROM " + o.schema + ".archive_info LIMIT 1");
  if (!q.step() || sqlite3_column_type(q.get(), 0) != SQLITE_TEXT) call.fail("the archive has no archive_id");
  const std::string id = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0));
  q.reset();
  const bool terminal = isatty(STDERR_FILENO);
  RestoreSummary summary;
  for (long long last = -1;;) {
    check_interrupt(call, db, summary.restored, "restored");
    if (!restore_batch(call, db, o, id, last, summary)) break;
    progress("cm_restore", summary.restored, terminal);
  }
  if (terminal && summary.restored > 0) std::fputc('\n', stderr);
  call.result_text("{\"restored\":" + std::to_string(summary.restored) +
                   ",\"mismatched\":" + std::to_string(summary.mismatched) +
                   ",\"missing\":" + std::to_string(summary.missing) + ",\"dry_run\":" +
                   (o.dry_run ? "true" : "false") + "}");
}

}  // namespace

const std::vector<ScalarFunction>& archive_functions() {
  static const std::vector<ScalarFunction> table = {
      {"cm_archive", guarded<cm_archive>, 1, 1, kDirectOnly},
      {"cm_restore", guarded<cm_restore>, 1, 1, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
