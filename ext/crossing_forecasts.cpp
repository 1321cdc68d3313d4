#include "ext/crossing_forecasts.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "core/monitor/degradation_trend.hpp"
#include "core/monitor/level_crossing_forecast.hpp"
#include "ext/passage_sql.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr double kDay = 86400.0;
constexpr double kComparableSpeedBand = 0.05;  // as the rollups and the alert rules
// At most this many days before the latest passage are fitted: a trend of years since an
// intervention is as well told by its last two, and the fit's cost stays bounded.
constexpr double kMaxFitDays = 730;

struct ForecastRule {
  long long id;
  std::string crossing, kind, metric, type;
  double threshold, baseline_days;
  long long min_passages;
};

const char* metric_unit(const std::string& metric) {
  if (metric == "c_u" || metric == "peak_u") return "m";
  if (metric == "c_v" || metric == "peak_v") return "m/s";
  if (metric == "c_a" || metric == "peak_a") return "m/s²";
  return nullptr;
}

double median_of(std::vector<double> v) {  // as the alert rules take it; v not empty
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Target {
  std::string crossing, sensor;
};

// What a sensor's metric and train type show since the crossing's last intervention: its
// comparable passages and the trend of their daily medians, computed once for every rule on it.
struct SensorSeries {
  double start = 0;      // the fitted passages have t_start > start
  std::vector<double> times, values;
  Status fitted = Status::Error("too little data: no comparable passages");
  DegradationTrend trend;
};

class ForecastWriter {
 public:
  ForecastWriter(const Call& call, sqlite3* db)
      : call_(call), db_(db),
        insert_(call, db,
                "INSERT INTO crossing_forecasts (sensor_id, rule_id, crossing_id, metric, train_type, unit, level, "
                "status, date, date_low, date_high, since, origin, days, value, value_low, value_high, trend, "
                "trend_low, trend_high, computed_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, "
                "?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21)") {}

  void write(const Target& target, const ForecastRule& rule) {
    const std::optional<double> now = latest_passage(target.sensor);
    const double since = last_intervention(target.crossing, now.value_or(INFINITY));
    const std::optional<double> first = first_passage(target.sensor);
    // As the rules: passages after the last intervention, or from the sensor's first passage.
    const double start = std::isfinite(since) ? since : first.value_or(0) - 1;
    const SensorSeries& s = series(target, rule, start, now.value_or(0));
    std::optional<double> level;
    if (rule.kind == "level") {
      level = rule.threshold;
    } else if (now) {
      level = baseline_level(rule, s, std::isfinite(since) ? since : first.value_or(0), *now);
    }
    LevelCrossing crossing;
    if (s.fitted.ok() && level) crossing = forecast_level_crossing(s.trend, *level);
    sqlite3_stmt* q = insert_.get();
    insert_.reset();
    sqlite3_bind_text(q, 1, target.sensor.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(q, 2, rule.id);
    sqlite3_bind_text(q, 3, target.crossing.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(q, 4, rule.metric.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(q, 5, rule.type.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(q, 6, metric_unit(rule.metric), -1, SQLITE_STATIC);
    bind(7, level);
    sqlite3_bind_text(q, 8, crossing_status_name(crossing.status), -1, SQLITE_STATIC);
    auto day_time = [](const std::optional<long long>& day) -> std::optional<double> {
      if (!day) return std::nullopt;
      return static_cast<double>(*day) * kDay;
    };
    bind(9, day_time(crossing.day));
    bind(10, day_time(crossing.day_low));
    bind(11, day_time(crossing.day_high));
    bind(12, s.times.empty() ? std::nullopt : std::optional<double>(s.start));
    if (s.fitted.ok()) {
      const DegradationTrend& t = s.trend;
      const double value = std::exp(t.log_level), spread = kForecastZ * std::sqrt(t.var_level);
      const double slope_spread = kForecastZ * std::sqrt(t.var_slope);
      bind(13, static_cast<double>(t.origin_day) * kDay);
      sqlite3_bind_int(q, 14, t.days);
      bind(15, value);
      bind(16, std::exp(t.log_level - spread));
      bind(17, std::exp(t.log_level + spread));
      // d/dt exp(level) = exp(level) × slope, per 30 days.
      bind(18, value * t.slope * 30);
      bind(19, value * (t.slope - slope_spread) * 30);
      bind(20, value * (t.slope + slope_spread) * 30);
    } else {
      for (int k : {13, 15, 16, 17, 18, 19, 20}) sqlite3_bind_null(q, k);
      sqlite3_bind_int(q, 14, static_cast<int>(days_with_median(s)));
    }
    const double wall = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    sqlite3_bind_double(q, 21, wall);
    insert_.step();
    insert_.reset();
  }

 private:
  void bind(int index, const std::optional<double>& v) {
    if (v && std::isfinite(*v)) {
      sqlite3_bind_double(insert_.get(), index, *v);
    } else {
      sqlite3_bind_null(insert_.get(), index);
    }
  }

  static size_t days_with_median(const SensorSeries& s) {
    size_t n = 0;
    for (size_t k = 0; k < s.times.size(); ++k) {
      n += k == 0 || std::floor(s.times[k] / kDay) != std::floor(s.times[k - 1] / kDay);
    }
    return n;
  }

  std::optional<double> scalar(const std::string& sql, const std::string& text, std::optional<double> bound) {
    Statement q(call_, db_, sql);
    sqlite3_bind_text(q.get(), 1, text.c_str(), -1, SQLITE_TRANSIENT);
    if (bound) sqlite3_bind_double(q.get(), 2, *bound);
    q.step();
    if (sqlite3_column_type(q.get(), 0) == SQLITE_NULL) return std::nullopt;
    return sqlite3_column_double(q.get(), 0);
  }
  std::optional<double> latest_passage(const std::string& sensor) {
    return scalar("SELECT max(t_start) FROM passages WHERE sensor_id = ?1 AND " + start_time_within_limits_sql("t_start"),
                  sensor, std::nullopt);
  }
  std::optional<double> first_passage(const std::string& sensor) {
    return scalar("SELECT min(t_start) FROM passages WHERE sensor_id = ?1", sensor, std::nullopt);
  }
  double last_intervention(const std::string& crossing, double t) {
    return scalar("SELECT max(t) FROM maintenance_log WHERE crossing_id = ?1 AND t <= ?2", crossing, t)
        .value_or(-INFINITY);
  }

  // The rule's opening level: threshold × the median of the baseline period (base_start,
  // base_start + baseline_days], once that period is over and held min_passages passages.
  std::optional<double> baseline_level(const ForecastRule& rule, const SensorSeries& s, double base_start,
                                       double now) {
    const double base_end = base_start + rule.baseline_days * kDay;
    if (now <= base_end) return std::nullopt;
    std::vector<double> base;
    for (size_t k = 0; k < s.times.size(); ++k) {
      if (s.times[k] > base_start && s.times[k] <= base_end) base.push_back(s.values[k]);
    }
    if (base.empty() || static_cast<long long>(base.size()) < rule.min_passages) return std::nullopt;
    const double median = median_of(base);
    if (!(median > 0)) return std::nullopt;
    return rule.threshold * median;
  }

  const SensorSeries& series(const Target& target, const ForecastRule& rule, double start, double now) {
    const auto key = std::make_tuple(target.sensor, rule.type, rule.metric);
    const auto [at, added] = series_.try_emplace(key);
    SensorSeries& s = at->second;
    if (!added) return s;
    s.start = start;
    Statement q(call_, db_,
                "SELECT p.t_start, m." + rule.metric + " FROM passages AS p JOIN passage_metrics AS m "
                "USING (passage_id) WHERE p.sensor_id = ?1 AND p.t_start > ?2 AND p.t_start <= ?3 "
                "AND m.saturated = 0 AND m.train_type = ?4 AND m." + rule.metric + " IS NOT NULL "
                "AND abs(m.speed / (" + reference_speed_sql("?5", "?4") + ") - 1) <= " +
                std::to_string(kComparableSpeedBand) + " ORDER BY p.t_start");
    sqlite3_bind_text(q.get(), 1, target.sensor.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(q.get(), 2, start);
    sqlite3_bind_double(q.get(), 3, now);
    sqlite3_bind_text(q.get(), 4, rule.type.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(q.get(), 5, target.crossing.c_str(), -1, SQLITE_TRANSIENT);
    while (q.step()) {
      s.times.push_back(sqlite3_column_double(q.get(), 0));
      s.values.push_back(sqlite3_column_double(q.get(), 1));
    }
    // Daily medians of the last kMaxFitDays; a day whose median is not above 0 has no log and is
    // left out (no indicator of a passing train is 0).
    std::vector<DailyMedian> days;
    std::vector<double> day_values;
    const double fit_from = now - kMaxFitDays * kDay;
    for (size_t k = 0; k < s.times.size(); ++k) {
      if (s.times[k] <= fit_from) continue;
      day_values.push_back(s.values[k]);
      const long long day = static_cast<long long>(std::floor(s.times[k] / kDay));
      const bool last_of_day = k + 1 == s.times.size() || static_cast<long long>(std::floor(s.times[k + 1] / kDay)) != day;
      if (!last_of_day) continue;
      const double median = median_of(day_values);
      if (median > 0 && std::isfinite(median)) days.push_back({day, median, static_cast<int>(day_values.size())});
      day_values.clear();
    }
    s.fitted = fit_degradation_trend(days, s.trend);
    return s;
  }

  const Call& call_;
  sqlite3* db_;
  Statement insert_;
  std::map<std::tuple<std::string, std::string, std::string>, SensorSeries> series_;  // sensor, type, metric
};

}  // namespace

long long refresh_forecasts(const Call& call, sqlite3* db) {
  std::vector<ForecastRule> rules;
  {
    Statement q(call, db,
                "SELECT rule_id, coalesce(crossing_id, ''), kind, metric, train_type, threshold, baseline_days, "
                "min_passages FROM alert_rules WHERE enabled AND kind IN ('level', 'baseline') "
                "AND metric IN ('c_u', 'c_v', 'c_a', 'peak_u', 'peak_v', 'peak_a') AND train_type IS NOT NULL "
                "ORDER BY rule_id");
    auto text = [&](int c) { return std::string(reinterpret_cast<const char*>(sqlite3_column_text(q.get(), c))); };
    while (q.step()) {
      rules.push_back({sqlite3_column_int64(q.get(), 0), text(1), text(2), text(3), text(4),
                       sqlite3_column_double(q.get(), 5), sqlite3_column_double(q.get(), 6),
                       sqlite3_column_int64(q.get(), 7)});
    }
  }
  std::vector<Target> targets;
  {
    Statement q(call, db, "SELECT s.crossing_id, s.sensor_id FROM sensors AS s JOIN crossings USING (crossing_id) "
                          "ORDER BY s.crossing_id, s.sensor_id");
    while (q.step()) {
      targets.push_back({reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0)),
                         reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 1))});
    }
  }
  exec_or_fail(call, db, "DELETE FROM crossing_forecasts");
  ForecastWriter writer(call, db);
  long long written = 0;
  for (const ForecastRule& rule : rules) {
    for (const Target& target : targets) {
      if (!rule.crossing.empty() && rule.crossing != target.crossing) continue;
      writer.write(target, rule);
      ++written;
    }
  }
  return written;
}

}  // namespace railcm::ext
