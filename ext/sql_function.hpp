// The thin layer between SQLite and core/: argument decoding, errors, result encoding.
//
// Every SQL function is written as `void f(Call& call)` and wrapped by `guarded<f>`, which
//  - returns NULL when any argument is NULL (NULL in gives NULL out),
//  - turns an SqlError or any other C++ exception into an SQL error: no exception ever crosses
//    into SQLite, and a failed call never leaves a partial result.
// Error messages name the function, the argument and the value:
//   "ts_lowpass: argument 3 (fc) = 1200 Hz must be below the Nyquist frequency 1000 Hz"
#pragma once

#include <sqlite3ext.h>

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/eigen_types.hpp"
#include "core/status.hpp"

// sqlite3_api is defined once in railcm_ext.cpp (SQLITE_EXTENSION_INIT1).
SQLITE_EXTENSION_INIT3

namespace railcm::ext {

// Internal to ext/: always caught by guarded<> before control returns to SQLite, which then
// reports `code` (a primary result code: SQLITE_ERROR, SQLITE_NOMEM, SQLITE_TOOBIG,
// SQLITE_INTERRUPT, SQLITE_CONSTRAINT, SQLITE_FULL, ...) with the message.
struct SqlError : std::runtime_error {
  explicit SqlError(const std::string& message, int code = SQLITE_ERROR) : std::runtime_error(message), code(code) {}
  int code;
};

// Sets ctx's result to the error: message and code (no exception crosses into SQLite).
void result_error(sqlite3_context* ctx, const std::string& message, int code);

class Call {
 public:
  // ctx is null for table-valued functions, which report errors through their cursor and
  // pass their connection instead.
  Call(const char* function, sqlite3_context* ctx, int argc, sqlite3_value** argv, sqlite3* db = nullptr)
      : function_(function), ctx_(ctx), argc_(argc), argv_(argv), db_(db) {}

  const char* function() const { return function_; }
  int argc() const { return argc_; }
  bool has(int i) const { return i < argc_; }
  sqlite3_context* context() const { return ctx_; }
  // The connection the function runs on (for functions that read the database).
  sqlite3* db() const { return ctx_ ? sqlite3_context_db_handle(ctx_) : db_; }
  sqlite3_value* value(int i) const { return argv_[i]; }

  // Decoders; `name` is the argument's name in docs/functions.md. Indices are 0-based here,
  // messages count from 1 as SQL users do.
  Vec signal(int i, const char* name) const;              // float32 BLOB, finite samples, at most
                                                          // kMaxRecordingSamples (else SQLITE_TOOBIG)
  double real(int i, const char* name) const;             // INTEGER or REAL, finite
  double positive(int i, const char* name, const char* unit) const;
  long long integer(int i, const char* name) const;       // INTEGER (or REAL with no fraction)
  std::string_view text(int i, const char* name) const;
  std::string_view blob(int i, const char* name) const;   // raw bytes, any length

  [[noreturn]] void fail(const std::string& message, int code = SQLITE_ERROR) const;  // "fn: message"
  [[noreturn]] void fail_arg(int i, const char* name, const std::string& detail, int code = SQLITE_ERROR) const;
  void check(const Status& status) const;                  // fails with the core message

  void result_signal(const Vec& samples) const;            // float32 BLOB
  void result_double(double value) const;
  void result_int(long long value) const;
  void result_text(const std::string& text) const;
  void result_blob(const void* data, size_t bytes) const;
  void result_null() const;

 private:
  const char* function_;
  sqlite3_context* ctx_;
  int argc_;
  sqlite3_value** argv_;
  sqlite3* db_;
};

// An error message as SQLite must be given it: valid UTF-8 without NUL. A message may quote a
// user's file or text; each byte that is not part of a well-formed UTF-8 character (and NUL) is
// written as \xNN instead.
std::string message_text(std::string_view bytes);

using Body = void (*)(Call&);

// The SQLite entry for a body: NULL propagation and exception containment.
template <Body body>
void guarded(sqlite3_context* ctx, int argc, sqlite3_value** argv) {
  for (int i = 0; i < argc; ++i) {
    if (sqlite3_value_type(argv[i]) == SQLITE_NULL) {
      sqlite3_result_null(ctx);
      return;
    }
  }
  const void* name = sqlite3_user_data(ctx);
  Call call(name ? static_cast<const char*>(name) : "railcm", ctx, argc, argv);
  try {
    body(call);
  } catch (const SqlError& e) {
    result_error(ctx, e.what(), e.code);
  } catch (const std::bad_alloc&) {
    result_error(ctx, std::string(call.function()) + ": out of memory", SQLITE_NOMEM);
  } catch (const std::exception& e) {
    result_error(ctx, message_text(std::string(call.function()) + ": internal error: " + e.what()), SQLITE_INTERNAL);
  } catch (...) {
    result_error(ctx, std::string(call.function()) + ": internal error", SQLITE_INTERNAL);
  }
}

// One row of the registration table.
struct ScalarFunction {
  const char* name;
  void (*fn)(sqlite3_context*, int, sqlite3_value**);
  int min_args;
  int max_args;
  int flags;  // SQLITE_DETERMINISTIC | SQLITE_INNOCUOUS for pure functions, SQLITE_DIRECTONLY otherwise
};

struct AggregateFunction {
  const char* name;
  void (*step)(sqlite3_context*, int, sqlite3_value**);
  void (*final)(sqlite3_context*);
  int n_args;
  int flags;
};

// A pure function: computes from its arguments only, cheaply; callable from views and triggers.
inline constexpr int kPure = SQLITE_UTF8 | SQLITE_DETERMINISTIC | SQLITE_INNOCUOUS;
// A function that reads the database's train catalogue (vehicle_types, train_types): its result
// follows the catalogue's rows, so it is not deterministic; it writes nothing.
inline constexpr int kReadsCatalogue = SQLITE_UTF8 | SQLITE_INNOCUOUS;
// A function that writes, reads the database or runs for seconds: only from top-level SQL.
inline constexpr int kDirectOnly = SQLITE_UTF8 | SQLITE_DIRECTONLY;

// Decodes a little-endian float32 BLOB; the blob may be unaligned, so samples are copied.
// Returns an empty string on success, else what was wrong ("length must be divisible by 4, found 7").
std::string decode_float32(const void* data, size_t bytes, Vec& out);
std::string encode_float32(const Vec& samples, std::vector<unsigned char>& bytes);

}  // namespace railcm::ext
