// When a degradation trend (core/monitor/degradation_trend.hpp) reaches a level: the day, with
// the 90 % interval that the trend's predictive distribution gives, and a status.
#pragma once

#include <optional>
#include <string>

#include "core/monitor/degradation_trend.hpp"

namespace railcm {

inline constexpr int kForecastHorizonDays = 365;   // beyond it: 'not within a year'
inline constexpr double kForecastZ = 1.6448536269514722;  // two-sided 90 %: the 5 % and 95 % quantiles

enum class CrossingStatus { kReached, kForecast, kNotWithinAYear, kTooLittleData };
const char* crossing_status_name(CrossingStatus status);  // 'reached', 'forecast', ...

// Days since the epoch. For kForecast, day is the first day whose predicted median level is at
// or above the level, day_low the first whose 95 % quantile is, day_high the first whose 5 %
// quantile is (none: later than a year). For kReached (the filtered level at the origin is at or
// above it), the first days of the runs up to the origin during which the filtered median, 95 %
// and 5 % quantiles were above it (day_high none: the 5 % quantile is not above it yet). For
// kNotWithinAYear, day_low may say the earliest day the 95 % quantile reaches it within the year.
struct LevelCrossing {
  CrossingStatus status = CrossingStatus::kTooLittleData;
  std::optional<long long> day, day_low, day_high;
};

// level > 0 and finite, in the unit of the trend's values.
LevelCrossing forecast_level_crossing(const DegradationTrend& trend, double level);

}  // namespace railcm
