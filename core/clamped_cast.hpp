// A count or an index computed in double from a user's numbers (fs = 1e30 Hz, speed =
// 1e-300 m/s) may not fit the integer type it is cast to, and such a cast is undefined behaviour
// (-fsanitize=float-cast-overflow reports it). clamped_cast clamps in double first: the value
// itself, truncated, wherever it lies in [lo, hi]; the nearer bound outside it; lo for NaN.
// lo and hi must lie within +-2^53, where doubles hold every integer.
#pragma once

namespace railcm {

template <class Int>
Int clamped_cast(double value, Int lo, Int hi) {
  if (!(value >= static_cast<double>(lo))) return lo;  // below, or NaN
  if (!(value <= static_cast<double>(hi))) return hi;
  return static_cast<Int>(value);
}

// The bound for sample counts derived from rates and times: 2^40 samples, far beyond any
// recording (a year at 2 kHz is 2^36), and small enough that sums of a few never overflow.
inline constexpr long long kMaxDerivedSamples = 1LL << 40;

}  // namespace railcm
