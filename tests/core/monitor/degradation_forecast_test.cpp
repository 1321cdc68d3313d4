#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/monitor/degradation_trend.hpp"
#include "core/monitor/level_crossing_forecast.hpp"
#include "tests/core/monitor/degradation_histories.hpp"

namespace railcm {
namespace {

using testing::DegradationHistory;
using testing::known_before;
using testing::make_degradation_history;

constexpr int kHistories = 60;

// The stated 90 % interval of the day a level is reached holds the true day in 80-97 % of 60
// histories not drawn from the forecaster's model, 30, 60 and 90 days ahead (issue 24). Below
// 80 % the interval is overconfident, above 97 % it is wider than it claims.
TEST(DegradationForecast, IntervalHoldsTheTrueDayNinetyPercentOfTheTime) {
  std::vector<DegradationHistory> histories;
  for (unsigned seed = 1; seed <= kHistories; ++seed) histories.push_back(make_degradation_history(seed));
  for (long long ahead : {30, 60, 90}) {
    int inside = 0, closed = 0, early = 0, late = 0;
    std::vector<double> widths;
    for (const DegradationHistory& h : histories) {
      DegradationTrend trend;
      ASSERT_TRUE(fit_degradation_trend(known_before(h, ahead), trend).ok());
      const LevelCrossing c = forecast_level_crossing(trend, h.level);
      const bool after_low = c.day_low && *c.day_low <= h.true_day;
      const bool before_high = !c.day_high || h.true_day <= *c.day_high;  // none: later than a year
      inside += after_low && before_high;
      early += !after_low;
      late += !before_high;
      if (c.day_low && c.day_high) {
        ++closed;
        widths.push_back(static_cast<double>(*c.day_high - *c.day_low));
      }
    }
    std::sort(widths.begin(), widths.end());
    const double coverage = static_cast<double>(inside) / kHistories;
    std::printf("%lld days ahead: coverage %.3f (%d of %d; true day before the interval %d, after it %d); "
                "interval closed within a year in %d, width median %.0f d, quartiles %.0f-%.0f d\n",
                ahead, coverage, inside, kHistories, early, late, closed,
                widths.empty() ? NAN : widths[widths.size() / 2], widths.empty() ? NAN : widths[widths.size() / 4],
                widths.empty() ? NAN : widths[3 * widths.size() / 4]);
    EXPECT_GE(coverage, 0.80) << ahead << " days ahead";
    EXPECT_LE(coverage, 0.97) << ahead << " days ahead";
  }
}

std::vector<DailyMedian> straight(double start, double per_day, int n, double wobble = 0.02) {
  std::vector<DailyMedian> days;
  for (int d = 0; d < n; ++d) {
    const double v = start * (1 + per_day * d) * (1 + wobble * ((d % 3) - 1));
    days.push_back({20000 + d, v, 5});
  }
  return days;
}

TEST(DegradationForecast, RisingTrendIsForecastInOrder) {
  DegradationTrend trend;
  ASSERT_TRUE(fit_degradation_trend(straight(0.02, 0.005, 60), trend).ok());
  // Today's level is 0.02 × 1.295; 0.03 is reached at 1.5, about 41 days ahead.
  const LevelCrossing c = forecast_level_crossing(trend, 0.03);
  ASSERT_EQ(c.status, CrossingStatus::kForecast);
  ASSERT_TRUE(c.day && c.day_low);
  EXPECT_LE(*c.day_low, *c.day);
  EXPECT_NEAR(static_cast<double>(*c.day - trend.origin_day), 41, 8);
  if (c.day_high) {
    EXPECT_GE(*c.day_high, *c.day);
  }
  EXPECT_EQ(std::string(crossing_status_name(c.status)), "forecast");
}

TEST(DegradationForecast, ReachedFlatAndTooLittle) {
  DegradationTrend trend;
  ASSERT_TRUE(fit_degradation_trend(straight(0.02, 0.005, 60), trend).ok());
  const LevelCrossing reached = forecast_level_crossing(trend, 0.022);
  EXPECT_EQ(reached.status, CrossingStatus::kReached);
  ASSERT_TRUE(reached.day);
  EXPECT_LT(*reached.day, trend.origin_day);
  EXPECT_GT(*reached.day, 20000 + 5);  // 0.022 is 1.1 × the start: about day 20
  ASSERT_TRUE(fit_degradation_trend(straight(0.02, 0, 90), trend).ok());
  const LevelCrossing flat = forecast_level_crossing(trend, 0.04);
  EXPECT_EQ(flat.status, CrossingStatus::kNotWithinAYear);
  EXPECT_FALSE(flat.day);
  EXPECT_FALSE(flat.day_high);
  EXPECT_EQ(std::string(crossing_status_name(flat.status)), "not within a year");
  const Status few = fit_degradation_trend(straight(0.02, 0.01, kMinTrendDays - 1), trend);
  EXPECT_FALSE(few.ok());
  EXPECT_NE(few.message().find("too little data"), std::string::npos);
  EXPECT_EQ(forecast_level_crossing(DegradationTrend(), 0.03).status, CrossingStatus::kTooLittleData);
}

TEST(DegradationForecast, BadInputIsNamed) {
  DegradationTrend trend;
  std::vector<DailyMedian> days = straight(0.02, 0.005, 30);
  days[4].value = -1;
  EXPECT_NE(fit_degradation_trend(days, trend).message().find("daily median 4 (day 20004): value = -1"),
            std::string::npos);
  days[4].value = 0.02;
  days[7].passages = 0;
  EXPECT_NE(fit_degradation_trend(days, trend).message().find("passages = 0"), std::string::npos);
  days[7].passages = 3;
  days[9].day = days[8].day;
  EXPECT_NE(fit_degradation_trend(days, trend).message().find("not ascending"), std::string::npos);
}

}  // namespace
}  // namespace railcm
