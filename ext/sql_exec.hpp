// Running SQL from inside an SQL function (migrations, refresh): statements, one-value queries
// and a transaction that rolls back unless committed. Failures become the function's SQL error.
#pragma once

#include <string>

#include "ext/sql_function.hpp"

namespace railcm::ext {

// SQLite's error message, with what to do when the table it misses is one of railcm's schema's
// (a database the schema was never read into, or an older version's without a newer table).
std::string sql_message(const std::string& message);

// Fails unless the connection is in autocommit mode and runs no statement that writes: for
// procedures that commit their own transactions (cm_refresh, railcm_migrate, mbs_*).
void require_autocommit(const Call& call, sqlite3* db);
// Fails while a statement that writes runs on the connection (the function called from an
// INSERT ... SELECT), where a savepoint cannot be opened.
void refuse_inside_writing_statement(const Call& call, sqlite3* db);

// True when the user asked to stop (sqlite3_interrupt: Ctrl-C in the shell, a signal handler
// of a worker): the flag stays set while our statement runs and makes any statement on the
// connection fail. Call it on the connection's own thread only.
bool interrupted(sqlite3* db);

// For a procedure's whole call: the connection's schema is not trusted (PRAGMA trusted_schema
// off), so that a trigger or view planted in the database, fired by the procedure's own writes
// and reads, can call only SQLITE_INNOCUOUS functions (never readfile(), writefile(), edit() or
// a direct-only one). The connection's own setting is restored afterwards.
class UntrustedSchema {
 public:
  explicit UntrustedSchema(sqlite3* db);
  ~UntrustedSchema();
  UntrustedSchema(const UntrustedSchema&) = delete;
  UntrustedSchema& operator=(const UntrustedSchema&) = delete;

 private:
  sqlite3* db_;
  int was_trusted_ = 0;
};

// Runs every statement of sql; on failure: "<fn>: <what>: <sqlite message>".
void exec_or_fail(const Call& call, sqlite3* db, const char* sql, const char* what = nullptr);
// The first column of the first row as an integer (0 when there is no row).
long long query_int(const Call& call, sqlite3* db, const char* sql);

// The main database's free pages given back to the file system (PRAGMA incremental_vacuum) after
// recordings were dropped; a database without auto_vacuum = INCREMENTAL needs a VACUUM first.
struct FreedPages {
  bool incremental = false;  // auto_vacuum is INCREMENTAL
  long long pages = 0;       // given back (0 on a dry run)
  // The summary's "freed_pages" and "vacuum" ('incremental', or 'needed') members.
  std::string json() const;
};
FreedPages give_back_free_pages(const Call& call, sqlite3* db, bool dry_run);

// A prepared statement that finalizes itself; failures become the function's SQL error
// ("<fn>: SQL: <sqlite message>").
class Statement {
 public:
  Statement(const Call& call, sqlite3* db, const std::string& sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  sqlite3_stmt* get() const { return stmt_; }
  bool step();   // true: a row; false: done
  void reset();  // also clears the bindings
  [[noreturn]] void fail() const;

 private:
  const Call& call_;
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// At least this long a transaction waits for another connection's write transaction to end
// (an ingest committing a file while a refresh runs), or as long as the connection's own busy
// timeout (PRAGMA busy_timeout) when that is longer.
inline constexpr int kMinWriteLockWaitMs = 10000;

// For a procedure's whole call: reads wait for another connection's lock (a WAL recovery, a
// connection closing) at least kMinWriteLockWaitMs, where the connection has no busy timeout of
// its own (the sqlite3 shell's default); the connection's own setting is restored afterwards.
class MinimumBusyTimeout {
 public:
  MinimumBusyTimeout(const Call& call, sqlite3* db);
  ~MinimumBusyTimeout();
  MinimumBusyTimeout(const MinimumBusyTimeout&) = delete;
  MinimumBusyTimeout& operator=(const MinimumBusyTimeout&) = delete;

 private:
  sqlite3* db_;
  bool raised_ = false;
};

// BEGIN IMMEDIATE ... COMMIT, for procedures that refuse to run inside a caller's transaction:
// takes the write lock at once, waiting for it as said above (an error after that wait says how
// long it waited); rolls back unless committed. The schema is untrusted while it is open.
class Transaction {
 public:
  Transaction(const Call& call, sqlite3* db);
  ~Transaction();
  void commit();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

 private:
  const Call& call_;
  sqlite3* db_;
  UntrustedSchema untrusted_;
  bool open_ = false;
};

// SAVEPOINT name ... RELEASE name, for functions that may run inside a caller's transaction:
// released, its writes join the caller's transaction (or commit, if there is none); otherwise
// they are rolled back to the savepoint, and the caller's own writes stay as they were. The
// schema is untrusted while it is open.
class Savepoint {
 public:
  Savepoint(const Call& call, sqlite3* db, std::string name);
  ~Savepoint();
  void release();
  Savepoint(const Savepoint&) = delete;
  Savepoint& operator=(const Savepoint&) = delete;

 private:
  const Call& call_;
  sqlite3* db_;
  UntrustedSchema untrusted_;
  std::string name_;
  bool open_ = false;
};

}  // namespace railcm::ext
