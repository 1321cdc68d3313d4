// Alert events (ext/alert_events.hpp) and the SQL functions that write them by hand:
//   cm_alert_ack(alert_id, who [, comment]) -> 1: an 'acknowledged' event (of an open or a
//     closed alert); alerts.acknowledged_at / acknowledged_by keep the first acknowledgement.
//   cm_alert_comment(alert_id, who, comment) -> 1: a 'commented' event.
// Both write the event and its outbox rows in one savepoint (inside the caller's transaction, or
// committed on its own), leave the alert's episode as it is (it still closes by its rule's
// hysteresis), and are SQLITE_DIRECTONLY. NULL in any argument gives NULL and writes nothing.
#include "ext/alert_events.hpp"

#include <chrono>
#include <string>
#include <vector>

#include "ext/functions.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr size_t kMaxWhoBytes = 200;
constexpr size_t kMaxCommentBytes = 10000;

// The rank of a severity, as SQL (info 1 < warning 2 < critical 3).
std::string severity_rank_sql(const std::string& expr) {
  return "(CASE " + expr + " WHEN 'critical' THEN 3 WHEN 'warning' THEN 2 ELSE 1 END)";
}

void bind_optional_text(sqlite3_stmt* q, int i, const std::optional<std::string>& v) {
  if (v) {
    sqlite3_bind_text(q, i, v->c_str(), static_cast<int>(v->size()), SQLITE_TRANSIENT);
  } else {
    sqlite3_bind_null(q, i);
  }
}

// A text argument for the history: valid UTF-8 without NUL, within max_bytes; `who` also without
// control characters and not blank.
std::string note_text(const Call& call, int i, const char* name, size_t max_bytes, bool required) {
  const std::string_view text = call.text(i, name);
  if (text.size() > max_bytes) {
    call.fail_arg(i, name, "holds " + std::to_string(text.size()) + " bytes, above the maximum of " +
                               std::to_string(max_bytes), SQLITE_TOOBIG);
  }
  if (message_text(text) != text) call.fail_arg(i, name, "must be valid UTF-8 without NUL, found '" +
                                                             message_text(text) + "'");
  bool blank = true;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 && (std::string_view(name) == "who" || (c != '\n' && c != '\t' && c != '\r'))) {
      call.fail_arg(i, name, "must not hold control characters, found byte " + std::to_string(u));
    }
    if (c != ' ' && c != '\n' && c != '\t' && c != '\r') blank = false;
  }
  if (required && blank) call.fail_arg(i, name, "must not be empty, found '" + std::string(text) + "'");
  return std::string(text);
}

// kind 'acknowledged' or 'commented'.
void alert_note(Call& call, const char* kind) {
  sqlite3* db = call.db();
  const bool ack = std::string_view(kind) == "acknowledged";
  const long long alert_id = call.integer(0, "alert_id");
  const std::string who = note_text(call, 1, "who", kMaxWhoBytes, true);
  std::optional<std::string> comment;
  if (call.has(2)) {
    comment = note_text(call, 2, "comment", kMaxCommentBytes, !ack);
    if (ack && comment->find_first_not_of(" \n\t\r") == std::string::npos) comment.reset();  // '' : none
  }
  const MinimumBusyTimeout busy(call, db);
  Savepoint savepoint(call, db, std::string("railcm_") + call.function());
  {
    Statement q(call, db, "SELECT 1 FROM alerts WHERE alert_id = ?1");
    sqlite3_bind_int64(q.get(), 1, alert_id);
    if (!q.step()) call.fail_arg(0, "alert_id", "= " + std::to_string(alert_id) + " names no alert (alerts.alert_id)");
  }
  const double now = wall_clock_now();
  AlertEvent event;
  event.alert_id = alert_id;
  event.kind = kind;
  event.t = now;
  event.who = who;
  event.comment = comment;
  record_alert_event(call, db, event);
  if (ack) {
    Statement q(call, db,
                "UPDATE alerts SET acknowledged_by = CASE WHEN acknowledged_at IS NULL THEN ?2 ELSE acknowledged_by END, "
                "acknowledged_at = coalesce(acknowledged_at, ?3) WHERE alert_id = ?1");
    sqlite3_bind_int64(q.get(), 1, alert_id);
    sqlite3_bind_text(q.get(), 2, who.c_str(), static_cast<int>(who.size()), SQLITE_TRANSIENT);
    sqlite3_bind_double(q.get(), 3, now);
    q.step();
  }
  savepoint.release();
  call.result_int(1);
}

void cm_alert_ack(Call& call) { alert_note(call, "acknowledged"); }
void cm_alert_comment(Call& call) { alert_note(call, "commented"); }

}  // namespace

double wall_clock_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

long long record_alert_event(const Call& call, sqlite3* db, const AlertEvent& event) {
  Statement q(call, db,
              "INSERT INTO alert_events (alert_id, kind, t, recorded_at, who, comment, severity, escalated_by, "
              "crossing_id, sensor_id, train_type, rule_id, rule_name, alert_open, value, threshold, unit) "
              "SELECT a.alert_id, ?2, ?3, ?4, ?5, ?6, coalesce(?7, a.severity), ?8, a.crossing_id, a.sensor_id, "
              "a.train_type, a.rule_id, r.name, a.closed_at IS NULL, "
              "CASE ?2 WHEN 'opened' THEN a.value WHEN 'escalated' THEN NULL ELSE a.last_value END, a.threshold, a.unit "
              "FROM alerts AS a LEFT JOIN alert_rules AS r USING (rule_id) WHERE a.alert_id = ?1");
  sqlite3_bind_int64(q.get(), 1, event.alert_id);
  sqlite3_bind_text(q.get(), 2, event.kind, -1, SQLITE_STATIC);
  sqlite3_bind_double(q.get(), 3, event.t);
  sqlite3_bind_double(q.get(), 4, wall_clock_now());
  bind_optional_text(q.get(), 5, event.who);
  bind_optional_text(q.get(), 6, event.comment);
  bind_optional_text(q.get(), 7, event.severity);
  if (event.escalated_by) {
    sqlite3_bind_int64(q.get(), 8, *event.escalated_by);
  } else {
    sqlite3_bind_null(q.get(), 8);
  }
  q.step();
  if (sqlite3_changes(db) != 1) {
    call.fail("alert_events: alert " + std::to_string(event.alert_id) + " is not in alerts", SQLITE_CONSTRAINT);
  }
  return sqlite3_last_insert_rowid(db);
}

long long record_escalations(const Call& call, sqlite3* db, long long opened_alert, const std::string& crossing,
                             const std::string& severity, double t) {
  // The open alerts of the crossing below the new severity, when none of the others is at it or above.
  Statement q(call, db,
              "SELECT alert_id FROM alerts WHERE crossing_id = ?1 AND closed_at IS NULL AND alert_id <> ?2 AND " +
                  severity_rank_sql("severity") + " < " + severity_rank_sql("?3") +
                  " AND NOT EXISTS (SELECT 1 FROM alerts WHERE crossing_id = ?1 AND closed_at IS NULL "
                  "AND alert_id <> ?2 AND " + severity_rank_sql("severity") + " >= " + severity_rank_sql("?3") +
                  ") ORDER BY alert_id");
  sqlite3_bind_text(q.get(), 1, crossing.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(q.get(), 2, opened_alert);
  sqlite3_bind_text(q.get(), 3, severity.c_str(), -1, SQLITE_TRANSIENT);
  std::vector<long long> lower;
  while (q.step()) lower.push_back(sqlite3_column_int64(q.get(), 0));
  for (const long long alert_id : lower) {
    AlertEvent event;
    event.alert_id = alert_id;
    event.kind = "escalated";
    event.t = t;
    event.severity = severity;
    event.escalated_by = opened_alert;
    record_alert_event(call, db, event);
  }
  return static_cast<long long>(lower.size());
}

const std::vector<ScalarFunction>& alert_functions() {
  static const std::vector<ScalarFunction> table = {
      {"cm_alert_ack", guarded<cm_alert_ack>, 2, 3, kDirectOnly},
      {"cm_alert_comment", guarded<cm_alert_comment>, 3, 3, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
