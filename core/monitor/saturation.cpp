#include "core/monitor/saturation.hpp"

#include <cmath>

#include "core/format.hpp"
#include "core/monitor/impact_times.hpp"

namespace railcm {

Status is_saturated(ConstVecRef accel, double range_g, bool& saturated) {
  if (!(range_g > 0) || !std::isfinite(range_g)) {
    return Status::Error("range_g = " + fmt_num(range_g) + " g must be > 0 (the sensor's range, e.g. 50 or 100)");
  }
  const double limit = kClipShareOfRange * range_g * kStandardGravity;
  saturated = accel.size() > 0 && accel.cwiseAbs().maxCoeff() >= limit;
  return Status::Ok();
}

bool shows_clipping(ConstVecRef accel) {
  if (accel.size() == 0) return false;
  const double top = accel.cwiseAbs().maxCoeff();
  if (!(top > 0)) return false;
  return (accel.array().abs() == top).count() >= kMinClippedSamples;
}

std::vector<double> clipping_bursts(ConstVecRef accel, double fs) {
  std::vector<double> bursts;
  if (!shows_clipping(accel) || !(fs > 0)) return bursts;
  const double top = accel.cwiseAbs().maxCoeff();
  double last = -1e300;
  for (Eigen::Index i = 0; i < accel.size(); ++i) {
    if (std::fabs(accel[i]) != top) continue;
    const double t = static_cast<double>(i) / fs;
    if (t - last >= kClipBurstGap) bursts.push_back(t);
    last = t;
  }
  return bursts;
}

ClippingMarks clipping_marks(ConstVecRef accel, double fs) {
  ClippingMarks marks;
  marks.bursts = clipping_bursts(accel, fs);
  if (!marks.bursts.empty()) marks.strikes = impact_times(accel, fs);
  return marks;
}

}  // namespace railcm
