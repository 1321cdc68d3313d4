// railcm_migrate(): brings the database's schema up to date (sql/migrations/NNN_*.sql, compiled
// in), each migration in its own transaction, then re-creates the views of sql/views.sql.
// Returns the schema version reached. SQLITE_DIRECTONLY: it writes.
#include <string>

#include "ext/functions.hpp"
#include "ext/sql_exec.hpp"
#include "ext/sql_sources.hpp"

namespace railcm::ext {
namespace {

// For the migrations: foreign keys off (a migration that rebuilds a referenced table drops it,
// which with them on would delete or refuse its children) and ALTER TABLE's legacy renaming (a
// view naming the rebuilt table is left to resolve it by name, not checked against a schema in
// the middle of the rebuild). Both restored afterwards; the keys are checked before each commit.
class MigrationSettings {
 public:
  MigrationSettings(const Call& call, sqlite3* db) : db_(db) {
    foreign_keys_ = query_int(call, db, "PRAGMA foreign_keys") != 0;
    if (foreign_keys_) exec_or_fail(call, db, "PRAGMA foreign_keys = OFF");
    sqlite3_db_config(db_, SQLITE_DBCONFIG_LEGACY_ALTER_TABLE, -1, &legacy_alter_);
    if (!legacy_alter_) sqlite3_db_config(db_, SQLITE_DBCONFIG_LEGACY_ALTER_TABLE, 1, nullptr);
  }
  ~MigrationSettings() {
    if (!legacy_alter_) sqlite3_db_config(db_, SQLITE_DBCONFIG_LEGACY_ALTER_TABLE, 0, nullptr);
    if (foreign_keys_) sqlite3_exec(db_, "PRAGMA foreign_keys = ON", nullptr, nullptr, nullptr);
  }
  MigrationSettings(const MigrationSettings&) = delete;
  MigrationSettings& operator=(const MigrationSettings&) = delete;

 private:
  sqlite3* db_;
  bool foreign_keys_ = false;
  int legacy_alter_ = 0;
};

// Rows whose foreign key names no parent row. A database written with foreign keys off may hold
// some already: a migration may not add any.
long long foreign_key_violations(const Call& call, sqlite3* db) {
  Statement q(call, db, "PRAGMA foreign_key_check");
  long long n = 0;
  while (q.step()) ++n;
  return n;
}

void railcm_migrate(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  require_autocommit(call, db);
  const UntrustedSchema untrusted(db);
  exec_or_fail(call, db, "CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)");
  long long version = query_int(call, db, "SELECT coalesce(max(version), 0) FROM schema_version");
  const MigrationSettings settings(call, db);
  for (const SqlMigration& m : kMigrations) {
    if (m.version <= version) continue;
    Transaction txn(call, db);
    const long long violations = foreign_key_violations(call, db);
    exec_or_fail(call, db, m.sql, m.name);
    if (const long long now = foreign_key_violations(call, db); now > violations) {
      call.fail(std::string(m.name) + ": would leave " + std::to_string(now - violations) +
                    " more rows naming no parent row (PRAGMA foreign_key_check); nothing was changed",
                SQLITE_CONSTRAINT);
    }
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
