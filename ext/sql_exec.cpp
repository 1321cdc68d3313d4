#include "ext/sql_exec.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <utility>

#include "core/format.hpp"

namespace railcm::ext {

std::string sql_message(const std::string& message) {
  if (message.rfind("no such table: ", 0) != 0) return message;
  return message + " (the database lacks railcm's schema or a part of it: read sql/schema.sql, or run "
                   "SELECT railcm_migrate(), on it first)";
}

void refuse_inside_writing_statement(const Call& call, sqlite3* db) {
  for (sqlite3_stmt* s = sqlite3_next_stmt(db, nullptr); s; s = sqlite3_next_stmt(db, s)) {
    if (sqlite3_stmt_busy(s) && !sqlite3_stmt_readonly(s)) {
      call.fail(std::string("refuses to run inside a statement that writes: call it as SELECT ") + call.function() +
                "(...)");
    }
  }
}

void require_autocommit(const Call& call, sqlite3* db) {
  if (!sqlite3_get_autocommit(db)) call.fail("refuses to run inside an open transaction: COMMIT or ROLLBACK first");
  refuse_inside_writing_statement(call, db);
}

bool interrupted(sqlite3* db) { return sqlite3_exec(db, "SELECT 1", nullptr, nullptr, nullptr) == SQLITE_INTERRUPT; }

UntrustedSchema::UntrustedSchema(sqlite3* db) : db_(db) {
  sqlite3_db_config(db_, SQLITE_DBCONFIG_TRUSTED_SCHEMA, -1, &was_trusted_);
  if (was_trusted_) sqlite3_db_config(db_, SQLITE_DBCONFIG_TRUSTED_SCHEMA, 0, nullptr);
}

UntrustedSchema::~UntrustedSchema() {
  if (was_trusted_) sqlite3_db_config(db_, SQLITE_DBCONFIG_TRUSTED_SCHEMA, 1, nullptr);
}

void exec_or_fail(const Call& call, sqlite3* db, const char* sql, const char* what) {
  char* error = nullptr;
  if (const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &error); rc != SQLITE_OK) {
    const std::string message = error ? error : sqlite3_errmsg(db);
    sqlite3_free(error);
    call.fail(std::string(what ? what : "SQL") + ": " + sql_message(message), rc & 0xff);
  }
}

FreedPages give_back_free_pages(const Call& call, sqlite3* db, bool dry_run) {
  FreedPages out;
  out.incremental = query_int(call, db, "PRAGMA main.auto_vacuum") == 2;
  if (!dry_run && out.incremental) {
    const long long before = query_int(call, db, "PRAGMA main.page_count");
    exec_or_fail(call, db, "PRAGMA main.incremental_vacuum");
    out.pages = before - query_int(call, db, "PRAGMA main.page_count");
  }
  return out;
}

std::string FreedPages::json() const {
  return "\"freed_pages\":" + std::to_string(pages) + ",\"vacuum\":\"" + (incremental ? "incremental" : "needed") + "\"";
}

long long query_int(const Call& call, sqlite3* db, const char* sql) {
  Statement statement(call, db, sql);
  return statement.step() ? sqlite3_column_int64(statement.get(), 0) : 0;
}

Statement::Statement(const Call& call, sqlite3* db, const std::string& sql) : call_(call), db_(db) {
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK) fail();
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc != SQLITE_DONE) fail();
  return false;
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

void Statement::fail() const {
  call_.fail("SQL: " + sql_message(sqlite3_errmsg(db_)), sqlite3_errcode(db_) & 0xff);
}

MinimumBusyTimeout::MinimumBusyTimeout(const Call& call, sqlite3* db) : db_(db) {
  if (query_int(call, db, "PRAGMA busy_timeout") == 0) {
    sqlite3_busy_timeout(db_, kMinWriteLockWaitMs);
    raised_ = true;
  }
}

MinimumBusyTimeout::~MinimumBusyTimeout() {
  if (raised_) sqlite3_busy_timeout(db_, 0);
}

Transaction::Transaction(const Call& call, sqlite3* db) : call_(call), db_(db), untrusted_(db) {
  // SQLite has already waited the connection's busy timeout inside each attempt; the loop makes
  // the wait at least kMinWriteLockWaitMs, in steps of up to 50 ms. An interrupt ends it (the
  // attempt then fails with SQLITE_INTERRUPT, not SQLITE_BUSY).
  const auto start = std::chrono::steady_clock::now();
  long long wait_ms = -1;  // read on the first refusal
  for (int step_ms = 1;; step_ms = std::min(2 * step_ms, 50)) {
    char* error = nullptr;
    const int rc = sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, &error);
    if (rc == SQLITE_OK) break;
    const std::string message = error ? error : sqlite3_errmsg(db_);
    sqlite3_free(error);
    if ((rc & 0xff) != SQLITE_BUSY) call_.fail("SQL: " + sql_message(message), rc & 0xff);
    if (wait_ms < 0) wait_ms = std::max<long long>(query_int(call_, db_, "PRAGMA busy_timeout"), kMinWriteLockWaitMs);
    const auto waited = std::chrono::steady_clock::now() - start;
    if (waited >= std::chrono::milliseconds(wait_ms)) {
      const double seconds = std::round(std::chrono::duration<double>(waited).count() * 10) / 10;
      call_.fail("SQL: " + message + ": another connection held its write transaction for " + fmt_num(seconds) +
                 " s, longer than this waits (the larger of " + std::to_string(kMinWriteLockWaitMs / 1000) +
                 " s and PRAGMA busy_timeout); what was committed before stays", SQLITE_BUSY);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(step_ms));
  }
  open_ = true;
}

Transaction::~Transaction() {
  if (open_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  exec_or_fail(call_, db_, "COMMIT");
  open_ = false;
}

Savepoint::Savepoint(const Call& call, sqlite3* db, std::string name)
    : call_(call), db_(db), untrusted_(db), name_(std::move(name)) {
  refuse_inside_writing_statement(call_, db_);
  exec_or_fail(call_, db_, ("SAVEPOINT " + name_).c_str());
  open_ = true;
}

Savepoint::~Savepoint() {
  if (!open_) return;
  sqlite3_exec(db_, ("ROLLBACK TO " + name_).c_str(), nullptr, nullptr, nullptr);
  sqlite3_exec(db_, ("RELEASE " + name_).c_str(), nullptr, nullptr, nullptr);
}

void Savepoint::release() {
  exec_or_fail(call_, db_, ("RELEASE " + name_).c_str());
  open_ = false;
}

}  // namespace railcm::ext
