#include "ext/table_function.hpp"

#include <algorithm>
#include <cstring>
#include <memory>

namespace railcm::ext {
namespace {

int count_columns(const char* columns) {
  return 1 + static_cast<int>(std::count(columns, columns + std::strlen(columns), ','));
}

struct Table {
  sqlite3_vtab base;  // must come first: SQLite sees a sqlite3_vtab*
  const TableFunction* function;
  sqlite3* db;  // for produce bodies that read the database
  int n_columns;
};

struct Cursor {
  sqlite3_vtab_cursor base;  // must come first
  std::vector<sqlite3_value*> arguments;
  std::unique_ptr<TableResult> result;
  long long row = 0;

  void release_arguments() {
    for (sqlite3_value* value : arguments) sqlite3_value_free(value);
    arguments.clear();
  }
};

int x_connect(sqlite3* db, void* aux, int, const char* const*, sqlite3_vtab** out, char** error) {
  const auto* function = static_cast<const TableFunction*>(aux);
  std::string schema = std::string("CREATE TABLE x(") + function->columns;
  for (const char* argument : function->arguments) schema += std::string(", ") + argument + " HIDDEN";
  schema += ")";
  int rc = sqlite3_declare_vtab(db, schema.c_str());
  if (rc != SQLITE_OK) return rc;
  sqlite3_vtab_config(db, (function->flags & SQLITE_DIRECTONLY) ? SQLITE_VTAB_DIRECTONLY
                                                                : SQLITE_VTAB_INNOCUOUS);
  auto* table = static_cast<Table*>(sqlite3_malloc(sizeof(Table)));
  if (!table) return SQLITE_NOMEM;
  std::memset(table, 0, sizeof(Table));
  table->function = function;
  table->db = db;
  table->n_columns = count_columns(function->columns);
  *out = &table->base;
  (void)error;
  return SQLITE_OK;
}

int x_disconnect(sqlite3_vtab* vtab) {
  sqlite3_free(vtab);
  return SQLITE_OK;
}

int x_open(sqlite3_vtab*, sqlite3_vtab_cursor** out) {
  auto* cursor = new (std::nothrow) Cursor();
  if (!cursor) return SQLITE_NOMEM;
  *out = &cursor->base;
  return SQLITE_OK;
}

int x_close(sqlite3_vtab_cursor* base) {
  auto* cursor = reinterpret_cast<Cursor*>(base);
  cursor->release_arguments();
  delete cursor;
  return SQLITE_OK;
}

// The arguments are the hidden columns; a plan is usable only when equality constraints give a
// prefix of them covering at least the required ones.
int x_best_index(sqlite3_vtab* vtab, sqlite3_index_info* info) {
  const auto* table = reinterpret_cast<Table*>(vtab);
  const int n_arguments = static_cast<int>(table->function->arguments.size());
  std::vector<int> constraint_of(n_arguments, -1);
  for (int k = 0; k < info->nConstraint; ++k) {
    const auto& constraint = info->aConstraint[k];
    const int argument = constraint.iColumn - table->n_columns;
    if (argument < 0 || argument >= n_arguments) continue;
    if (constraint.op != SQLITE_INDEX_CONSTRAINT_EQ) continue;
    if (!constraint.usable) return SQLITE_CONSTRAINT;
    constraint_of[argument] = k;
  }
  int given = 0;
  while (given < n_arguments && constraint_of[given] >= 0) ++given;
  if (given < table->function->min_args) return SQLITE_CONSTRAINT;
  for (int a = 0; a < given; ++a) {
    info->aConstraintUsage[constraint_of[a]].argvIndex = a + 1;
    info->aConstraintUsage[constraint_of[a]].omit = 1;
  }
  info->idxNum = given;
  info->estimatedCost = 1000.0;
  info->estimatedRows = 1000;
  return SQLITE_OK;
}

int x_filter(sqlite3_vtab_cursor* base, int, const char*, int argc, sqlite3_value** argv) {
  auto* cursor = reinterpret_cast<Cursor*>(base);
  const auto* table = reinterpret_cast<Table*>(base->pVtab);
  cursor->release_arguments();
  cursor->result.reset();
  cursor->row = 0;
  for (int i = 0; i < argc; ++i) {
    sqlite3_value* copy = sqlite3_value_dup(argv[i]);
    if (!copy) return SQLITE_NOMEM;
    cursor->arguments.push_back(copy);
  }
  auto result = std::make_unique<TableResult>(table->n_columns);
  // NULL in any argument gives no rows, as NULL in gives NULL out for scalar functions.
  for (int i = 0; i < argc; ++i) {
    if (sqlite3_value_type(argv[i]) == SQLITE_NULL) {
      cursor->result = std::move(result);
      return SQLITE_OK;
    }
  }
  Call call(table->function->name, nullptr, argc, argv, table->db);
  std::string error;
  int code = SQLITE_ERROR;
  try {
    table->function->produce(call, *result);
  } catch (const SqlError& e) {
    error = e.what();
    code = e.code;
  } catch (const std::bad_alloc&) {
    return SQLITE_NOMEM;
  } catch (const std::exception& e) {
    error = message_text(std::string(table->function->name) + ": internal error: " + e.what());
  } catch (...) {
    error = std::string(table->function->name) + ": internal error";
  }
  if (!error.empty()) {
    sqlite3_free(base->pVtab->zErrMsg);
    base->pVtab->zErrMsg = sqlite3_mprintf("%s", error.c_str());
    return code;
  }
  cursor->result = std::move(result);
  return SQLITE_OK;
}

int x_next(sqlite3_vtab_cursor* base) {
  ++reinterpret_cast<Cursor*>(base)->row;
  return SQLITE_OK;
}

int x_eof(sqlite3_vtab_cursor* base) {
  const auto* cursor = reinterpret_cast<Cursor*>(base);
  return !cursor->result || cursor->row >= cursor->result->rows();
}

int x_column(sqlite3_vtab_cursor* base, sqlite3_context* ctx, int column) {
  const auto* cursor = reinterpret_cast<Cursor*>(base);
  const auto* table = reinterpret_cast<Table*>(base->pVtab);
  if (column >= table->n_columns) {
    const size_t argument = static_cast<size_t>(column - table->n_columns);
    if (argument < cursor->arguments.size()) sqlite3_result_value(ctx, cursor->arguments[argument]);
    return SQLITE_OK;
  }
  const Cell& cell = cursor->result->at(cursor->row, column);
  if (const auto* i = std::get_if<long long>(&cell)) {
    sqlite3_result_int64(ctx, *i);
  } else if (const auto* d = std::get_if<double>(&cell)) {
    sqlite3_result_double(ctx, *d);
  } else if (const auto* s = std::get_if<std::string>(&cell)) {
    sqlite3_result_text64(ctx, s->data(), s->size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  } else {
    sqlite3_result_null(ctx);
  }
  return SQLITE_OK;
}

int x_rowid(sqlite3_vtab_cursor* base, sqlite3_int64* rowid) {
  *rowid = reinterpret_cast<Cursor*>(base)->row;
  return SQLITE_OK;
}

sqlite3_module make_module() {
  sqlite3_module module;
  std::memset(&module, 0, sizeof module);
  module.iVersion = 0;
  module.xCreate = nullptr;  // eponymous-only: no CREATE VIRTUAL TABLE
  module.xConnect = x_connect;
  module.xBestIndex = x_best_index;
  module.xDisconnect = x_disconnect;
  module.xDestroy = x_disconnect;
  module.xOpen = x_open;
  module.xClose = x_close;
  module.xFilter = x_filter;
  module.xNext = x_next;
  module.xEof = x_eof;
  module.xColumn = x_column;
  module.xRowid = x_rowid;
  return module;
}

const sqlite3_module kModule = make_module();

}  // namespace

void TableResult::add_row(std::vector<Cell> row) {
  for (auto& cell : row) cells_.push_back(std::move(cell));
}

int register_table_function(sqlite3* db, const TableFunction* function) {
  return sqlite3_create_module_v2(db, function->name, &kModule, const_cast<TableFunction*>(function), nullptr);
}

}  // namespace railcm::ext
