// Frequency-domain integration of a sampled signal, with a zero-phase Butterworth high-pass.
#pragma once

#include <complex>
#include <memory>
#include <optional>

#include "core/eigen_types.hpp"
#include "core/signal/scratch.hpp"
#include "core/status.hpp"

namespace railcm {

inline constexpr int kBlendSamples = 32;      // the extension joins the data over this many samples
inline constexpr double kAliasBound = 1e-12;  // below_every: largest mask gain folded back

// The robust level the record is reflected about at its first (or last) sample for a cut-off
// f_level: the end value of the least-squares line through the last fs / (20 f_level) samples
// (at least 2, at most n).
double integrate_end_level(ConstVecRef x, double fs, double f_level, bool at_end);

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
  // Which per-thread scratch slots to hold: a second integrator alive beside a first one takes
  // the other set (sharing one would make it allocate afresh, page faults included).
  enum class Scratch { kPrimary, kSecondary };
  explicit SpectralIntegrator(Scratch scratch = Scratch::kPrimary) : scratch_(scratch) {}

  // time_constants: the padding's length in tau (integrate_fd_padding); fewer than 20 only
  // where the wrap-around's exp(-time_constants) is good enough (ranking cut-offs).
  Status prepare(ConstVecRef x, double fs, double f_padding, int order, double time_constants = 20.0);
  // The same with the padding given in samples per end (>= 1), for callers whose own filter
  // bounds the wrap-around (TwoRateIntegrator's split): f_level only sets how many end samples
  // the robust end levels are fitted over (as for a cut-off f_level), and integrate() and
  // above() then accept any cut-off.
  // warp_step > 1: the high-pass follows the bilinear warping of the rate warp_step * fs, so that
  // a copy decimated by warp_step integrates as the record it came from (TwoRateIntegrator).
  Status prepare_padded(ConstVecRef x, double fs, double f_level, int order, int padding, int warp_step = 1);
  // times 0 (the high-passed record itself), 1 (acceleration -> velocity) or 2 (-> displacement).
  Status integrate(int times, double f_highpass, Vec& y);

  // The split of the record by the zero-phase mask L(f) = 1 / (1 + (tan(pi f / fs) /
  // tan(pi f_split / fs))^(2 split_order)) (a Butterworth power gain, as sosfiltfilt's
  // low-pass): below() gives L applied to the record (no high-pass, no integration), above()
  // integrate()'s result of its complement 1 - L over the record's n samples. below() returns
  // `count` samples from the record's sample `first` on, which may reach into the padding on
  // either side (-padding <= first, first + count <= n + padding).
  Status below(double f_split, int split_order, Eigen::Index first, Eigen::Index count, Vec& y);
  // below() at every `every`-th sample only: `count` samples at first, first + every, ...
  // (every divides the transform length and first + padding), from an inverse transform
  // `every` times shorter; L must be at most kAliasBound at the decimated Nyquist frequency.
  Status below_every(double f_split, int split_order, int every, Eigen::Index first, Eigen::Index count, Vec& y);

  // Moves the levels the record's ends are reflected about (as prepare_padded would have
  // fitted them for another f_level) without a new transform: the extension is linear in them,
  // so the spectrum moves by the transforms of the two unit changes, cached per layout. Needs
  // one reflected stretch per end (kBlendSamples <= padding <= n - 1).
  Status move_end_levels(double level_left, double level_right);
  Status above(int times, double f_highpass, double f_split, int split_order, Vec& y);

  int transform_length() const { return length_; }
  // The robust levels the record was reflected about at its first and last sample.
  double level_left() const { return level_left_; }
  double level_right() const { return level_right_; }

 private:
  enum class Part { kWhole, kAbove, kBelow };
  Status prepare_extended(ConstVecRef x, double fs, double f_level, int order, int padding, int warp_step);
  Status inverse(int times, double f_highpass, Part part, double f_split, int split_order, int every,
                 Eigen::Index first, Eigen::Index count, Vec& y);

  Scratch scratch_;
  std::optional<ScratchLease> signal_, spectrum_, work_;
  // Per bin k = 0..length/2 (k = 0 entries unused where they would divide by zero): the
  // warped frequency t_k = tan(pi k / (length warp_step)), its reciprocal, 1 / k and 1 / k^2.
  struct BinTables {
    std::vector<double> tan, inverse_tan, inverse_k, inverse_k2;
  };
  static std::shared_ptr<const BinTables> bin_tables(int length, int warp_step);
  std::shared_ptr<const BinTables> tables_;
  double fs_ = 0, f_padding_ = 0, level_left_ = 0, level_right_ = 0;
  int order_ = 0, n_ = 0, padding_ = 0, length_ = 0, warp_step_ = 1;
};

}  // namespace railcm
