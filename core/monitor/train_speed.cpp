#include "core/monitor/train_speed.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/clamped_cast.hpp"
#include "core/format.hpp"
#include "core/monitor/bogie_detection.hpp"
#include "core/monitor/peak_position.hpp"
#include "core/monitor/train_layout.hpp"
#include "core/signal/fft.hpp"
#include "core/signal/zero_phase.hpp"

namespace railcm {
namespace {

// Train speeds looked for, m/s (18 to 400 km/h).
constexpr double kMinSpeed = 5.0;
constexpr double kMaxSpeed = 110.0;
// Autocorrelation peaks within this share of the highest are candidate wheelbase lags.
constexpr double kCandidateShare = 0.2;
constexpr int kMaxCandidates = 8;
// X2 distances between neighbouring bogie centres, m (core/monitor/train_layout.hpp).
constexpr double kX2BogieGaps[] = {7.25, 8.0125, 8.975, 17.7};
constexpr double kLayoutTolerance = 0.09;
// Distances that recur along an X2 set: wheelbase, bogie gaps, car length.
constexpr double kX2RecurringDistances[] = {2.9, 7.25, 8.975, 17.7, 24.95};
// A run of this many gaps in the X2's order (a 5-car set has 9) ends the search.
constexpr int kConfidentRun = 9;
constexpr int kMinMatchedGaps = 3;
// Seeds for the layout match are tried within this share of the hypothesis speed.
constexpr double kSeedRange = 0.15;
// Bogie positions closer than this to the fitted line are never outliers, m.
constexpr double kMinOutlier = 0.05;
// A quasi-static pulse must reach this share of the typical pulse height (fallback).
constexpr double kPulseShare = 0.3;

struct Candidate {
  double lag;     // s
  double height;  // normalised autocorrelation
};

// Local maxima of the envelope's autocorrelation over the lags of the wheelbase at
// kMinSpeed..kMaxSpeed, highest first.
std::vector<Candidate> wheelbase_candidates(const Vec& envelope, double rate, double axle_spacing) {
  const Vec centred = envelope.array() - envelope.mean();
  const double energy = centred.squaredNorm();
  std::vector<Candidate> out;
  if (!(energy > 0)) return out;
  const auto lo = clamped_cast<Eigen::Index>(std::floor(axle_spacing / kMaxSpeed * rate), 0, kMaxDerivedSamples);
  const auto hi = std::min<Eigen::Index>(
      centred.size() - 2, clamped_cast<Eigen::Index>(std::ceil(axle_spacing / kMinSpeed * rate), 0, kMaxDerivedSamples));
  if (hi <= lo + 2) return out;
  // Autocorrelation by FFT (Wiener-Khinchin), zero-padded so that lags up to hi + 1 do not
  // wrap: the direct sums' values to rounding, at a fraction of the cost.
  const int length = fft_plan_length(static_cast<int>(centred.size() + hi + 2));
  Vec padded = Vec::Zero(length);
  padded.head(centred.size()) = centred;
  ComplexVec spectrum;
  Vec full;
  if (length < 0 || !rfft(padded, spectrum).ok()) return out;
  spectrum = spectrum.cwiseAbs2().cast<std::complex<double>>();
  if (!irfft(spectrum, length, full).ok()) return out;
  const Vec r = full.head(hi + 2) / energy;
  for (Eigen::Index lag = std::max<Eigen::Index>(1, lo); lag <= hi; ++lag) {
    if (r[lag] > 0 && r[lag] > r[lag - 1] && r[lag] >= r[lag + 1]) {
      out.push_back({(static_cast<double>(lag) + peak_offset(r, lag)) / rate, r[lag]});
    }
  }
  std::sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) { return a.height > b.height; });
  const double top = out.empty() ? 0.0 : out.front().height;
  std::erase_if(out, [&](const Candidate& c) { return c.height < kCandidateShare * top; });
  if (out.size() > static_cast<size_t>(kMaxCandidates)) out.resize(kMaxCandidates);
  return out;
}

struct LayoutFit {
  double speed = 0;
  int matched = 0;  // length of the longest run of neighbouring gaps that follows the X2 layout
};

// Index of the X2 gap nearest to distance, or -1 when none is within the tolerance.
int match_gap(double distance) {
  for (int k = 0; k < static_cast<int>(std::size(kX2BogieGaps)); ++k) {
    if (std::fabs(distance / kX2BogieGaps[k] - 1) < kLayoutTolerance) return k;
  }
  return -1;
}

// Gaps that may follow each other along an X2 set, read in either direction:
// power car 8.975 | 8.0125 | 17.7 | 7.25 | 17.7 | ... | 17.7 (cabin car).
bool may_follow(int a, int b) {
  auto is = [](int k, double d) { return k >= 0 && kX2BogieGaps[k] == d; };
  auto pair = [&](double x, double y) { return (is(a, x) && is(b, y)) || (is(a, y) && is(b, x)); };
  return pair(kX2PowerCar, kX2PowerToCoach) || pair(kX2PowerToCoach, kX2WithinCar) ||
         pair(kX2WithinCar, kX2BetweenCars);
}

// Slope of y on x by least squares, refitted once without points beyond 3 robust standard
// deviations (1.4826 median absolute deviations, at least kMinOutlier) of the first fit.
bool robust_slope(const std::vector<double>& x, const std::vector<double>& y, double& slope) {
  std::vector<bool> keep(x.size(), true);
  for (int pass = 0; pass < 2; ++pass) {
    double n = 0, mx = 0, my = 0;
    for (size_t j = 0; j < x.size(); ++j) {
      if (keep[j]) n += 1, mx += x[j], my += y[j];
    }
    if (n < 3) return false;
    mx /= n, my /= n;
    double sxx = 0, sxy = 0;
    for (size_t j = 0; j < x.size(); ++j) {
      if (keep[j]) sxx += (x[j] - mx) * (x[j] - mx), sxy += (x[j] - mx) * (y[j] - my);
    }
    if (!(sxx > 0)) return false;
    slope = sxy / sxx;
    if (pass == 1) break;
    std::vector<double> residual(x.size());
    for (size_t j = 0; j < x.size(); ++j) residual[j] = std::fabs(y[j] - my - slope * (x[j] - mx));
    std::vector<double> sorted = residual;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double limit = std::max(3 * 1.4826 * sorted[sorted.size() / 2], kMinOutlier);
    for (size_t j = 0; j < x.size(); ++j) keep[j] = residual[j] <= limit;
  }
  return true;
}

// Detects bogies at the hypothesis v0, then finds the longest run of neighbouring bogie gaps
// that reads as a piece of an X2 set, re-estimating the speed from that run until it settles.
// A wrong hypothesis may match single gaps by chance, but not a long run in the X2's order.
// The longest run of neighbouring gaps (s) that follows the X2 layout, matched at v and re-matched
// at the run's fitted speed until it settles.
LayoutFit match_layout(const std::vector<BogiePassage>& bogies, const std::vector<double>& gaps, double v) {
  LayoutFit fit;
  for (int iteration = 0; iteration < 6; ++iteration) {
    std::vector<int> match(gaps.size());
    for (size_t k = 0; k < gaps.size(); ++k) match[k] = match_gap(gaps[k] * v);
    size_t best_start = 0, best_length = 0;
    for (size_t start = 0; start < gaps.size();) {
      size_t end = start;
      if (match[start] >= 0) {
        end = start + 1;
        while (end < gaps.size() && may_follow(match[end - 1], match[end])) ++end;
      }
      if (end - start > best_length) best_start = start, best_length = end - start;
      start = std::max(end, start + 1);
    }
    if (best_length < static_cast<size_t>(kMinMatchedGaps)) break;
    // Least-squares slope of the bogies' known positions along the set against their times:
    // every bogie of the run counts, not only its two ends. One pass drops bogies whose centre
    // a violent impact has pulled off the line (beyond 3 robust deviations).
    std::vector<double> position{0.0}, time{bogies[best_start].t_center};
    for (size_t k = best_start; k < best_start + best_length; ++k) {
      position.push_back(position.back() + kX2BogieGaps[match[k]]);
      time.push_back(bogies[k + 1].t_center);
    }
    double slope = 0;
    if (!robust_slope(time, position, slope)) break;
    v = slope;
    fit.speed = v, fit.matched = static_cast<int>(best_length);
  }
  return fit;
}

LayoutFit fit_x2_layout(const DetectionSignal& signal, double axle_spacing, double v0, bool seeded = false) {
  std::vector<BogiePassage> bogies;
  if (!detect_bogies(signal, v0, axle_spacing, bogies, false).ok() || bogies.size() < 2) return LayoutFit();
  std::vector<double> gaps;
  for (size_t k = 1; k < bogies.size(); ++k) gaps.push_back(bogies[k].t_center - bogies[k - 1].t_center);
  LayoutFit fit = match_layout(bogies, gaps, v0);
  if (!seeded || fit.matched >= kMinMatchedGaps) return fit;
  // The bogies are found well up to several per cent off the speed, but their gaps match the
  // layout only within kLayoutTolerance of it: retry from each gap read as each X2 distance,
  // near the hypothesis (a short recording of a few bogies has few candidate lags).
  for (double gap : gaps) {
    for (double distance : kX2BogieGaps) {
      const double v = distance / gap;
      if (!(std::fabs(v / v0 - 1) <= kSeedRange)) continue;
      const LayoutFit seeded = match_layout(bogies, gaps, v);
      if (seeded.matched > fit.matched) fit = seeded;
    }
  }
  return fit;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The wheelbase alone: the median interval between the peaks of the two quasi-static pulses
// of each bogie (deformation wavelengths 20 m to 1.5 m at v0).
Status wheelbase_speed(const DetectionSignal& signal, double axle_spacing, double v0, SpeedEstimate& estimate) {
  const double fs = signal.rate;
  Vec band;
  RAILCM_RETURN_IF_ERROR(quasi_static_band(signal.samples, fs, v0, band));
  std::vector<double> times, heights;
  for (Eigen::Index i = 1; i + 1 < band.size(); ++i) {
    if (band[i] > 0 && band[i] > band[i - 1] && band[i] >= band[i + 1]) {
      times.push_back((static_cast<double>(i) + peak_offset(band, i)) / fs);
      heights.push_back(band[i]);
    }
  }
  if (times.empty()) return Status::Error("no axle found: no quasi-static axle pulse");
  std::vector<double> sorted = heights;
  std::sort(sorted.begin(), sorted.end());
  const double threshold = kPulseShare * sorted[sorted.size() * 3 / 4];
  std::vector<double> pulses;
  for (size_t k = 0; k < times.size(); ++k) {
    if (heights[k] >= threshold) pulses.push_back(times[k]);
  }
  const double tau0 = axle_spacing / v0;
  std::vector<double> pairs;
  for (size_t k = 1; k < pulses.size(); ++k) {
    const double d = pulses[k] - pulses[k - 1];
    if (d >= 0.8 * tau0 && d <= 1.25 * tau0) pairs.push_back(d);
  }
  if (pairs.empty()) return Status::Error("no axle found: no two quasi-static axle pulses one bogie apart");
  estimate.speed = axle_spacing / median(pairs);
  estimate.bogie_pairs = static_cast<int>(pairs.size());
  return Status::Ok();
}

}  // namespace

Status estimate_train_speed(ConstVecRef accel, double fs, double axle_spacing, SpeedEstimate& estimate) {
  estimate = SpeedEstimate();
  DetectionSignal signal;
  RAILCM_RETURN_IF_ERROR(make_detection_signal(accel, fs, signal));
  return estimate_train_speed(signal, axle_spacing, estimate);
}

Status estimate_train_speed(const DetectionSignal& signal, double axle_spacing, SpeedEstimate& estimate) {
  estimate = SpeedEstimate();
  const double fs = signal.rate;
  if (!(fs > 0) || !std::isfinite(fs)) return Status::Error("fs = " + fmt_num(fs) + " Hz must be > 0");
  if (!(axle_spacing > 0) || !(axle_spacing <= kMaxAxleSpacing)) {
    return Status::Error("axle_spacing = " + fmt_num(axle_spacing) + " m must be > 0 and at most " +
                         fmt_num(kMaxAxleSpacing) + " m (a bogie's wheelbase)");
  }
  Vec envelope;
  double rate;
  RAILCM_RETURN_IF_ERROR(axle_envelope(signal.samples, fs, envelope, rate));
  RAILCM_RETURN_IF_ERROR(check_axle_pulses(envelope));
  const std::vector<Candidate> candidates = wheelbase_candidates(envelope, rate, axle_spacing);
  if (candidates.empty()) return Status::Error("no axle found: no recurring axle pattern in the signal");
  estimate.coarse_speed = axle_spacing / candidates.front().lag;

  if (std::fabs(axle_spacing / kX2AxleSpacing - 1) < 0.01) {
    // Each strong lag may be the wheelbase or any other X2 distance (at high speed and with
    // violent impacts the car length often recurs more clearly than the wheelbase).
    std::vector<double> speeds;
    for (const Candidate& c : candidates) {
      for (double distance : kX2RecurringDistances) {
        const double v = distance / c.lag;
        const bool known = std::any_of(speeds.begin(), speeds.end(), [&](double s) { return std::fabs(s / v - 1) < 0.02; });
        if (v >= kMinSpeed && v <= kMaxSpeed && !known) speeds.push_back(v);
      }
    }
    LayoutFit best;
    for (double v0 : speeds) {
      LayoutFit fit = fit_x2_layout(signal, axle_spacing, v0);
      if (fit.matched >= kMinMatchedGaps) {
        // The detection's windows scale with the hypothesis: once the layout gives the speed,
        // the bogies are found again at it. A hypothesis a few tenths of a percent off can
        // otherwise lose one gap of a violent passage and tilt the slope by as much.
        const LayoutFit refined = fit_x2_layout(signal, axle_spacing, fit.speed);
        if (refined.matched >= fit.matched) fit = refined;
      }
      if (fit.matched >= kMinMatchedGaps &&
          fit.matched > best.matched) {
        best = fit;
        estimate.coarse_speed = v0;
      }
      if (best.matched >= kConfidentRun) break;
    }
    // Last resort, when no hypothesis matched: each again, with seeds from its own gaps.
    // Only then: more seeds also mean more chances for a wrong hypothesis to match 3 gaps.
    for (size_t k = 0; k < speeds.size() && best.matched < kMinMatchedGaps; ++k) {
      const LayoutFit fit = fit_x2_layout(signal, axle_spacing, speeds[k], true);
      if (fit.matched >= kMinMatchedGaps && fit.matched > best.matched) {
        best = fit;
        estimate.coarse_speed = speeds[k];
      }
    }
    estimate.layout_gaps = best.matched;
    estimate.speed = best.speed;
    if (estimate.layout_gaps >= kMinMatchedGaps) return Status::Ok();
  }
  return wheelbase_speed(signal, axle_spacing, estimate.coarse_speed, estimate);
}

}  // namespace railcm
