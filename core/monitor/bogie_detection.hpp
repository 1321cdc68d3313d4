// Bogie passages in a sleeper acceleration signal, for a known train speed.
//
// Each axle rolling over the sleeper leaves a quasi-static pulse; a bogie is a pair of them
// axle_spacing apart. The detector works in the quasi-static band (deformation wavelengths
// from 20 m down to 1.5 m, f = v/λ), where the crossing impacts (P2 at 50-100 Hz, P1 above)
// carry little energy, and scores every instant by the pulse energy one half axle spacing
// before and after it: bogie centres are the peaks of that score.
#pragma once

#include <vector>

#include "core/eigen_types.hpp"
#include "core/status.hpp"

namespace railcm {

struct BogiePassage {
  double t_center = 0;   // s, the bogie centre passes the sensor
  double t0 = 0, t1 = 0; // s, 10 m of bogie travel centred on t_center (may reach past the signal)
  double dist_prev = 0;  // m to the previous bogie centre; NaN for the first
  double dist_next = 0;  // m to the next bogie centre; NaN for the last
  double strength = 0;   // detection score relative to the strongest bogie (0..1]
};

inline constexpr double kBogieWindowLength = 10.0;  // m of travel (the paper, section 6)
inline constexpr double kX2AxleSpacing = 2.9;       // m, bogie wheelbase of the X2
inline constexpr double kMaxAxleSpacing = 20.0;     // m, far above any bogie's wheelbase
// Speeds at which bogies can be detected, m/s: below, a 2 kHz recording of seconds holds no
// bogie; above, no train runs.
inline constexpr double kMinDetectionSpeed = 0.5;
inline constexpr double kMaxDetectionSpeed = 300.0;

// Quasi-static band used for axle pulses, as deformation wavelengths in m.
inline constexpr double kQuasiStaticLongWavelength = 20.0;
inline constexpr double kQuasiStaticShortWavelength = 1.5;

// The detectors (speed, bogies) work on a copy of the recording decimated to about
// kDetectionRate (333.3 Hz from 2 kHz, a step of 6): the quasi-static band ends at v/1.5 <= 73 Hz
// and the axle envelope's at 30 Hz, so the full 2 kHz only costs time. The copy is low-passed by
// a linear-phase (zero-delay) Kaiser windowed sinc of 2 * kDetectionHalfTaps * step + 1 taps with
// its -6 dB point at the new Nyquist frequency (at 2 kHz: 61 taps, gain within 1.6e-4 of 1 up to
// 73 Hz; what would fold back into 0-73 Hz, from 260 Hz up, is 81 dB down or more: SciPy's
// freqz of the same firwin), the recording extended by even reflection. At 250 Hz the worst
// speed error of train_speed_test rose to 1.01 % (a clipped 160 km/h passage); at 333.3 Hz it
// is 0.49 %, against 0.57 % at 500 Hz, for two thirds of the detectors' cost.
// A recording at under twice kDetectionRate is used as it is.
inline constexpr double kDetectionRate = 333.0;  // Hz (a step of fs / 333 rounded down)
inline constexpr int kDetectionHalfTaps = 5;     // per decimation step
inline constexpr double kDetectionKaiserBeta = 8.0;
struct DetectionSignal {
  Vec samples;    // m/s², sample i at time i / rate
  double rate = 0;  // Hz
};
Status make_detection_signal(ConstVecRef accel, double fs, DetectionSignal& out);
// The same low-pass and decimation by a given step (1: a copy); also for a detection signal's
// own coarser copies (train_recognition.hpp).
Status decimate_signal(ConstVecRef accel, double fs, int step, DetectionSignal& out);

// The band-passed quasi-static part of accel; shared by bogie detection and speed estimation.
Status quasi_static_band(ConstVecRef accel, double fs, double speed, Vec& band);

// The axle envelope: the RMS over 10 ms of the 1-30 Hz band (above sensor drift; both the
// quasi-static pulse and the crossing impact of each axle fall in it), at about 500 Hz.
Status axle_envelope(ConstVecRef accel, double fs, Vec& envelope, double& rate);

// Axle pulses stand out of the envelope, noise alone does not: the envelope's 95th percentile
// over its median is 2.6-3.2 for white noise (measured over 0.02-1 m/s², 8 s at 2 kHz), 4.1 for
// the weakest train seen (a recording inside a 7-car X2 at 80 km/h on soft track), 7-90 for a
// passage with quiet track on either side. Below kMinAxleContrast: "no axle found".
inline constexpr double kMinAxleContrast = 3.6;
Status check_axle_pulses(const Vec& envelope);

// Bogie passages in time order. Errors: fs, speed or axle_spacing not > 0, signal too short.
// A recording without axle pulses (check_axle_pulses, skipped when check_pulses is false
// because the caller did it) has no bogies: an empty list, not an error; callers decide.
// The first form makes the detection signal itself; the second takes one already made.
Status detect_bogies(ConstVecRef accel, double fs, double speed, double axle_spacing,
                     std::vector<BogiePassage>& bogies, bool check_pulses = true);
Status detect_bogies(const DetectionSignal& signal, double speed, double axle_spacing,
                     std::vector<BogiePassage>& bogies, bool check_pulses = true);

}  // namespace railcm
