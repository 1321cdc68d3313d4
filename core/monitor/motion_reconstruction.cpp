#include "core/monitor/motion_reconstruction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/clamped_cast.hpp"
#include "core/format.hpp"
#include "core/signal/integrate.hpp"
#include "core/signal/two_rate_integrate.hpp"

namespace railcm {
namespace {

// A 10-point log grid, then 6 golden-section steps around the best point: 18 evaluations. A
// 7-point grid and one evaluation at the vertex of the parabola through the best grid point and
// its neighbours (8 evaluations) reconstructs as well against the synthesizer's truth, but its
// cut-off moves more from one recording to a similar one, which roughens the calibration's
// objective (docs/calibration.md): on the calibration fixture it recovered 2 of 6 crossings
// against 4 of 6 with this search, 3 with a 7-point grid and 4 golden steps (docs/method.md).
constexpr int kGrid = 10;
constexpr int kGoldenSteps = 6;
constexpr int kIntegrationOrder = 4;
// The flat stretch reaches ±4 m of the 24.95 m between two mid-car points, and so sees about a
// third of the bend that the high-pass leaves under the bogies at ±8.85 m (for a bend shaped
// like one period over a car, (1 - cos(2π 4/24.95)) / 2 = 0.27): its RMS counts three times.
constexpr double kFlatWeight = 3.0;
// The optimisation runs on the record's part below 10 Hz kept at about this rate (the two-rate
// integration's low band, a 12.5th of the rate): the at-rest levels and the mid-car flatness
// live far below it. 125 Hz keeps at least two samples per at-rest window up to 220 km/h
// (±0.5 m of travel).
constexpr double kOptimisationRate = 125.0;  // Hz
// The search only ranks cut-offs, so its padding is 8 time constants (a wrap-around damped by
// exp(-8) ~ 3e-4) instead of integrate_fd's 20; the final integration keeps 20. Over 30 noisy
// synthetic passages this moved no displacement error by more than 0.3 % of the peak
// (docs/method.md) and cut the search's transforms to 40 %.
constexpr double kSearchPadding = 8.0;

struct RestPoint {
  double t;             // s
  Eigen::Index i0, i1;  // samples [i0, i1) averaged, at the rate the point was built for
};

struct RestLayout {
  std::vector<RestPoint> points;     // time order
  std::vector<RestPoint> flat;       // mid-car stretches (±kFlatHalfWidth)
};

RestLayout layout_at(const std::vector<double>& rest_times, const std::vector<double>& mid_car, double rate,
                     double speed, Eigen::Index n) {
  RestLayout layout;
  auto window = [&](double t, double half_metres) {
    const double centre = t * rate, half = half_metres / speed * rate;
    const auto i0 = clamped_cast<Eigen::Index>(std::ceil(centre - half), 0, n);
    const auto i1 = clamped_cast<Eigen::Index>(std::floor(centre + half) + 1, 0, n);
    return RestPoint{t, i0, i1};
  };
  for (double t : rest_times) {
    const RestPoint p = window(t, kRestHalfWidth);
    if (p.i1 > p.i0) layout.points.push_back(p);
  }
  for (double t : mid_car) {
    const RestPoint p = window(t, kFlatHalfWidth);
    if (p.i1 - p.i0 >= 3) layout.flat.push_back(p);
  }
  return layout;
}

std::vector<double> levels_of(const Vec& u, const std::vector<RestPoint>& points) {
  std::vector<double> level;
  for (const auto& p : points) level.push_back(u.segment(p.i0, p.i1 - p.i0).mean());
  return level;
}

// Second derivatives of the natural cubic spline through (t_k, level_k) (tridiagonal solve).
std::vector<double> spline_curvatures(const std::vector<RestPoint>& points, const std::vector<double>& level) {
  const size_t n = points.size();
  std::vector<double> m(n, 0.0);
  if (n < 3) return m;
  std::vector<double> diag(n, 1.0), upper(n, 0.0), rhs(n, 0.0);
  for (size_t k = 1; k + 1 < n; ++k) {
    const double h0 = points[k].t - points[k - 1].t, h1 = points[k + 1].t - points[k].t;
    const double lower = h0 / 6;
    diag[k] = (h0 + h1) / 3;
    upper[k] = h1 / 6;
    rhs[k] = (level[k + 1] - level[k]) / h1 - (level[k] - level[k - 1]) / h0;
    // Eliminate the sub-diagonal (Thomas algorithm); row 0 is m_0 = 0.
    const double factor = lower / diag[k - 1];
    diag[k] -= factor * upper[k - 1];
    rhs[k] -= factor * rhs[k - 1];
  }
  for (size_t k = n - 2; k >= 1; --k) {
    m[k] = (rhs[k] - upper[k] * m[k + 1]) / diag[k];
  }
  return m;
}

// The baseline through the at-rest levels: the natural cubic spline through them (a drift
// between two at-rest points is followed more closely than by straight lines), constant beyond
// the outermost points.
class Baseline {
 public:
  Baseline(const std::vector<RestPoint>& points, const std::vector<double>& level)
      : points_(points), level_(level), m_(spline_curvatures(points, level)) {}

  // Subtracts the baseline from u[i0, i1) (sample i at time i / rate), and its slope from
  // velocity if given. On each interval the spline is a cubic in b = (t - t_k) / h, evaluated
  // by Horner's rule without a branch or a division per sample.
  void subtract(double rate, Eigen::Index i0, Eigen::Index i1, Vec& u, Vec* velocity) const {
    const double dt = 1.0 / rate;
    // First sample of [i0, i1) after time t (t = i / rate > t).
    auto first_after = [&](double t) {
      auto i = clamped_cast<Eigen::Index>(std::floor(t * rate), i0, i1);
      while (i > i0 && static_cast<double>(i - 1) / rate > t) --i;
      while (i < i1 && static_cast<double>(i) / rate <= t) ++i;
      return std::clamp(i, i0, i1);
    };
    Eigen::Index i = points_.size() == 1 ? i1 : first_after(points_.front().t);
    for (Eigen::Index j = i0; j < i; ++j) u[j] -= level_.front();
    for (size_t k = 0; k + 1 < points_.size() && i < i1; ++k) {
      const Eigen::Index end = first_after(points_[k + 1].t);  // samples with t in (t_k, t_k+1]
      const double t0 = points_[k].t, h = points_[k + 1].t - t0, inv_h = 1.0 / h, h2 = h * h / 6.0;
      const double l0 = level_[k], m0 = m_[k], m1 = m_[k + 1], dl = level_[k + 1] - l0;
      const double c1 = dl - h2 * (2 * m0 + m1), c2 = 3 * h2 * m0, c3 = h2 * (m1 - m0);
      // 32-bit sample indices (the integration has already limited the record to 2^27): their conversion
      // to double vectorises with SSE2, a 64-bit one does not; the values are the same.
      double* out = u.data();
      const int j0 = static_cast<int>(i), j1 = static_cast<int>(end);
      for (int j = j0; j < j1; ++j) {
        const double b = (static_cast<double>(j) * dt - t0) * inv_h;
        out[j] -= l0 + b * (c1 + b * (c2 + b * c3));
      }
      if (velocity) {
        double* vel = velocity->data();
        const double d1 = c1 * inv_h, d2 = 2 * c2 * inv_h, d3 = 3 * c3 * inv_h;
        for (int j = j0; j < j1; ++j) {
          const double b = (static_cast<double>(j) * dt - t0) * inv_h;
          vel[j] -= d1 + b * (d2 + b * d3);
        }
      }
      i = end;
    }
    for (Eigen::Index j = i; j < i1; ++j) u[j] -= level_.back();
  }

 private:
  const std::vector<RestPoint>& points_;
  const std::vector<double>& level_;
  std::vector<double> m_;
};

// The objective for the displacement u integrated at one cut-off (see the header).
double objective(Vec& u, const RestLayout& layout, double rate) {
  const std::vector<double> level = levels_of(u, layout.points);
  double loo = 0;
  int count = 0;
  for (size_t k = 1; k + 1 < level.size(); ++k) {
    const auto& a = layout.points[k - 1];
    const auto& b = layout.points[k + 1];
    const double predicted = level[k - 1] + (level[k + 1] - level[k - 1]) * (layout.points[k].t - a.t) / (b.t - a.t);
    loo += (level[k] - predicted) * (level[k] - predicted);
    ++count;
  }
  loo = count > 0 ? loo / count : 0.0;
  const Baseline baseline(layout.points, level);
  double flat = 0;
  for (const auto& s : layout.flat) {  // residual about the least-squares line over the stretch
    baseline.subtract(rate, s.i0, s.i1, u, nullptr);
    const auto seg = u.segment(s.i0, s.i1 - s.i0);
    const Vec t = Vec::LinSpaced(seg.size(), 0.0, static_cast<double>(seg.size() - 1));
    const double mt = t.mean(), mu = seg.mean();
    const double stt = (t.array() - mt).square().sum();
    const double slope = stt > 0 ? ((t.array() - mt) * (seg.array() - mu)).sum() / stt : 0.0;
    flat += ((seg.array() - mu) - slope * (t.array() - mt)).square().mean();
  }
  flat = layout.flat.empty() ? 0.0 : flat / static_cast<double>(layout.flat.size());
  return std::sqrt(loo + kFlatWeight * kFlatWeight * flat);
}

// x minus its least-squares line over the sample index (closed-form sums of the index).
Vec without_line(ConstVecRef x) {
  const Eigen::Index n = x.size();
  const double nn = static_cast<double>(n), mt = 0.5 * (nn - 1);
  double sx = 0, stx = 0;
  for (Eigen::Index i = 0; i < n; ++i) sx += x[i], stx += static_cast<double>(i) * x[i];
  const double mx = sx / nn, stt = nn * (nn * nn - 1) / 12.0;  // sum of (i - mt)^2
  const double slope = stt > 0 ? (stx - mt * sx) / stt : 0.0;
  Vec y(n);
  if (n <= std::numeric_limits<int>::max()) {  // a 32-bit index's conversion vectorises (SSE2)
    for (int i = 0; i < static_cast<int>(n); ++i) y[i] = x[i] - mx - slope * (static_cast<double>(i) - mt);
  } else {
    for (Eigen::Index i = 0; i < n; ++i) y[i] = x[i] - mx - slope * (static_cast<double>(i) - mt);
  }
  return y;
}

}  // namespace

Status reconstruct_motion(ConstVecRef accel, double fs, double speed, double axle_spacing,
                          MotionReconstruction& out) {
  out = MotionReconstruction();
  std::vector<BogiePassage> bogies;
  RAILCM_RETURN_IF_ERROR(detect_bogies(accel, fs, speed, axle_spacing, bogies));
  return reconstruct_motion(accel, fs, speed, bogies, out);
}

Status reconstruct_motion(ConstVecRef accel, double fs, double speed, const std::vector<BogiePassage>& bogies,
                          MotionReconstruction& out) {
  out = MotionReconstruction();
  if (!(fs > 0) || !std::isfinite(fs)) return Status::Error("fs = " + fmt_num(fs) + " Hz must be > 0");
  if (!(speed > 0) || !std::isfinite(speed)) return Status::Error("speed = " + fmt_num(speed) + " m/s must be > 0");
  out.bogies = bogies;
  if (out.bogies.empty()) return Status::Error("no axle found: no bogie passage in the signal");
  const double duration = static_cast<double>(accel.size()) / fs;

  // At-rest points: quiet track before the train, mid-car points, quiet track after it.
  const double margin = kRestHalfWidth / speed;
  for (double t = out.bogies.front().t_center - kEndRestDistance / speed; t - margin >= 0; t -= kEndRestSpacing / speed) {
    out.rest_times.insert(out.rest_times.begin(), t);
  }
  for (size_t k = 1; k < out.bogies.size(); ++k) {
    if (out.bogies[k].dist_prev >= kMinRestGap) {
      const double t = 0.5 * (out.bogies[k - 1].t_center + out.bogies[k].t_center);
      out.rest_times.push_back(t);
      out.mid_car_times.push_back(t);
    }
  }
  for (double t = out.bogies.back().t_center + kEndRestDistance / speed; t + margin <= duration;
       t += kEndRestSpacing / speed) {
    out.rest_times.push_back(t);
  }
  if (out.rest_times.empty()) {
    return Status::Error("no at-rest point: the recording shows no unloaded track between bogies "
                         "(needs bogie centres " + fmt_num(kMinRestGap) + " m apart, or " +
                         fmt_num(kEndRestDistance) + " m of travel before the first or after the last)");
  }
  const Vec detrended = without_line(accel);

  // Optimise f_hp on the record's part below the split at the low rate (two_rate_integrate.hpp),
  // which the final integration splits off anyway.
  const auto step = clamped_cast<Eigen::Index>(fs / kOptimisationRate, 1, kMaxDerivedSamples);
  TwoRateIntegrator two_rate;
  const bool split = step >= 2 && detrended.size() >= 2 * step;
  if (split) RAILCM_RETURN_IF_ERROR(two_rate.prepare(detrended, fs, step, kIntegrationOrder));
  const Vec& coarse = split ? two_rate.low_part() : detrended;
  const double rate = split ? two_rate.low_rate() : fs;
  const RestLayout coarse_layout = layout_at(out.rest_times, out.mid_car_times, rate, speed, coarse.size());
  if (coarse_layout.points.empty()) return Status::Error("no at-rest point inside the signal");
  const double lo = std::log(kMinHighpass), hi = std::log(std::min(kMaxHighpass, 0.2 * rate));
  // Each cut-off gets its own padding: one shared transform padded for the lowest would be
  // longer than most evaluations need (the padding grows like 1 / f_hp).
  Vec u;
  auto evaluate = [&](double log_f) -> double {
    SpectralIntegrator integrator;
    Status s = integrator.prepare(coarse, rate, std::exp(log_f), kIntegrationOrder, kSearchPadding);
    if (s.ok()) s = integrator.integrate(2, std::exp(log_f), u);
    return s.ok() ? objective(u, coarse_layout, rate) : HUGE_VAL;
  };
  const double dl = (hi - lo) / (kGrid - 1);
  double best = lo, best_j = HUGE_VAL;
  for (int k = 0; k < kGrid; ++k) {
    const double j = evaluate(lo + k * dl);
    if (j < best_j) best_j = j, best = lo + k * dl;
  }
  double a = std::max(lo, best - dl), b = std::min(hi, best + dl);
  const double golden = (std::sqrt(5.0) - 1) / 2;
  double c = b - golden * (b - a), d = a + golden * (b - a);
  double jc = evaluate(c), jd = evaluate(d);
  for (int it = 0; it < kGoldenSteps; ++it) {
    if (jc < jd) {
      b = d, d = c, jd = jc, c = b - golden * (b - a), jc = evaluate(c);
    } else {
      a = c, c = d, jc = jd, d = a + golden * (b - a), jd = evaluate(d);
    }
  }
  out.f_highpass = std::exp(best), out.objective = best_j;
  if (std::min(jc, jd) < best_j) out.f_highpass = std::exp(jc < jd ? c : d), out.objective = std::min(jc, jd);

  // The integrals at the chosen cut-off: in two bands (two_rate_integrate.hpp), or in one
  // transform when the rate is too low to split or the cut-off too high for the split.
  if (split && out.f_highpass <= 0.25 * two_rate.split_frequency()) {
    RAILCM_RETURN_IF_ERROR(two_rate.integrate(out.f_highpass, out.displacement, out.velocity));
  } else {
    SpectralIntegrator integrator;
    RAILCM_RETURN_IF_ERROR(integrator.prepare(detrended, fs, out.f_highpass, kIntegrationOrder));
    RAILCM_RETURN_IF_ERROR(integrator.integrate(2, out.f_highpass, out.displacement));
    RAILCM_RETURN_IF_ERROR(integrator.integrate(1, out.f_highpass, out.velocity));
  }
  const RestLayout layout = layout_at(out.rest_times, {}, fs, speed, accel.size());
  const std::vector<double> level = levels_of(out.displacement, layout.points);
  Baseline(layout.points, level).subtract(fs, 0, out.displacement.size(), out.displacement, &out.velocity);
  return Status::Ok();
}

}  // namespace railcm
