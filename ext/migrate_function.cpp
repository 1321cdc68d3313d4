// railcm_migrate(): brings the database's schema up to date (sql/migrations/NNN_*.sql, compiled
// in), each migration in its own transaction, then re-creates the views of sql/views.sql.
// Returns the schema version reached. SQLITE_DIRECTONLY: it writes.
#include <string>

#include "ext/functions.hpp"
#include "ext/sql_exec.hpp"
#include "ext/sql_sources.hpp"

namespace railcm::ext {
namespace {

void railcm_migrate(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  require_autocommit(call, db);
  const UntrustedSchema untrusted(db);
  exec_or_fail(call, db, "CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)");
  long long version = query_int(call, db, "SELECT coalesce(max(version), 0) FROM schema_version");
  for (const SqlMigration& m : kMigrations) {
    if (m.version <= version) continue;
    Transaction txn(call, db);
    exec_or_fail(call, db, m.sql, m.name);
    exec_or_fail(call, db, "DELETE FROM schema_version");
    exec_or_fail(call, db, ("INSERT INTO schema_version (version) VALUES (" + std::to_string(m.version) + ")").c_str());
    txn.commit();
    version = m.version;
  }
  Transaction txn(call, db);
  exec_or_fail(call, db, kViewsSql, "views.sql");
  txn.commit();
  call.result_int(version);
}

}  // namespace

const std::vector<ScalarFunction>& migrate_functions() {
  static const std::vector<ScalarFunction> table = {
      {"railcm_migrate", guarded<railcm_migrate>, 0, 0, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
