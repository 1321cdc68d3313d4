// Frequency-domain integration of a sampled signal, with a zero-phase Butterworth high-pass.
#pragma once

#include <complex>
#include <memory>
#include <optional>

#include "core/eigen_types.hpp"
#include "core/signal/scratch.hpp"
#include "core/status.hpp"

namespace railcm {

// Frequency-domain integration, `times` = 1 (acceleration -> velocity) or 2 (-> displacement):
// the spectrum is multiplied by (i 2 pi f)^-times and by the zero-phase Butterworth high-pass
// magnitude G(f) = |H(f)|^2 of the given order at f_highpass, i.e. what
// sosfiltfilt(butter(order, f_highpass, 'high', fs=fs)) applies in magnitude; G(0) = 0.
// For even-length transforms the Nyquist bin is dropped when `times` is odd (the integral of
// cos(pi fs t) vanishes at the samples). The ends are extended first (see
// integrate_fd_padding); y has x.size() samples, in units of x times s^times.
// Checks: fs > 0 and finite, times 1 or 2, 0 < f_highpass < fs/2, order 1..12,
// at least 2 and at most 2^27 samples. y may alias x.
Status integrate_fd(ConstVecRef x, double fs, int times, double f_highpass, int order, Vec& y);

// Samples added at each end before the FFT: odd reflection about the end sample, repeated
// about the end of each reflected stretch when longer than the record; where the two
// extensions meet (circularly), a raised-cosine bridge of >= 64 samples up to fft_plan_length.
// At least time_constants (20) tau fs and 3 fs / f_highpass, where tau = 1 / (2 pi f_highpass sin(pi / (2 order)))
// is the high-pass's slowest time constant; at most max(4 n, 65536). Within a few tau of each
// end the result depends on the extension (the record's true continuation is unknown); further
// in, on the data alone. Parameters as integrate_fd, unchecked.
int integrate_fd_padding(int n, double fs, double f_highpass, int order, double time_constants = 20.0);

// integrate_fd in two steps, for several integrals of one record: prepare() extends the record
// for the cut-off f_padding and transforms it once; integrate() then costs one inverse transform
// for any `times` and any cut-off f_highpass >= f_padding (the padding is then longer than that
// cut-off needs, which only moves the wrap-around further away). With f_highpass == f_padding
// the result is integrate_fd's. Holds per-thread scratch while it lives: keep it short-lived.
class SpectralIntegrator {
 public:
  // time_constants: the padding's length in tau (integrate_fd_padding); fewer than 20 only
  // where the wrap-around's exp(-time_constants) is good enough (ranking cut-offs).
  Status prepare(ConstVecRef x, double fs, double f_padding, int order, double time_constants = 20.0);
  Status integrate(int times, double f_highpass, Vec& y);
  int transform_length() const { return length_; }

 private:
  std::optional<ScratchLease> signal_, spectrum_, work_;
  std::shared_ptr<const std::vector<double>> tan_table_;  // tan(pi k / length), k = 0..length/2
  double fs_ = 0, f_padding_ = 0;
  int order_ = 0, n_ = 0, padding_ = 0, length_ = 0;
};

}  // namespace railcm
