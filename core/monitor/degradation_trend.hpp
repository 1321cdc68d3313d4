// The trend of a crossing's indicator since its last intervention: a local linear trend (a level
// and a slope that both drift as random walks) of the logarithm of the daily medians, fitted by
// a Kalman filter whose three variances are estimated by maximum likelihood. docs/forecast.md
// states the model and why it was chosen.
#pragma once

#include <vector>

#include "core/status.hpp"

namespace railcm {

// One UTC day's median of a metric over its comparable passages.
struct DailyMedian {
  long long day = 0;   // days since the Unix epoch (the day's start / 86400)
  double value = 0;    // the median, > 0, in the metric's unit
  int passages = 0;    // how many passages the median is of, >= 1
};

// Fewer days with a median than this, or a shorter span, give no trend ('too little data').
inline constexpr int kMinTrendDays = 14;

// The filtered state at the last day with a median (the origin), on the log scale: the level
// log(value) and its slope per day, their covariance, and the estimated variances.
struct DegradationTrend {
  long long origin_day = 0;  // days since the epoch
  int days = 0;              // days with a median that were fitted
  double log_level = 0;      // log of the metric's unit
  double slope = 0;          // per day
  double var_level = 0, cov_level_slope = 0, var_slope = 0;
  double passage_variance = 0;  // of one passage's log value: a day's median has this × π/2 / n
  double level_noise = 0;       // variance per day of the level's random walk
  double slope_noise = 0;       // variance per day of the slope's random walk
  // The filtered log level of every day from the first fitted one to the origin (days without
  // a median predicted through): what 'reached' dates are read from.
  long long first_day = 0;
  std::vector<double> filtered_mean, filtered_variance;
};

// Fits the trend to `days` (ascending, distinct days, values > 0 and finite, passages >= 1).
// Fails with a message naming the offending entry; Kind::kInvalid with "too little data" in the
// message when fewer than kMinTrendDays days or a shorter span are given.
Status fit_degradation_trend(const std::vector<DailyMedian>& days, DegradationTrend& trend);

// The predicted log level `ahead` days after the origin (0: the origin): its mean and variance,
// which hold the state's uncertainty and the random walks' growth over those days.
struct LogLevelPrediction {
  double mean = 0, variance = 0;
};
std::vector<LogLevelPrediction> predict_log_level(const DegradationTrend& trend, int max_days_ahead);

}  // namespace railcm
