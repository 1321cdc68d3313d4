#include "ext/alert_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "core/recording_limits.hpp"
#include "core/version.hpp"
#include "ext/alert_events.hpp"
#include "ext/passage_sql.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr double kDay = 86400.0;
constexpr double kComparableSpeedBand = 0.05;  // as the rollups (refresh_function.cpp)

struct Rule {
  long long id;
  std::string crossing, kind, metric, severity;
  double threshold, window, hysteresis, baseline;
  long long min_passages;
  std::string type;  // the train type compared; empty: every train (silence and saturation only)
};

// Where a rule is evaluated: one sensor of one crossing.
using Target = MonitoredSensor;

std::optional<double> median(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool is_metric(const std::string& m) {
  for (const char* name : {"c_u", "c_v", "c_a", "peak_u", "peak_v", "peak_a"}) {
    if (m == name) return true;
  }
  return false;
}

struct Evaluation {
  std::optional<double> value;
  double window_start = 0, window_end = 0;
  long long passages = 0;
};

// Rows of one sensor and train type (t_start ascending) over a span of time: the comparable
// passages' values of a metric, or every passage's saturated flag. Each day's window is a slice
// of the span, instead of a query reading the same weeks of rows again every day (a year at 100
// passages a day: 2.5 million rows read for the default rules, against about 0.1 million). A
// slice holds the rows the window's own query returns, in its order (the index on sensor_id,
// t_start), so every value is the same.
struct Series {
  double from = INFINITY, to = -INFINITY;  // holds every row with from < t_start <= to
  std::vector<double> times, values;
  bool covers(double t0, double t1) const { return from <= t0 && t1 <= to; }
  // [lo, hi): the rows with t0 < t_start <= t1.
  std::pair<long, long> slice(double t0, double t1) const {
    const auto lo = std::upper_bound(times.begin(), times.end(), t0);
    return {lo - times.begin(), std::upper_bound(lo, times.end(), t1) - times.begin()};
  }
};

// Days of rows a span holds beyond the longest window: windows move a day per evaluated day, so
// a span is read again every kSpanSlackDays days.
constexpr double kSpanSlackDays = 64;

class Evaluator {
 public:
  // longest_window_days: no window of a rule is longer (windows end at the evaluated instant).
  Evaluator(const Call& call, sqlite3* db, double longest_window_days)
      : call_(call), db_(db), span_back_(longest_window_days * kDay) {}

  Evaluation evaluate(const Rule& rule, const Target& target, double t) {
    const std::string& crossing = target.crossing;
    const Key key{target.sensor, rule.type};
    Evaluation e;
    e.window_end = t;
    const double since = last_intervention(crossing, t);
    e.window_start = std::max(t - rule.window * kDay, since);
    if (rule.kind == "silence") {
      const std::optional<double> last = last_passage(key, t);
      if (!last) return e;
      e.value = t - *last;
      e.window_start = *last;
      return e;
    }
    if (rule.kind == "saturation") {
      e.window_start = t - rule.window * kDay;
      const Series& s = saturation(key, e.window_start, t);
      const auto [lo, hi] = s.slice(e.window_start, t);
      e.passages = hi - lo;
      double saturated = 0;  // as total(saturated): the flags are 0 and 1, summed exactly in any order
      for (long k = lo; k < hi; ++k) saturated += s.values[static_cast<size_t>(k)];
      if (e.passages >= rule.min_passages) e.value = saturated / static_cast<double>(e.passages);
      return e;
    }
    std::vector<double> times, values;
    window(rule.metric, target, rule.type, e.window_start, t, times, values);
    e.passages = static_cast<long long>(values.size());
    if (e.passages < rule.min_passages) return e;
    if (rule.kind == "level") {
      e.value = median(values);
    } else if (rule.kind == "trend") {
      const double n = static_cast<double>(times.size());
      double mt = 0, mv = 0;
      for (size_t k = 0; k < times.size(); ++k) mt += times[k] / n, mv += values[k] / n;
      double stt = 0, stv = 0;
      for (size_t k = 0; k < times.size(); ++k) stt += (times[k] - mt) * (times[k] - mt), stv += (times[k] - mt) * (values[k] - mv);
      if (stt > 0) e.value = stv / stt * 30 * kDay;
    } else if (rule.kind == "baseline") {
      const double base_start = std::isfinite(since) ? since : first_passage(target.sensor).value_or(t);
      const double base_end = base_start + rule.baseline * kDay;
      if (e.window_start < base_end) return Evaluation{std::nullopt, e.window_start, t, 0};
      const std::vector<double>& base_values = baseline(rule.metric, target, rule.type, base_start, base_end);
      const auto base = median(base_values);
      if (static_cast<long long>(base_values.size()) >= rule.min_passages && base && *base > 0) {
        e.value = *median(values) / *base;
      }
    }
    return e;
  }

 private:
  using Key = std::pair<std::string, std::string>;  // sensor, train type (empty: every train)

  // ?1 the sensor, ?2 and ?3 the times, ?4 the train type when the rule has one.
  void bind(Statement& q, const Key& key, double t0, double t1) {
    q.reset();
    sqlite3_bind_text(q.get(), 1, key.first.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(q.get(), 2, t0);
    sqlite3_bind_double(q.get(), 3, t1);
    if (!key.second.empty()) sqlite3_bind_text(q.get(), 4, key.second.c_str(), -1, SQLITE_TRANSIENT);
  }
  // The passages of the key's sensor (alias p), and of its train type when it has one.
  static std::string of_key(const Key& key) {
    return key.second.empty() ? "p.sensor_id = ?1"
                              : "p.sensor_id = ?1 AND EXISTS (SELECT 1 FROM passage_metrics AS k "
                                "WHERE k.passage_id = p.passage_id AND k.train_type = ?4)";
  }
  double last_intervention(const std::string& crossing, double t) {
    Statement q(call_, db_, "SELECT max(t) FROM maintenance_log WHERE crossing_id = ?1 AND t <= ?2");
    sqlite3_bind_text(q.get(), 1, crossing.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(q.get(), 2, t);
    q.step();
    return sqlite3_column_type(q.get(), 0) == SQLITE_NULL ? -INFINITY : sqlite3_column_double(q.get(), 0);
  }
  std::optional<double> last_passage(const Key& key, double t) {
    Statement q(call_, db_, "SELECT max(p.t_start) FROM passages AS p WHERE " + of_key(key) + " AND p.t_start <= ?3");
    bind(q, key, t, t);
    q.step();
    if (sqlite3_column_type(q.get(), 0) == SQLITE_NULL) return std::nullopt;
    return sqlite3_column_double(q.get(), 0);
  }
  std::optional<double> first_passage(const std::string& sensor) {
    Statement q(call_, db_, "SELECT min(t_start) FROM passages WHERE sensor_id = ?1");
    sqlite3_bind_text(q.get(), 1, sensor.c_str(), -1, SQLITE_TRANSIENT);
    q.step();
    if (sqlite3_column_type(q.get(), 0) == SQLITE_NULL) return std::nullopt;
    return sqlite3_column_double(q.get(), 0);
  }
  // The comparable passages' times and values of `metric` with t0 < t_start <= t1 (a window
  // ending at the evaluated instant t1), from the sensor's span.
  void window(const std::string& metric, const Target& target, const std::string& type, double t0, double t1,
              std::vector<double>& times, std::vector<double>& values) {
    Series& s = window_spans_[{metric, target.sensor, type}];
    if (!s.covers(t0, t1)) {
      s = Series();
      s.from = std::min(t0, t1 - span_back_);
      s.to = t1 + kSpanSlackDays * kDay;
      comparable(metric, target, type, s.from, s.to, s.times, s.values);
    }
    const auto [lo, hi] = s.slice(t0, t1);
    times.assign(s.times.begin() + lo, s.times.begin() + hi);
    values.assign(s.values.begin() + lo, s.values.begin() + hi);
  }
  // The comparable values of the baseline period (t0, t1]: the same period for every day until
  // the next intervention, so read once for it.
  const std::vector<double>& baseline(const std::string& metric, const Target& target, const std::string& type,
                                      double t0, double t1) {
    Series& s = baseline_periods_[{metric, target.sensor, type}];
    if (s.from != t0 || s.to != t1) {
      s = Series();
      comparable(metric, target, type, t0, t1, s.times, s.values);
      s.from = t0;
      s.to = t1;
    }
    return s.values;
  }
  // Every passage's saturated flag over a span holding (t0, t1].
  const Series& saturation(const Key& key, double t0, double t1) {
    Series& s = saturation_spans_[key];
    if (!s.covers(t0, t1)) {
      s = Series();
      s.from = std::min(t0, t1 - span_back_);
      s.to = t1 + kSpanSlackDays * kDay;
      Statement q(call_, db_,
              "SELECT p.t_start, m.saturated FROM passages AS p JOIN passage_metrics AS m USING (passage_id) "
              "WHERE p.sensor_id = ?1 AND p.t_start > ?2 AND p.t_start <= ?3" +
                  std::string(key.second.empty() ? "" : " AND m.train_type = ?4") + " ORDER BY p.t_start");
      bind(q, key, s.from, s.to);
      while (q.step()) {
        s.times.push_back(sqlite3_column_double(q.get(), 0));
        s.values.push_back(sqlite3_column_double(q.get(), 1));
      }
    }
    return s;
  }
  // The type's reference speed at the crossing, once per pair; none: nothing is comparable.
  std::optional<double> reference_speed(const std::string& crossing, const std::string& type) {
    const auto [at, added] = reference_speeds_.try_emplace({crossing, type});
    if (added) {
      Statement q(call_, db_, "SELECT " + reference_speed_sql("?1", "?2"));
      sqlite3_bind_text(q.get(), 1, crossing.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(q.get(), 2, type.c_str(), -1, SQLITE_TRANSIENT);
      q.step();
      const double speed = sqlite3_column_double(q.get(), 0);
      if (sqlite3_column_type(q.get(), 0) != SQLITE_NULL && speed > 0) at->second = speed;
    }
    return at->second;
  }
  void comparable(const std::string& metric, const Target& target, const std::string& type, double t0, double t1,
                  std::vector<double>& times, std::vector<double>& values) {
    if (!is_metric(metric)) call_.fail("alerts: unknown metric '" + metric + "'");
    const std::optional<double> reference = reference_speed(target.crossing, type);
    if (!reference) return;
    Statement q(call_, db_,
            "SELECT p.t_start, m." + metric + " FROM passages AS p JOIN passage_metrics AS m USING (passage_id) "
            "WHERE p.sensor_id = ?1 AND p.t_start > ?2 AND p.t_start <= ?3 "
            "AND m.saturated = 0 AND m.train_type = ?4 AND m." + metric + " IS NOT NULL "
            "AND abs(m.speed / ?5 - 1) <= " + std::to_string(kComparableSpeedBand) + " ORDER BY p.t_start");
    bind(q, {target.sensor, type}, t0, t1);
    sqlite3_bind_double(q.get(), 5, *reference);
    while (q.step()) {
      times.push_back(sqlite3_column_double(q.get(), 0));
      values.push_back(sqlite3_column_double(q.get(), 1));
    }
  }

  const Call& call_;
  sqlite3* db_;
  const double span_back_;  // s
  std::map<std::tuple<std::string, std::string, std::string>, Series> window_spans_,
      baseline_periods_;  // by metric, sensor, type
  std::map<Key, Series> saturation_spans_;
  std::map<std::pair<std::string, std::string>, std::optional<double>> reference_speeds_;  // by crossing, type
};

std::vector<Rule> load_rules(const Call& call, sqlite3* db) {
  std::vector<Rule> rules;
  Statement q(call, db,
          "SELECT rule_id, coalesce(crossing_id, ''), kind, coalesce(metric, ''), severity, threshold, window_days, "
          "hysteresis, baseline_days, min_passages, train_type FROM alert_rules WHERE enabled ORDER BY rule_id");
  while (q.step()) {
    auto text = [&](int c) { return std::string(reinterpret_cast<const char*>(sqlite3_column_text(q.get(), c))); };
    rules.push_back({sqlite3_column_int64(q.get(), 0), text(1), text(2), text(3), text(4),
                     sqlite3_column_double(q.get(), 5), sqlite3_column_double(q.get(), 6),
                     sqlite3_column_double(q.get(), 7), sqlite3_column_double(q.get(), 8),
                     sqlite3_column_int64(q.get(), 9), std::string()});
    if (sqlite3_column_type(q.get(), 10) != SQLITE_NULL) {
      rules.back().type = text(10);
      if (rules.back().type.empty()) {
        call.fail("alerts: alert_rules.train_type of rule " + std::to_string(rules.back().id) +
                  " is '': name a type, or NULL for every train (silence and saturation rules)", SQLITE_CONSTRAINT);
      }
    } else if (rules.back().kind != "silence" && rules.back().kind != "saturation") {
      // Indicators of different trains are not comparable (the CHECK of migration 14 says so too).
      call.fail("alerts: alert_rules.train_type of " + rules.back().kind + " rule " + std::to_string(rules.back().id) +
                " is NULL: an indicator rule compares one train type", SQLITE_CONSTRAINT);
    }
  }
  return rules;
}


// The instants at which the rules are evaluated: the end of every UTC day after `from`, up to
// last_complete, on which some crossing has a passage, and, for each silence rule and crossing,
// the first day end at which the silence since one of its passage days exceeds the threshold
// (the day such an alert would open on if every day were walked); then `in_progress`, the
// latest passage, for the day in progress. Days without data change no episode but a silence's,
// so the walk is bounded by the data, whatever the span of times.
std::vector<double> evaluation_instants(const Call& call, sqlite3* db, const std::vector<Rule>& rules,
                                        const std::string& in_range, double from, double last_complete,
                                        std::optional<double> in_progress) {
  std::set<double> instants;
  auto add = [&](double t) {
    if (t > from && t <= last_complete) instants.insert(t);
  };
  std::vector<const Rule*> silences;
  bool typed_silence = false;
  for (const Rule& rule : rules) {
    if (rule.kind == "silence" && std::isfinite(rule.threshold) && rule.threshold >= 0) {
      silences.push_back(&rule);
      typed_silence = typed_silence || !rule.type.empty();
    }
  }
  // Each sensor's last passage of each day (of each type, when a silence rule has one: the
  // latest of a day's types is its last passage of any type).
  Statement days(call, db,
                 typed_silence
                     ? "SELECT p.sensor_id, CAST(p.t_start / 86400 AS INTEGER) * 86400 AS day, max(p.t_start), "
                       "m.train_type FROM passages AS p LEFT JOIN passage_metrics AS m USING (passage_id) WHERE " +
                       in_range + " AND p.t_start > ?1 - ?2 GROUP BY p.sensor_id, day, m.train_type"
                     : "SELECT sensor_id, CAST(t_start / 86400 AS INTEGER) * 86400 AS day, max(t_start), NULL "
                       "FROM passages WHERE " + in_range + " AND t_start > ?1 - ?2 GROUP BY sensor_id, day");
  double longest_silence = 0;
  for (const Rule* rule : silences) longest_silence = std::max(longest_silence, rule->threshold + kDay);
  sqlite3_bind_double(days.get(), 1, from);
  sqlite3_bind_double(days.get(), 2, std::min(longest_silence, kMaxStartTime));
  while (days.step()) {
    const double day = sqlite3_column_double(days.get(), 1), last = sqlite3_column_double(days.get(), 2);
    const char* type = reinterpret_cast<const char*>(sqlite3_column_text(days.get(), 3));
    add(day + kDay);
    for (const Rule* rule : silences) {
      if (!rule->type.empty() && (!type || rule->type != type)) continue;
      const double opens = std::floor((last + rule->threshold) / kDay) * kDay + kDay;  // first day end past it
      if (opens < kMaxStartTime) add(opens);
    }
  }
  std::vector<double> out(instants.begin(), instants.end());
  if (in_progress && *in_progress > last_complete) out.push_back(*in_progress);  // not stored as done
  return out;
}

}  // namespace

std::vector<MonitoredSensor> monitored_sensors(const Call& call, sqlite3* db) {
  std::vector<MonitoredSensor> sensors;
  Statement q(call, db, "SELECT s.crossing_id, s.sensor_id FROM sensors AS s JOIN crossings USING (crossing_id) "
                        "ORDER BY s.crossing_id, s.sensor_id");
  while (q.step()) {
    sensors.push_back({reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0)),
                       reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 1))});
  }
  return sensors;
}

AlertCounts evaluate_alerts(const Call& call, sqlite3* db) {
  AlertCounts counts;
  const std::vector<Rule> rules = load_rules(call, db);
  const std::vector<Target> targets = monitored_sensors(call, db);
  // Only passages within the time limits take part: a row with a time in milliseconds or
  // 1e308 is its own failure (cm_refresh flags it), never a reason to walk centuries of days.
  const std::string in_range = start_time_within_limits_sql("t_start");
  Statement span(call, db, "SELECT min(t_start), max(t_start) FROM passages WHERE " + in_range);
  span.step();
  if (rules.empty() || sqlite3_column_type(span.get(), 0) == SQLITE_NULL) return counts;
  const double t_min = sqlite3_column_double(span.get(), 0), t_max = sqlite3_column_double(span.get(), 1);
  double last_complete = std::floor(t_max / kDay) * kDay;
  // A day is evaluated only once every passage up to its end has its metrics: one ingested while
  // the refresh ran (after it listed what to compute) holds back its own day and every later one,
  // until a refresh has computed it. Evaluated without it, the day would be done for good.
  Statement pending(call, db,
                    "SELECT min(p.t_start) FROM passages AS p LEFT JOIN passage_metrics AS m USING (passage_id) "
                    "WHERE (m.passage_id IS NULL OR m.method_version < ?1) AND " +
                        start_time_within_limits_sql("p.t_start") +
                    " AND NOT (m.passage_id IS NOT NULL AND " + kRecordingDropped + ")");  // dropped: stays as it is
  sqlite3_bind_int(pending.get(), 1, kMethodVersion);
  pending.step();
  const bool held_back = sqlite3_column_type(pending.get(), 0) != SQLITE_NULL;
  if (held_back) {
    // The last day end before the first such passage (a window ending at t holds t_start <= t).
    const double first = sqlite3_column_double(pending.get(), 0);
    double end = std::floor(first / kDay) * kDay;
    if (end >= first) end -= kDay;
    last_complete = std::min(last_complete, end);
  }
  double from = std::floor(t_min / kDay) * kDay;
  {
    Statement state(call, db, "SELECT max(evaluated_until) FROM alert_state");
    if (state.step() && sqlite3_column_type(state.get(), 0) != SQLITE_NULL) {
      const double until = sqlite3_column_double(state.get(), 0);
      if (start_time_within_limits(until)) from = until;  // else written by hand: start again
    }
  }
  const std::vector<double> instants = evaluation_instants(call, db, rules, in_range, from, last_complete,
                                                           held_back ? std::nullopt : std::optional<double>(t_max));

  double longest_window_days = 0;
  for (const Rule& rule : rules) longest_window_days = std::max(longest_window_days, rule.window);
  Evaluator evaluator(call, db, longest_window_days);
  Statement open_episode(call, db,
                         "SELECT alert_id FROM alerts WHERE rule_id = ?1 AND crossing_id = ?2 AND sensor_id = ?3 "
                         "AND closed_at IS NULL");
  Statement insert(call, db,
               "INSERT INTO alerts (rule_id, crossing_id, severity, opened_at, value, threshold, window_start, "
               "window_end, passages, last_value, sensor_id, train_type) "
               "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?5, ?10, ?11)");
  Statement update(call, db, "UPDATE alerts SET last_value = ?2, closed_at = ?3 WHERE alert_id = ?1");
  for (double t : instants) {
    for (const Rule& rule : rules) {
      for (const Target& target : targets) {
        const std::string& crossing = target.crossing;
        if (!rule.crossing.empty() && rule.crossing != crossing) continue;
        const Evaluation e = evaluator.evaluate(rule, target, t);
        if (!e.value) continue;  // too few passages: the episode state stands
        open_episode.reset();
        sqlite3_bind_int64(open_episode.get(), 1, rule.id);
        sqlite3_bind_text(open_episode.get(), 2, crossing.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(open_episode.get(), 3, target.sensor.c_str(), -1, SQLITE_TRANSIENT);
        const bool is_open = open_episode.step();
        const long long alert_id = is_open ? sqlite3_column_int64(open_episode.get(), 0) : 0;
        if (!is_open && *e.value > rule.threshold) {
          insert.reset();
          sqlite3_bind_int64(insert.get(), 1, rule.id);
          sqlite3_bind_text(insert.get(), 2, crossing.c_str(), -1, SQLITE_TRANSIENT);
          sqlite3_bind_text(insert.get(), 3, rule.severity.c_str(), -1, SQLITE_TRANSIENT);
          sqlite3_bind_double(insert.get(), 4, t);
          sqlite3_bind_double(insert.get(), 5, *e.value);
          sqlite3_bind_double(insert.get(), 6, rule.threshold);
          sqlite3_bind_double(insert.get(), 7, e.window_start);
          sqlite3_bind_double(insert.get(), 8, e.window_end);
          sqlite3_bind_int64(insert.get(), 9, e.passages);
          sqlite3_bind_text(insert.get(), 10, target.sensor.c_str(), -1, SQLITE_TRANSIENT);
          if (rule.type.empty()) {
            sqlite3_bind_null(insert.get(), 11);
          } else {
            sqlite3_bind_text(insert.get(), 11, rule.type.c_str(), -1, SQLITE_TRANSIENT);
          }
          insert.step();
          ++counts.opened;
          // Its history starts in this transaction (migration 15), and another alert of the
          // crossing below its severity is escalated.
          AlertEvent opened;
          opened.alert_id = sqlite3_last_insert_rowid(db);
          opened.kind = "opened";
          opened.t = t;
          record_alert_event(call, db, opened);
          record_escalations(call, db, opened.alert_id, crossing, rule.severity, t);
        } else if (is_open) {
          update.reset();
          sqlite3_bind_int64(update.get(), 1, alert_id);
          sqlite3_bind_double(update.get(), 2, *e.value);
          const bool closes = *e.value < rule.threshold * rule.hysteresis;
          if (closes) {
            sqlite3_bind_double(update.get(), 3, t);
            ++counts.closed;
          } else {
            sqlite3_bind_null(update.get(), 3);
          }
          update.step();
          if (closes) {
            AlertEvent closed;
            closed.alert_id = alert_id;
            closed.kind = "closed";
            closed.t = t;
            record_alert_event(call, db, closed);
          }
        }
      }
    }
  }
  exec_or_fail(call, db, "DELETE FROM alert_state");
  exec_or_fail(call, db, ("INSERT INTO alert_state (evaluated_until) VALUES (" + std::to_string(std::max(from, last_complete)) + ")").c_str());
  return counts;
}

}  // namespace railcm::ext
