// Synthetic degradation histories with a known day at which the crossing's condition reaches a
// level, made without the forecaster's model (core/monitor/degradation_trend.hpp: a local linear
// trend with Gaussian noise on the log scale): four wear curves (the demo's flat-then-linear
// schedule, exponential, power-law and running-in-then-quadratic), each passage's value
// scattered like the demo's passages (log-normal, plus rare doubled outliers), a day-to-day
// effect that persists (an AR(1) process, as weather or traffic would make), a varying number of
// passages a day and days without any. Each day's value is the median of its passages.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/monitor/degradation_trend.hpp"

namespace railcm::testing {

enum class WearShape { kFlatThenLinear, kExponential, kPowerLaw, kRunningInThenQuadratic };

struct DegradationHistory {
  WearShape shape;
  double level = 0;            // the level whose day is forecast (half again the healthy value)
  long long true_day = 0;      // the first day whose noise-free value is at or above the level
  std::vector<DailyMedian> days;  // days 0 .. true_day + 120, with a median
};

inline DegradationHistory make_degradation_history(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::normal_distribution<double> normal(0, 1);
  auto between = [&](double a, double b) { return a + (b - a) * uniform(rng); };
  DegradationHistory h;
  h.shape = static_cast<WearShape>(seed % 4);
  const double healthy = between(0.012, 0.045);  // m/s: C_v of the fixture crossings
  const double reach_day = between(130, 300);    // when the curve is to reach 1.5 × healthy
  h.level = 1.5 * healthy;
  // Wear is under way before the earliest forecast (90 days ahead of reach_day).
  const double onset = between(0, reach_day - 120);
  const double power = between(1.5, 2.5);
  const double running_in = between(0.1, 0.25);
  const double quadratic = (0.5 - running_in * (1 - std::exp(-reach_day / 20))) / (reach_day * reach_day);
  auto condition = [&](double d) {
    switch (h.shape) {
      case WearShape::kFlatThenLinear: return healthy * (1 + 0.5 * std::max(0.0, d - onset) / (reach_day - onset));
      case WearShape::kExponential: return healthy * std::exp(std::log(1.5) * d / reach_day);
      case WearShape::kPowerLaw: return healthy * (1 + 0.5 * std::pow(d / reach_day, power));
      case WearShape::kRunningInThenQuadratic: break;
    }
    return healthy * (1 + running_in * (1 - std::exp(-d / 20)) + quadratic * d * d);
  };
  const double scatter = between(0.12, 0.25);     // of one passage's log value
  const double passages_a_day = between(3, 9);
  const double persistence = between(0.5, 0.85), day_effect = between(0.01, 0.04);
  std::poisson_distribution<int> passages(passages_a_day);
  const long long last_day = static_cast<long long>(reach_day) + 120;
  h.true_day = -1;
  double effect = 0;
  std::vector<double> values;
  for (long long d = 0; d <= last_day; ++d) {
    const double truth = condition(static_cast<double>(d));
    if (h.true_day < 0 && truth >= h.level) h.true_day = d;
    effect = persistence * effect + day_effect * normal(rng);
    const int n = uniform(rng) < 0.05 ? 0 : passages(rng);  // a day without data now and then
    if (n == 0) continue;
    values.clear();
    for (int k = 0; k < n; ++k) {
      double v = truth * std::exp(effect + scatter * normal(rng));
      if (uniform(rng) < 0.02) v *= 2;  // a passage off the line (a flat wheel, a misread speed)
      values.push_back(v);
    }
    std::sort(values.begin(), values.end());
    const double median = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
    h.days.push_back({d, median, n});
  }
  return h;
}

// The history as known `ahead` days before its true day: its days before that one.
inline std::vector<DailyMedian> known_before(const DegradationHistory& h, long long ahead) {
  std::vector<DailyMedian> out;
  for (const DailyMedian& d : h.days) {
    if (d.day < h.true_day - ahead) out.push_back(d);
  }
  return out;
}

}  // namespace railcm::testing
