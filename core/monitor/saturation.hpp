// Saturation: did the recording clip at the sensor's range? The paper (section 2.2) discards
// clipped passages for displacement reconstruction: a clipped signal is no longer physical.
#pragma once

#include <vector>

#include "core/eigen_types.hpp"
#include "core/status.hpp"

namespace railcm {

inline constexpr double kStandardGravity = 9.80665;  // m/s² per g

// A sample at or beyond this share of the full scale counts as clipped: a saturating recorder
// stores the rail value itself, and 1e-4 covers float32 rounding of the scaled value. A genuine
// peak just below the range (99.5 g of 100 g, say) is not clipped.
inline constexpr double kClipShareOfRange = 0.9999;

// saturated = true when any |sample| >= kClipShareOfRange * range_g * g. range_g > 0.
Status is_saturated(ConstVecRef accel, double range_g, bool& saturated);

// Whether a recording of unknown range shows clipping: its largest |sample| held by at least
// kMinClippedSamples samples (a clipping recorder repeats its rail value; a free peak, sampled
// at 2 kHz in float32, does not repeat its exact value).
inline constexpr int kMinClippedSamples = 3;
bool shows_clipping(ConstVecRef accel);

// The clipping bursts of a recording that shows clipping (shows_clipping): its samples at the
// largest |value|, those less than kClipBurstGap apart taken as one burst (one axle's impact),
// as the time of its first sample, s. Empty when the recording shows none.
inline constexpr double kClipBurstGap = 0.020;  // s
std::vector<double> clipping_bursts(ConstVecRef accel, double fs);

// What a clipped recording gives the train recogniser (train_recognition.hpp): its clipping
// bursts and its crossing strikes (impact_times.hpp); both empty when it shows no clipping.
struct ClippingMarks {
  std::vector<double> bursts, strikes;  // s
};
ClippingMarks clipping_marks(ConstVecRef accel, double fs);

}  // namespace railcm
