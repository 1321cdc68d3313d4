// The crossing condition indicator C_{λ1-λ2,γ} (the paper's section 4, conventions.md):
// the whole acceleration signal band-passed between speed/λ1 and speed/λ2 (zero-phase
// Butterworth, as ts_bandpass), for γ = u or v integrated twice or once in the frequency
// domain, then the RMS over [t0, t1) (or the whole signal).
//
// The integration's own high-pass sits at half the lower band edge: it only removes the
// integration's artefacts of a finite record (inside the band the gain is > 0.999 from 1.3
// times the lower edge up), so inside the band this equals band-passing the reconstructed
// displacement or velocity. It needs no axle detection.
#pragma once

#include <string>

#include "core/eigen_types.hpp"
#include "core/status.hpp"

namespace railcm {

enum class Response { Displacement, Velocity, Acceleration };

inline constexpr double kIndicatorLambdaLong = 1.0;   // m, the paper's λ1
inline constexpr double kIndicatorLambdaShort = 0.2;  // m, the paper's λ2
inline constexpr int kIndicatorOrder = 4;
// indicator() and indicators() process the window plus this many of the chain's slowest time
// constants on each side (exp(-50) ~ 2e-22: the whole-signal result to rounding).
inline constexpr double kMarginTimeConstants = 50.0;

// The band-limited response itself (m, m/s or m/s²) over the whole signal.
Status indicator_signal(ConstVecRef accel, double fs, double speed, double lambda_long, double lambda_short,
                        Response gamma, int order, Vec& response);

// value = RMS of indicator_signal over samples with t0 <= i/fs < t1. Pass t0 = -inf, t1 = +inf
// for the whole signal. Errors: λ1 <= λ2, band edge at or above Nyquist, window with no sample.
Status indicator(ConstVecRef accel, double fs, double speed, double lambda_long, double lambda_short,
                 Response gamma, double t0, double t1, double& value);

// All three indicators from one band-pass: {C_u, C_v, C_a} over [t0, t1).
struct Indicators {
  double u = 0, v = 0, a = 0;
};
Status indicators(ConstVecRef accel, double fs, double speed, double lambda_long, double lambda_short, double t0,
                  double t1, Indicators& values);

// RMS of x over samples with t0 <= i/fs < t1.
Status windowed_rms(ConstVecRef x, double fs, double t0, double t1, double& value);

// 'u', 'v', 'a' (also "displacement", "velocity", "acceleration").
Status parse_response(const std::string& text, Response& gamma);

}  // namespace railcm
