// Rewrites crossing_forecasts (migration 17): for every sensor and enabled level or baseline
// rule, the trend of the rule's metric since the crossing's last intervention and when it
// reaches the rule's level (core/monitor/level_crossing_forecast.hpp). Called by cm_refresh()
// inside its transaction, after the alert rules are evaluated.
#pragma once

#include "ext/sql_function.hpp"

namespace railcm::ext {

// Returns how many rows were written.
long long refresh_forecasts(const Call& call, sqlite3* db);

}  // namespace railcm::ext
