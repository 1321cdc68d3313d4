// railcm: the SQLite extension. `.load ./railcm` in the sqlite3 shell, or
// conn.load_extension("./railcm") in Python, registers every function listed in
// docs/functions.md (and tests/ext/registration.sql asserts the exact list).
#include <sqlite3ext.h>
SQLITE_EXTENSION_INIT1

#include <string>

#include "core/format.hpp"
#include "core/recording_limits.hpp"
#include "core/version.hpp"
#include "ext/functions.hpp"
#include "ext/geo_store.hpp"

namespace railcm::ext {
namespace {

void railcm_version(Call& call) { call.result_text(kVersion); }

// The bounds a stored passage keeps (core/recording_limits.hpp), for the scripts and
// for users: one source for every check.
void railcm_limits(Call& call) {
  call.result_text("{\"max_samples\":" + std::to_string(kMaxRecordingSamples) + ",\"t_start_min\":" +
                   fmt_num(kMinStartTime) + ",\"t_start_max\":" + fmt_num(kMaxStartTime) + ",\"fs_min\":" +
                   fmt_num(kMinSampleRate) + ",\"fs_max\":" + fmt_num(kMaxSampleRate) + "}");
}

const std::vector<ScalarFunction>& core_functions() {
  static const std::vector<ScalarFunction> table = {
      {"railcm_version", guarded<railcm_version>, 0, 0, kPure},
      {"railcm_limits", guarded<railcm_limits>, 0, 0, kPure},
  };
  return table;
}

// A registration that failed: its code and the function's name, for the load error.
struct Refusal {
  int code = SQLITE_OK;
  const char* name = nullptr;
};

Refusal register_scalars(sqlite3* db, const std::vector<ScalarFunction>& table) {
  for (const auto& f : table) {
    for (int n = f.min_args; n <= f.max_args; ++n) {
      const int rc = sqlite3_create_function_v2(db, f.name, n, f.flags, const_cast<char*>(f.name), f.fn, nullptr,
                                                nullptr, nullptr);
      if (rc != SQLITE_OK) return {rc, f.name};
    }
  }
  return {};
}

Refusal register_tables(sqlite3* db, const std::vector<TableFunction>& table) {
  for (const auto& f : table) {
    const int rc = register_table_function(db, &f);
    if (rc != SQLITE_OK) return {rc, f.name};
  }
  return {};
}

Refusal register_aggregates(sqlite3* db, const std::vector<AggregateFunction>& table) {
  for (const auto& f : table) {
    const int rc = sqlite3_create_function_v2(db, f.name, f.n_args, f.flags, const_cast<char*>(f.name), nullptr,
                                              f.step, f.final, nullptr);
    if (rc != SQLITE_OK) return {rc, f.name};
  }
  return {};
}

Refusal register_all(sqlite3* db) {
  for (const auto* table : {&core_functions(), &ts_scalar_functions(), &cm_scalar_functions(), &migrate_functions(),
                            &refresh_functions(), &retention_functions(), &mbs_scalar_functions(),
                            &geo_scalar_functions(), &alert_functions()}) {
    if (const Refusal r = register_scalars(db, *table); r.code != SQLITE_OK) return r;
  }
  for (const auto* table : {&reference_functions(), &figure16_functions(), &request_functions(), &calibrate_functions(),
                            &compress_functions(), &archive_functions()}) {
    if (const Refusal r = register_scalars(db, *table); r.code != SQLITE_OK) return r;
  }
  for (const auto* table : {&ts_table_functions(), &cm_table_functions(), &mbs_table_functions(),
                            &mbs_db_table_functions(), &geo_table_functions()}) {
    if (const Refusal r = register_tables(db, *table); r.code != SQLITE_OK) return r;
  }
  return register_aggregates(db, stats_aggregate_functions());
}

}  // namespace
}  // namespace railcm::ext

extern "C" __attribute__((visibility("default"))) int sqlite3_railcm_init(sqlite3* db, char** error,
                                                                        const sqlite3_api_routines* api) {
  SQLITE_EXTENSION_INIT2(api);
  railcm::ext::Refusal refusal;
  try {
    refusal = railcm::ext::register_all(db);
  } catch (...) {
    refusal = {SQLITE_NOMEM, nullptr};
  }
  if (refusal.code != SQLITE_OK && error) {
    *error = sqlite3_mprintf("railcm: registering %s failed: %s (code %d)", refusal.name ? refusal.name : "the functions",
                             sqlite3_errstr(refusal.code), refusal.code);
  }
  return refusal.code;
}
