// The train catalogue that a function recognises trains with on a connection.
#pragma once

#include <memory>

#include "core/monitor/train_catalogue.hpp"
#include "ext/sql_function.hpp"

namespace railcm::ext {

// The database's own catalogue (tables vehicle_types and train_types) when it has one, else the
// one railcm ships. A row that cannot be read is left out (its trains come out 'unknown') and
// said why through sqlite3_log, SQLITE_WARNING; a catalogue that cannot be queried fails the call.
std::shared_ptr<const TrainCatalogue> connection_catalogue(const Call& call, sqlite3* db);

}  // namespace railcm::ext
