// The crossing impacts of a recording, as axle marks where the quasi-static band fails.
//
// Every wheelset that rolls over the crossing strikes the nose, and the strike rings the sleeper
// far above the quasi-static band (the P1-like burst, 400-800 Hz). Where a recording clipped,
// the band no longer shows the axles: each clipped strike loses an impulse of area (0.04-0.1 m/s
// at 50 g) as large as an axle's whole quasi-static velocity swing (0.01-0.02 m/s), and the band
// turns it into a pulse of its own. The strikes themselves still show, one per wheelset, where
// its wheels land on the nose: at a fixed distance from the sensor up to how far each wheel's
// landing point lies from the others' (kImpactLandingSpread).
#pragma once

#include <vector>

#include "core/eigen_types.hpp"

namespace railcm {

inline constexpr double kImpactHighPass = 200.0;  // Hz: above the P2-like burst (50-100 Hz) and the quasi-static band
inline constexpr int kImpactHighPassOrder = 4;
// One strike's ringing lasts a few ms; a catalogue train's axles pass at least 40 ms apart (1.8 m
// at 160 km/h), so strikes closer than this are one.
inline constexpr double kImpactSeparation = 0.020;  // s
// A strike stands out of the noise (kImpactNoiseFactor times the median |high-passed sample|) and
// reaches kImpactShare of the typical strike (the 75th percentile of those).
inline constexpr double kImpactNoiseFactor = 8.0;
inline constexpr double kImpactShare = 0.15;
// How far apart two wheels' landing points on the nose may lie (early- and late-landing wheel
// profiles over the fixture crossings: 0.24-0.64 m from the nose), m.
inline constexpr double kImpactLandingSpread = 0.4;

// The times of the strikes, s, in order (the sample of each one's largest high-passed value).
// Empty when fs is too low to show them (below 2.5 × kImpactHighPass) or the recording too short
// for the filter.
std::vector<double> impact_times(ConstVecRef accel, double fs);

}  // namespace railcm
