#include "ext/connection_catalogue.hpp"

#include "ext/sql_exec.hpp"
#include "ext/train_catalogue_store.hpp"

namespace railcm::ext {

std::shared_ptr<const TrainCatalogue> connection_catalogue(const Call& call, sqlite3* db) {
  if (!has_train_catalogue(db)) return shipped_train_catalogue();
  auto loaded = std::make_shared<LoadedCatalogue>();
  const Status s = load_train_catalogue(db, *loaded);
  if (!s.ok()) call.fail("reading the train catalogue: " + sql_message(s.message()));
  for (const std::string& why : loaded->skipped) {
    sqlite3_log(SQLITE_WARNING, "%s: train catalogue row left out: %s", call.function(), why.c_str());
  }
  return std::shared_ptr<const TrainCatalogue>(loaded, &loaded->catalogue);
}

}  // namespace railcm::ext
