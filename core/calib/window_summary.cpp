#include "core/calib/window_summary.hpp"

#include <cmath>

#include "core/format.hpp"
#include "core/monitor/indicator.hpp"

namespace railcm::calib {
namespace {

double peak_in(const Vec& x, double fs, double t0, double t1) {
  const auto i0 = static_cast<Eigen::Index>(std::clamp(std::ceil(t0 * fs), 0.0, static_cast<double>(x.size())));
  const auto i1 = static_cast<Eigen::Index>(std::clamp(std::ceil(t1 * fs), 0.0, static_cast<double>(x.size())));
  return i1 > i0 ? x.segment(i0, i1 - i0).cwiseAbs().maxCoeff() : NAN;
}

}  // namespace

Status window_summary(const sim::SimParams& params, const sim::SimResult& result, double half_window,
                      sim::SimSummary& summary) {
  RAILCM_RETURN_IF_ERROR(sim::summarize(params, result, summary));
  if (!(half_window > 0) || 2 * half_window > params.distance + 1e-9) {
    return Status::Error("window half length = " + fmt_num(half_window) + " m must be > 0 and at most half the distance " +
                         fmt_num(params.distance) + " m");
  }
  // The bogie centre starts distance/2 before the sensor.
  const double t0 = (0.5 * params.distance - half_window) / params.speed;
  const double t1 = (0.5 * params.distance + half_window) / params.speed;
  const double fs = 1.0 / result.time_step;
  Vec low;
  RAILCM_RETURN_IF_ERROR(sim::summary_lowpass(result.sensor_u, fs, sim::kSummaryLowpass, sim::kSummaryOrder, low));
  summary.peak_u = peak_in(low, fs, t0, t1);
  RAILCM_RETURN_IF_ERROR(sim::summary_lowpass(result.sensor_v, fs, sim::kSummaryLowpass, sim::kSummaryOrder, low));
  summary.peak_v = peak_in(low, fs, t0, t1);
  RAILCM_RETURN_IF_ERROR(sim::summary_lowpass(result.sensor_a, fs, sim::kSummaryLowpass, sim::kSummaryOrder, low));
  summary.peak_a = peak_in(low, fs, t0, t1);
  Vec accel(static_cast<Eigen::Index>(result.out_a.size()));
  for (Eigen::Index k = 0; k < accel.size(); ++k) accel[k] = static_cast<double>(result.out_a[static_cast<size_t>(k)]);
  Indicators c;
  RAILCM_RETURN_IF_ERROR(indicators(accel, result.output_rate, params.speed, sim::kIndicatorLambdaLong,
                                    sim::kIndicatorLambdaShort, t0, t1, c));
  summary.c_u = c.u, summary.c_v = c.v, summary.c_a = c.a;
  return Status::Ok();
}

}  // namespace railcm::calib
