#include "core/monitor/degradation_trend.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "core/format.hpp"

namespace railcm {
namespace {

// The variances are searched as logarithms within these bounds: wide enough for any indicator's
// scatter (a passage's log value scattering by 0.1 % to 150 %) and any drift, narrow enough that
// exp() stays finite and the filter's sums keep their precision.
constexpr double kMinLogVariance = -60, kMaxLogVariance = 1;
// The slope's prior before the data: about ±0.3 a day on the log scale, far beyond any wear, so
// that the data alone decide it.
constexpr double kSlopePriorVariance = 0.1;
constexpr int kNelderMeadIterations = 600;

using Params = std::array<double, 3>;  // log passage variance, log level noise, log slope noise

struct State {
  double level = 0, slope = 0;
  double p00 = 0, p01 = 0, p11 = 0;  // covariance
  void predict(double level_noise, double slope_noise) {
    level += slope;
    const double n00 = p00 + 2 * p01 + p11 + level_noise, n01 = p01 + p11, n11 = p11 + slope_noise;
    p00 = n00, p01 = n01, p11 = n11;
  }
};

struct FilterResult {
  double log_likelihood = 0;
  State state;
};

// Runs the filter over the days; the first two observations only set the state (a diffuse
// start), the others add their one-step prediction's log density.
FilterResult run_filter(const std::vector<DailyMedian>& days, const Params& p, DegradationTrend* keep) {
  const double passage_variance = std::exp(p[0]), level_noise = std::exp(p[1]), slope_noise = std::exp(p[2]);
  FilterResult r;
  State& s = r.state;
  const double log_values_first = std::log(days.front().value);
  s.level = log_values_first;
  s.p00 = passage_variance * std::numbers::pi / 2 / days.front().passages;
  s.p11 = kSlopePriorVariance;
  if (keep) {
    keep->first_day = days.front().day;
    keep->filtered_mean.assign(1, s.level);
    keep->filtered_variance.assign(1, s.p00);
  }
  long long day = days.front().day;
  for (size_t k = 1; k < days.size(); ++k) {
    while (day < days[k].day) {
      s.predict(level_noise, slope_noise);
      ++day;
      if (keep && day < days[k].day) {
        keep->filtered_mean.push_back(s.level);
        keep->filtered_variance.push_back(s.p00);
      }
    }
    const double h = passage_variance * std::numbers::pi / 2 / days[k].passages;
    const double f = s.p00 + h, v = std::log(days[k].value) - s.level;
    if (k >= 2) r.log_likelihood -= 0.5 * (std::log(2 * std::numbers::pi * f) + v * v / f);
    const double k0 = s.p00 / f, k1 = s.p01 / f;
    s.level += k0 * v;
    s.slope += k1 * v;
    const double n00 = s.p00 - k0 * s.p00, n01 = s.p01 - k0 * s.p01, n11 = s.p11 - k1 * s.p01;
    s.p00 = n00, s.p01 = n01, s.p11 = n11;
    if (keep) {
      keep->filtered_mean.push_back(s.level);
      keep->filtered_variance.push_back(s.p00);
    }
  }
  return r;
}

double clamp_log_variance(double x) { return std::clamp(x, kMinLogVariance, kMaxLogVariance); }

double negative_log_likelihood(const std::vector<DailyMedian>& days, Params p) {
  for (double& x : p) x = clamp_log_variance(x);
  const double ll = run_filter(days, p, nullptr).log_likelihood;
  return std::isfinite(ll) ? -ll : INFINITY;
}

// Nelder–Mead on the three log variances: the likelihood is smooth but has no closed-form
// gradient, and three parameters make the simplex cheap (a few hundred filter runs).
Params maximise_likelihood(const std::vector<DailyMedian>& days, const Params& start) {
  std::array<Params, 4> x;
  std::array<double, 4> f;
  for (int i = 0; i < 4; ++i) {
    x[i] = start;
    if (i > 0) x[i][i - 1] += 2.0;  // steps of e² in each variance
    f[i] = negative_log_likelihood(days, x[i]);
  }
  for (int iteration = 0; iteration < kNelderMeadIterations; ++iteration) {
    std::array<int, 4> order = {0, 1, 2, 3};
    std::sort(order.begin(), order.end(), [&](int a, int b) { return f[a] < f[b]; });
    const int best = order[0], worst = order[3], second = order[2];
    if (std::fabs(f[worst] - f[best]) < 1e-7 * (1 + std::fabs(f[best]))) break;
    Params centroid{};
    for (int i : {order[0], order[1], order[2]}) {
      for (int j = 0; j < 3; ++j) centroid[j] += x[i][j] / 3;
    }
    auto along = [&](double t) {
      Params y;
      for (int j = 0; j < 3; ++j) y[j] = centroid[j] + t * (x[worst][j] - centroid[j]);
      return y;
    };
    const Params reflected = along(-1);
    const double fr = negative_log_likelihood(days, reflected);
    if (fr < f[best]) {
      const Params expanded = along(-2);
      const double fe = negative_log_likelihood(days, expanded);
      if (fe < fr) {
        x[worst] = expanded, f[worst] = fe;
      } else {
        x[worst] = reflected, f[worst] = fr;
      }
    } else if (fr < f[second]) {
      x[worst] = reflected, f[worst] = fr;
    } else {
      const Params contracted = fr < f[worst] ? along(-0.5) : along(0.5);
      const double fc = negative_log_likelihood(days, contracted);
      if (fc < std::min(fr, f[worst])) {
        x[worst] = contracted, f[worst] = fc;
      } else {  // shrink towards the best
        for (int i = 0; i < 4; ++i) {
          if (i == best) continue;
          for (int j = 0; j < 3; ++j) x[i][j] = x[best][j] + 0.5 * (x[i][j] - x[best][j]);
          f[i] = negative_log_likelihood(days, x[i]);
        }
      }
    }
  }
  const int best = static_cast<int>(std::min_element(f.begin(), f.end()) - f.begin());
  Params p = x[best];
  for (double& v : p) v = clamp_log_variance(v);
  return p;
}

}  // namespace

Status fit_degradation_trend(const std::vector<DailyMedian>& days, DegradationTrend& trend) {
  for (size_t k = 0; k < days.size(); ++k) {
    const DailyMedian& d = days[k];
    const std::string at = "daily median " + std::to_string(k) + " (day " + std::to_string(d.day) + "): ";
    if (!(std::isfinite(d.value) && d.value > 0)) return Status::Error(at + "value = " + fmt_num(d.value) + " is not a finite number > 0");
    if (d.passages < 1) return Status::Error(at + "passages = " + std::to_string(d.passages) + " is not >= 1");
    if (k > 0 && d.day <= days[k - 1].day) return Status::Error(at + "days are not ascending and distinct");
  }
  if (static_cast<int>(days.size()) < kMinTrendDays || days.back().day - days.front().day + 1 < kMinTrendDays) {
    return Status::Error("too little data: " + std::to_string(days.size()) + " days with a median, at least " +
                         std::to_string(kMinTrendDays) + " over as many days are needed");
  }
  // Start: a passage's log scatter of 0.2, a level drifting by 0.3 % a day and a slope by 0.03 %
  // a day per day (wide of any crossing seen), left to the likelihood.
  const Params p = maximise_likelihood(days, {std::log(0.04), std::log(1e-5), std::log(1e-7)});
  DegradationTrend t;
  const FilterResult r = run_filter(days, p, &t);
  t.origin_day = days.back().day;
  t.days = static_cast<int>(days.size());
  t.log_level = r.state.level;
  t.slope = r.state.slope;
  t.var_level = r.state.p00;
  t.cov_level_slope = r.state.p01;
  t.var_slope = r.state.p11;
  t.passage_variance = std::exp(p[0]);
  t.level_noise = std::exp(p[1]);
  t.slope_noise = std::exp(p[2]);
  trend = std::move(t);
  return Status::Ok();
}

std::vector<LogLevelPrediction> predict_log_level(const DegradationTrend& trend, int max_days_ahead) {
  std::vector<LogLevelPrediction> out;
  out.reserve(static_cast<size_t>(std::max(0, max_days_ahead)) + 1);
  State s;
  s.level = trend.log_level;
  s.slope = trend.slope;
  s.p00 = trend.var_level;
  s.p01 = trend.cov_level_slope;
  s.p11 = trend.var_slope;
  out.push_back({s.level, s.p00});
  for (int h = 1; h <= max_days_ahead; ++h) {
    s.predict(trend.level_noise, trend.slope_noise);
    out.push_back({s.level, s.p00});
  }
  return out;
}

}  // namespace railcm
