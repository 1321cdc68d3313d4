// The train catalogue (tables vehicle_types and train_types, sql/migrations/013_train_types.sql)
// read from a database, or the one railcm ships when a database has none. Plain SQLite C API,
// so that the synthesizer and the benchmarks read the same catalogue as the extension.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <sqlite3.h>

#include "core/monitor/train_catalogue.hpp"

namespace railcm::ext {

struct LoadedCatalogue {
  TrainCatalogue catalogue;
  std::vector<std::string> skipped;  // one message per row left out, naming it and why
};

// The database's catalogue; a row that cannot be read (malformed JSON, a bad value, a vehicle
// type no row defines) is left out and said why in `skipped`: its trains come out 'unknown'.
// Fails (SQLite's message) only when the tables cannot be queried.
Status load_train_catalogue(sqlite3* db, LoadedCatalogue& out);

// The shipped catalogue: migration 13's rows, read once into a private in-memory database.
std::shared_ptr<const TrainCatalogue> shipped_train_catalogue();

// Whether db has the catalogue's tables (in its main schema).
bool has_train_catalogue(sqlite3* db);

}  // namespace railcm::ext
