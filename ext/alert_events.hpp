// An alert's history (alert_events, sql/migrations/015_alert_events.sql): one row per event,
// written in the caller's transaction; the table's trigger queues it in notification_outbox for
// every channel that takes its severity, in the same transaction. Used by the rule evaluation
// (opened, escalated, closed) and by cm_alert_ack / cm_alert_comment.
#pragma once

#include <optional>
#include <string>

#include "ext/sql_function.hpp"

namespace railcm::ext {

struct AlertEvent {
  long long alert_id = 0;
  const char* kind = "opened";          // opened, escalated, acknowledged, commented, closed
  double t = 0;                         // Unix s: data time for opened/escalated/closed, else wall clock
  std::optional<std::string> who, comment;
  std::optional<std::string> severity;  // escalated: the higher severity; otherwise the alert's
  std::optional<long long> escalated_by;
};

// The wall-clock time, Unix s.
double wall_clock_now();

// Writes the event, copying the alert's crossing, sensor, rule, value, threshold and unit as they
// are now; returns its event_id. The alert must exist.
long long record_alert_event(const Call& call, sqlite3* db, const AlertEvent& event);

// After an alert of `crossing` opened with `severity`: if that is higher than every other open
// alert of the crossing had, writes an 'escalated' event on each of those (t the opening's data
// time). Returns how many.
long long record_escalations(const Call& call, sqlite3* db, long long opened_alert, const std::string& crossing,
                             const std::string& severity, double t);

}  // namespace railcm::ext
