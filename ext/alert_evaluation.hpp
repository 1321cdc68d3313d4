// Evaluating alert_rules into alert episodes (sql/migrations/003_alerts.sql), day by day of
// data time: for every UTC day since the last evaluation, as of its end, and for the current
// partial day as of its latest passage; but no day at or after a passage that has no current
// metrics yet (one ingested during the refresh), which the next refresh evaluates. Called by
// cm_refresh() inside its own transaction, in which it also writes each episode's events
// (opened, escalated, closed: alert_events, and by its trigger notification_outbox).
#pragma once

#include <string>
#include <vector>

#include "ext/sql_function.hpp"

namespace railcm::ext {

// A sensor the rules are evaluated on (and forecast for), with its crossing.
struct MonitoredSensor {
  std::string crossing, sensor;
};
// Every sensor of a crossing in `crossings`, by crossing and sensor id.
std::vector<MonitoredSensor> monitored_sensors(const Call& call, sqlite3* db);

struct AlertCounts {
  long long opened = 0, closed = 0;
};

AlertCounts evaluate_alerts(const Call& call, sqlite3* db);

}  // namespace railcm::ext
