#include "ext/train_catalogue_store.hpp"

// Inside the extension, SQLite is called through the loader's API table; the synthesizer and the
// benchmarks link SQLite itself (RAILCM_SQLITE_DIRECT).
#ifndef RAILCM_SQLITE_DIRECT
#include <sqlite3ext.h>
SQLITE_EXTENSION_INIT3
#endif

#include <cmath>
#include <mutex>

#include "core/format.hpp"
#include "ext/sql_sources.hpp"

namespace railcm::ext {
namespace {

// A prepared statement that finalizes itself and remembers its last result code.
class Query {
 public:
  Query(sqlite3* db, const char* sql) : db_(db) { rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Query() { sqlite3_finalize(stmt_); }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  void bind(const std::string& text) {
    if (ok()) rc_ = sqlite3_bind_text(stmt_, 1, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
  }
  bool step() {
    if (!ok()) return false;
    rc_ = sqlite3_step(stmt_);
    return rc_ == SQLITE_ROW;
  }
  bool ok() const { return rc_ == SQLITE_OK || rc_ == SQLITE_ROW || rc_ == SQLITE_DONE; }
  Status status() const { return ok() ? Status::Ok() : Status::Error(sqlite3_errmsg(db_)); }
  std::string text(int col) const {
    const unsigned char* s = sqlite3_column_text(stmt_, col);
    return s ? std::string(reinterpret_cast<const char*>(s), static_cast<size_t>(sqlite3_column_bytes(stmt_, col))) : "";
  }
  bool is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  // A REAL or INTEGER column as a double; NaN for any other type.
  double number(int col) const {
    const int t = sqlite3_column_type(stmt_, col);
    return t == SQLITE_INTEGER || t == SQLITE_FLOAT ? sqlite3_column_double(stmt_, col) : NAN;
  }
  // An INTEGER column within ±1e6, else `bad`.
  int small_int(int col, int bad = -1) const {
    if (sqlite3_column_type(stmt_, col) != SQLITE_INTEGER) return bad;
    const long long v = sqlite3_column_int64(stmt_, col);
    return v >= -1000000 && v <= 1000000 ? static_cast<int>(v) : bad;
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_ = SQLITE_OK;
};

// The JSON columns are checked here, one row at a time, so that a malformed row is named and
// left out rather than failing every query over the table.
// The rows are read up to one past the catalogue's limits, so that a table of any size costs
// only that much (add_vehicle and add_train refuse the one past, once).
const std::string kVehicles =
    "SELECT vehicle_type_id, length, axle_load, axles, coalesce(json_valid(axles) AND json_type(axles) = 'array', 0) "
    "FROM vehicle_types ORDER BY vehicle_type_id LIMIT " + std::to_string(kMaxCatalogueVehicles + 1);
constexpr const char* kAxles = "SELECT json_type(value) IN ('integer', 'real'), value FROM json_each(?1) ORDER BY key";
const std::string kTrains =
    "SELECT train_type_id, category, formation, reference_vehicle, reference_bogie, max_speed, "
    "coalesce(json_valid(formation) AND json_type(formation) = 'object', 0) FROM train_types ORDER BY train_type_id "
    "LIMIT " + std::to_string(kMaxCatalogueTrains + 1);
constexpr const char* kUnits =
    "SELECT json_type(?1, '$.units') = 'array' AND json_array_length(?1, '$.units') = 2, "
    "json_extract(?1, '$.units[0]'), json_extract(?1, '$.units[1]'), json_type(?1, '$.groups') = 'array'";
constexpr const char* kGroups =
    "SELECT json_type(value, '$.count') = 'array' AND json_array_length(value, '$.count') = 2 "
    "AND json_type(value, '$.vehicles') = 'array', "
    "json_extract(value, '$.count[0]'), json_extract(value, '$.count[1]'), value "
    "FROM json_each(?1, '$.groups') ORDER BY key";
constexpr const char* kGroupVehicles = "SELECT type = 'text', value FROM json_each(?1, '$.vehicles') ORDER BY key";

// A vehicle row's axles; false when one is not a number.
bool read_axles(sqlite3* db, const std::string& json, std::vector<double>& axles) {
  Query q(db, kAxles);
  q.bind(json);
  while (q.step()) {
    if (q.small_int(0) != 1) return false;
    axles.push_back(q.number(1));
    if (axles.size() > static_cast<size_t>(kMaxVehicleAxles)) return true;  // add_vehicle says so
  }
  return q.ok();
}

// A formation's groups into row; the reason when it cannot be read.
std::string read_formation(sqlite3* db, const std::string& json, TrainTypeRow& row) {
  Query units(db, kUnits);
  units.bind(json);
  if (!units.step() || units.small_int(0) != 1 || units.small_int(3) != 1) {
    return "formation needs \"units\": [min, max] and \"groups\": [...]";
  }
  row.min_units = units.small_int(1), row.max_units = units.small_int(2);
  Query groups(db, kGroups);
  groups.bind(json);
  while (groups.step()) {
    if (row.groups.size() > static_cast<size_t>(kMaxGroupsPerUnit)) break;  // add_train says so
    if (groups.small_int(0) != 1) return "each group needs \"vehicles\": [...] and \"count\": [min, max]";
    TrainTypeRow::Group g;
    g.min_count = groups.small_int(1), g.max_count = groups.small_int(2);
    Query vehicles(db, kGroupVehicles);
    vehicles.bind(groups.text(3));
    while (vehicles.step() && g.vehicles.size() <= static_cast<size_t>(kMaxGroupVehicles)) {
      if (vehicles.small_int(0) != 1) return "a group's vehicles are vehicle_type_id texts";
      g.vehicles.push_back(vehicles.text(1));
    }
    if (!vehicles.ok()) return vehicles.status().message();
    row.groups.push_back(std::move(g));
  }
  return groups.ok() ? "" : groups.status().message();
}

}  // namespace

bool has_train_catalogue(sqlite3* db) {
  Query q(db,
          "SELECT count(*) FROM main.sqlite_schema WHERE type = 'table' AND name IN ('vehicle_types', 'train_types')");
  return q.step() && q.small_int(0) == 2;
}

Status load_train_catalogue(sqlite3* db, LoadedCatalogue& out) {
  out = LoadedCatalogue();
  {
    Query q(db, kVehicles.c_str());
    while (q.step()) {
      VehicleType v;
      v.id = q.text(0);
      v.length = q.number(1);
      v.axle_load = q.number(2);
      Status s = Status::Ok();
      if (q.small_int(4) != 1 || !read_axles(db, q.text(3), v.axles)) {
        s = Status::Error("vehicle type " + quoted_excerpt(v.id) + ": axles must be a JSON array of numbers (m)");
      } else {
        s = out.catalogue.add_vehicle(std::move(v));
      }
      if (!s.ok()) out.skipped.push_back(s.message());
    }
    RAILCM_RETURN_IF_ERROR(q.status());
  }
  Query q(db, kTrains.c_str());
  while (q.step()) {
    TrainTypeRow row;
    row.id = q.text(0);
    row.category = q.text(1);
    row.reference_vehicle = q.text(3);
    row.reference_bogie = q.text(4);
    row.max_speed = q.number(5);
    std::string why = q.small_int(6) == 1 ? read_formation(db, q.text(2), row) : "formation must be a JSON object";
    const Status s = why.empty() ? out.catalogue.add_train(row)
                                 : Status::Error("train type " + quoted_excerpt(row.id) + ": " + why);
    if (!s.ok()) out.skipped.push_back(s.message());
  }
  return q.status();
}

std::shared_ptr<const TrainCatalogue> shipped_train_catalogue() {
  static std::once_flag once;
  static std::shared_ptr<const TrainCatalogue> shipped;
  std::call_once(once, [] {
    auto catalogue = std::make_shared<TrainCatalogue>();
    sqlite3* db = nullptr;
    if (sqlite3_open_v2(":memory:", &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_MEMORY, nullptr) == SQLITE_OK) {
      for (const SqlMigration& m : kMigrations) {
        if (std::string_view(m.name).find("train_types") == std::string_view::npos) continue;
        sqlite3_exec(db, m.sql, nullptr, nullptr, nullptr);
      }
      LoadedCatalogue loaded;
      if (load_train_catalogue(db, loaded).ok()) *catalogue = std::move(loaded.catalogue);
    }
    sqlite3_close(db);
    shipped = std::move(catalogue);
  });
  return shipped;
}

}  // namespace railcm::ext
