#include "core/monitor/level_crossing_forecast.hpp"

#include <cmath>
#include <vector>

namespace railcm {

const char* crossing_status_name(CrossingStatus status) {
  switch (status) {
    case CrossingStatus::kReached: return "reached";
    case CrossingStatus::kForecast: return "forecast";
    case CrossingStatus::kNotWithinAYear: return "not within a year";
    case CrossingStatus::kTooLittleData: break;
  }
  return "too little data";
}

namespace {

// The first day of the run of days, ending at the origin, on which mean + z sd stayed at or
// above the log level; none when the origin's is below.
std::optional<long long> run_start(const DegradationTrend& t, double log_level, double z) {
  std::optional<long long> start;
  for (size_t k = t.filtered_mean.size(); k-- > 0;) {
    if (t.filtered_mean[k] + z * std::sqrt(t.filtered_variance[k]) < log_level) break;
    start = t.first_day + static_cast<long long>(k);
  }
  return start;
}

}  // namespace

LevelCrossing forecast_level_crossing(const DegradationTrend& trend, double level) {
  LevelCrossing out;
  if (!(std::isfinite(level) && level > 0) || trend.days < kMinTrendDays || trend.filtered_mean.empty()) return out;
  const double log_level = std::log(level);
  if (trend.log_level >= log_level) {
    out.status = CrossingStatus::kReached;
    out.day = run_start(trend, log_level, 0);
    out.day_low = run_start(trend, log_level, kForecastZ);
    out.day_high = run_start(trend, log_level, -kForecastZ);
    return out;
  }
  // The day each quantile of the predicted level first reaches the level: for a rising trend,
  // the quantiles of the day it is reached.
  const std::vector<LogLevelPrediction> ahead = predict_log_level(trend, kForecastHorizonDays);
  for (int h = 1; h <= kForecastHorizonDays; ++h) {
    const LogLevelPrediction& p = ahead[static_cast<size_t>(h)];
    const double sd = std::sqrt(p.variance);
    const long long day = trend.origin_day + h;
    if (!out.day_low && p.mean + kForecastZ * sd >= log_level) out.day_low = day;
    if (!out.day && p.mean >= log_level) out.day = day;
    if (!out.day_high && p.mean - kForecastZ * sd >= log_level) out.day_high = day;
  }
  out.status = out.day ? CrossingStatus::kForecast : CrossingStatus::kNotWithinAYear;
  return out;
}

}  // namespace railcm
