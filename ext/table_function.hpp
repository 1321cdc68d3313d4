// Table-valued functions as eponymous virtual tables (the pattern of SQLite's ext/misc/series.c):
//   SELECT i, t, value FROM ts_each(signal, 2000);
// A TableFunction names its output columns and its arguments (hidden columns). Its `produce`
// body decodes the arguments through Call (so errors read like those of scalar functions) and
// fills a TableResult with every row; rows are computed once per xFilter, then served. A body
// that reads the database gets the connection from call.db().
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "ext/sql_function.hpp"

namespace railcm::ext {

using Cell = std::variant<std::monostate, long long, double, std::string>;

class TableResult {
 public:
  explicit TableResult(int n_columns) : n_columns_(n_columns) {}
  void add_row(std::vector<Cell> row);  // row.size() must equal the column count
  long long rows() const { return static_cast<long long>(cells_.size()) / n_columns_; }
  const Cell& at(long long row, int column) const { return cells_[row * n_columns_ + column]; }

 private:
  int n_columns_;
  std::vector<Cell> cells_;
};

struct TableFunction {
  const char* name;
  const char* columns;    // "i INTEGER, t REAL, value REAL"
  std::vector<const char*> arguments;  // hidden columns, in call order
  int min_args;           // the first min_args arguments are required
  void (*produce)(Call& call, TableResult& out);
  int flags;              // kPure or kDirectOnly (the latter becomes SQLITE_VTAB_DIRECTONLY)
};

int register_table_function(sqlite3* db, const TableFunction* function);

}  // namespace railcm::ext
