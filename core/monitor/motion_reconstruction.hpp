// Sleeper velocity and displacement reconstructed from acceleration (the paper's section 2.2,
// after its reference [16]).
//
// 1. The acceleration's least-squares line is removed (a sensor offset; a recording that
//    starts and ends at rest has an acceleration whose mean and first moment are zero).
// 2. Frequency-domain integration (once for velocity, twice for displacement) with a zero-phase
//    Butterworth high-pass at f_hp, which keeps integrated noise and drift bounded.
// 3. At-rest points: the unloaded track midway between the two bogies of a car (bogie centres
//    at least kMinRestGap apart), and every kEndRestSpacing of travel over the quiet track
//    before the first and after the last bogie. The reconstruction's zero is the at-rest
//    position there: the displacement is the integrated signal minus the natural cubic spline
//    through its at-rest levels (constant beyond the outermost points); the velocity loses the
//    spline's slope.
// 4. f_hp is chosen by optimisation. Too low, and integrated noise wanders between the at-rest
//    points; too high, and the high-pass bends the loaded signal, which shows as curvature over
//    the long unloaded stretch in mid-car. The objective is the root sum of squares of
//    (a) the leave-one-out error of the at-rest levels (each predicted from its neighbours by
//        the baseline's linear interpolation), and
//    (b) the RMS deviation from a straight line of the baseline-corrected displacement over
//        ±kFlatHalfWidth around each mid-car point, weighted 3 (it sees about a third of the
//        bend under the bogies),
//    both in metres; minimised over kMinHighpass..kMaxHighpass on a log grid, then by golden
//    section, on the record's part below 10 Hz kept at kOptimisationRate (the low band of the
//    final integration, core/signal/two_rate_integrate.hpp), its integrations padded by fewer
//    time constants (kSearchPadding) than the final one.
// 5. The final integrals are taken in two bands, the slow one at the low rate with the full
//    padding (two_rate_integrate.hpp), when the rate allows (fs >= 250 Hz) and f_hp <= 2.5 Hz.
// It assumes nothing about the track: only that it is at rest between bogies.
#pragma once

#include <vector>

#include "core/eigen_types.hpp"
#include "core/monitor/bogie_detection.hpp"
#include "core/status.hpp"

namespace railcm {

inline constexpr double kMinRestGap = 12.0;       // m between bogie centres around a mid-car point
inline constexpr double kRestHalfWidth = 0.5;     // m of travel averaged on each side of a rest point
inline constexpr double kEndRestDistance = 9.0;   // m from the first / last bogie centre to the quiet track
inline constexpr double kEndRestSpacing = 4.0;    // m between rest points over the quiet track
inline constexpr double kFlatHalfWidth = 4.0;     // m around mid-car where the track is flat at rest
inline constexpr double kMinHighpass = 0.1;       // Hz
inline constexpr double kMaxHighpass = 2.0;       // Hz

struct MotionReconstruction {
  Vec displacement;                 // m, z up (pressed down is negative)
  Vec velocity;                     // m/s
  double f_highpass = 0;            // Hz, the optimised cut-off
  double objective = 0;             // m, at that cut-off
  std::vector<double> rest_times;   // s, all at-rest points used
  std::vector<double> mid_car_times;  // s, the mid-car ones among them
  std::vector<BogiePassage> bogies; // as detected at the given speed
};

// Errors: bad fs/speed, signal too short, no bogie or no at-rest point found.
// The first form detects the bogies itself; the second takes them (detect_bogies at speed).
Status reconstruct_motion(ConstVecRef accel, double fs, double speed, double axle_spacing,
                          MotionReconstruction& out);
Status reconstruct_motion(ConstVecRef accel, double fs, double speed, const std::vector<BogiePassage>& bogies,
                          MotionReconstruction& out);

}  // namespace railcm
