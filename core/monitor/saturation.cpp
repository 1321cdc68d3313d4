#include "core/monitor/saturation.hpp"

#include <cmath>

#include "core/format.hpp"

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

}  // namespace railcm
