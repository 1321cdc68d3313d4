// cm_compress([options_json]): stores every raw float32 recording of passages in the lossless
// coded form (core/io/recording_codec.hpp), as ingest stores new ones. A recording is rewritten
// only when its coded form is smaller and decodes to its samples bit for bit (the encoder checks
// that before it returns a coded form); the rewrite is marked in recording_rewrites (migration
// 18), so the passage keeps its metrics, rollups and alert evidence. Recordings already coded,
// or that do not shrink, stay as they are; a recording that cannot be read (not whole float32
// samples, not finite, not a BLOB) is counted in `unreadable` and left for cm_refresh to flag.
// Options (JSON object): dry_run (true: count and measure, change nothing), batch_size
// (recordings read per transaction, default 200). Each batch is one transaction: a kill loses
// nothing committed, and a rerun skips what is coded and finishes the job. Afterwards, on a
// database with auto_vacuum = INCREMENTAL, the freed pages go back to the file system. Returns a
// JSON summary: compressed, already_coded, kept_raw (not smaller coded), unreadable, bytes_before
// and bytes_after (of the recordings compressed), dry_run, freed_pages, vacuum ('incremental' or
// 'needed', as cm_retention). Progress on stderr when it is a terminal. SQLITE_DIRECTONLY;
// refuses inside an open transaction or a statement that writes.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "core/io/options.hpp"
#include "core/io/recording_codec.hpp"
#include "core/recording_limits.hpp"
#include "ext/functions.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr long long kDefaultBatch = 200;

std::span<const OptionSpec> compress_option_specs() {
  static const std::vector<OptionSpec> specs = {
      {"dry_run", OptionType::kBool, false, "count and measure what would be compressed, change nothing"},
      {"batch_size", OptionType::kInteger, static_cast<double>(kDefaultBatch), "recordings read per transaction", 1,
       100000},
  };
  return specs;
}

struct CompressSummary {
  long long compressed = 0, already = 0, kept_raw = 0, unreadable = 0;
  long long bytes_before = 0, bytes_after = 0;
};

// The recording's coded form when it should replace the stored bytes (smaller, and decoding to
// the same samples, which encode_recording checks); empty otherwise, with the reason counted.
std::string coded_replacement(const void* data, size_t bytes, CompressSummary& summary) {
  if (is_coded_recording(data, bytes)) {
    ++summary.already;
    return {};
  }
  if (bytes % 4 != 0 || bytes / 4 > static_cast<size_t>(kMaxRecordingSamples)) {
    ++summary.unreadable;
    return {};
  }
  std::vector<float> samples(bytes / 4);
  if (bytes > 0) std::memcpy(samples.data(), data, bytes);
  for (float x : samples) {
    if (!std::isfinite(x)) {
      ++summary.unreadable;
      return {};
    }
  }
  std::string coded = encode_recording(samples);  // coded only when it decodes bit for bit
  if (coded.size() >= bytes || !is_coded_recording(coded.data(), coded.size())) {
    ++summary.kept_raw;
    return {};
  }
  return coded;
}

// One batch: the stored recordings after passage `after`, in passage order, each rewritten when
// it shrinks. Returns the last passage read (`after` when none is left).
long long compress_batch(const Call& call, sqlite3* db, long long after, long long batch, bool dry_run,
                         CompressSummary& summary) {
  Transaction txn(call, db);
  Statement read(call, db,
                 "SELECT passage_id, accel FROM passages WHERE passage_id > ?1 AND accel IS NOT NULL "
                 "ORDER BY passage_id LIMIT ?2");
  Statement mark(call, db, "INSERT OR IGNORE INTO recording_rewrites (passage_id) VALUES (?1)");
  Statement write(call, db, "UPDATE passages SET accel = ?2 WHERE passage_id = ?1");
  sqlite3_bind_int64(read.get(), 1, after);
  sqlite3_bind_int64(read.get(), 2, batch);
  struct Rewrite {
    long long passage_id;
    std::string coded;
  };
  std::vector<Rewrite> rewrites;
  long long last = after;
  while (read.step()) {
    last = sqlite3_column_int64(read.get(), 0);
    if (sqlite3_column_type(read.get(), 1) != SQLITE_BLOB) {  // TEXT or a number: not a recording
      ++summary.unreadable;
      continue;
    }
    const void* data = sqlite3_column_blob(read.get(), 1);
    const size_t bytes = static_cast<size_t>(sqlite3_column_bytes(read.get(), 1));
    std::string coded = coded_replacement(data, bytes, summary);
    if (coded.empty()) continue;
    ++summary.compressed;
    summary.bytes_before += static_cast<long long>(bytes);
    summary.bytes_after += static_cast<long long>(coded.size());
    if (!dry_run) rewrites.push_back({last, std::move(coded)});
  }
  read.reset();
  for (const Rewrite& r : rewrites) {
    mark.reset();
    sqlite3_bind_int64(mark.get(), 1, r.passage_id);
    mark.step();
    write.reset();
    sqlite3_bind_int64(write.get(), 1, r.passage_id);
    sqlite3_bind_blob(write.get(), 2, r.coded.data(), static_cast<int>(r.coded.size()), SQLITE_STATIC);
    write.step();
  }
  // The trigger removes each mark; one left (a row whose update the trigger did not see) would
  // let a later new recording keep stale metrics, so none may outlive the transaction.
  exec_or_fail(call, db, "DELETE FROM recording_rewrites");
  txn.commit();
  return last;
}

void cm_compress(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  bool dry_run = false;
  long long batch = kDefaultBatch;
  if (call.has(0)) {
    Options options;
    const Status s = parse_options(call.text(0, "options_json"), compress_option_specs(), options);
    if (!s.ok()) call.fail_arg(0, "options_json", s.message());
    dry_run = options.boolean("dry_run");
    batch = options.integer("batch_size");
  }
  require_autocommit(call, db);
  const UntrustedSchema untrusted(db);
  const MinimumBusyTimeout busy_wait(call, db);
  const bool terminal = isatty(STDERR_FILENO);
  const long long total = query_int(call, db, "SELECT count(*) FROM passages WHERE accel IS NOT NULL");
  CompressSummary summary;
  long long read = 0;
  for (long long after = -1;;) {
    if (interrupted(db)) {
      call.fail("interrupted after " + std::to_string(summary.compressed) +
                    " recordings compressed; those are committed, and the next call finishes the job",
                SQLITE_INTERRUPT);
    }
    const long long last = compress_batch(call, db, after, batch, dry_run, summary);
    if (last == after) break;
    after = last;
    read = summary.compressed + summary.already + summary.kept_raw + summary.unreadable;
    if (terminal) {
      std::fprintf(stderr, "\rcm_compress: %lld/%lld recordings read, %lld compressed   ", read, total,
                   summary.compressed);
      std::fflush(stderr);
    }
  }
  if (terminal && read > 0) std::fputc('\n', stderr);
  long long freed = 0;
  const bool incremental = query_int(call, db, "PRAGMA auto_vacuum") == 2;
  if (!dry_run && incremental) {
    const long long before = query_int(call, db, "PRAGMA page_count");
    exec_or_fail(call, db, "PRAGMA incremental_vacuum");
    freed = before - query_int(call, db, "PRAGMA page_count");
  }
  call.result_text("{\"compressed\":" + std::to_string(summary.compressed) +
                   ",\"already_coded\":" + std::to_string(summary.already) +
                   ",\"kept_raw\":" + std::to_string(summary.kept_raw) +
                   ",\"unreadable\":" + std::to_string(summary.unreadable) +
                   ",\"bytes_before\":" + std::to_string(summary.bytes_before) +
                   ",\"bytes_after\":" + std::to_string(summary.bytes_after) +
                   ",\"dry_run\":" + (dry_run ? "true" : "false") + ",\"freed_pages\":" + std::to_string(freed) +
                   ",\"vacuum\":\"" + (incremental ? "incremental" : "needed") + "\"}");
}

}  // namespace

const std::vector<ScalarFunction>& compress_functions() {
  static const std::vector<ScalarFunction> table = {
      {"cm_compress", guarded<cm_compress>, 0, 1, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
