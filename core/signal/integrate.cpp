// Why the padding looks the way it does.
//
// Multiplying the DFT by K(f) = G(f) / (i 2 pi f)^times is a circular convolution with K's
// impulse response. G has a zero of order 2*order at f = 0, so K has no pole there: its impulse
// response is two-sided and decays like exp(-|t| / tau), where tau = 1 / (2 pi f_hp sin(pi /
// (2 order))) belongs to the Butterworth pole pair nearest the imaginary axis. Two things would
// spoil the data within a few tau of each end: the wrap-around of the circular convolution,
// which lets one end of the record act on the other, and the jump of an abrupt end.
// So each end is extended by odd reflection about the end level (2 x0 - x[k], as sosfiltfilt
// pads, but with x0 a robust level rather than the noisy end sample; see below), which keeps
// value and slope continuous and continues a straight line exactly. When the
// wanted extension is longer than the record, the reflection is repeated about the end of each
// reflected stretch (sosfiltfilt would refuse; this stays continuous, and still continues a
// line, which K removes). Each extension is `padding` >= 20 tau fs (and >= 3 fs / f_hp) samples
// long, so where the extensions meet through the wrap-around lies >= 20 tau from the data and
// acts on it damped by exp(-20) ~ 2e-9. That margin matters: the integrals of a jump J are of
// order J / (2 pi f_hp)^times, far larger than the signal's own when its content lies well above
// f_hp. The padding is capped at max(4 n, 65536) samples per end to bound memory (a transform of
// at most ~9 n samples); it binds only when 20 tau fs exceeds both 4 n and 65536 samples.
// Where the extensions meet, a raised-cosine bridge (>= 64 samples, filling up to a fast FFT
// length) joins them instead of zeros. A jump there would do harm through a second path: for
// odd `times`, K is non-zero at +-fs/2 and so jumps where the spectrum wraps, which gives its
// impulse response an alternating tail decaying only like 1/t; zero padding's jumps measured
// ~2e-6 of the velocity through it, 20 tau inside the record. A smooth bridge has no content
// near fs/2.
#include "core/signal/integrate.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/format.hpp"
#include "core/signal/butterworth.hpp"
#include "core/signal/fft.hpp"
#include "core/signal/filter_checks.hpp"
#include "core/signal/scratch.hpp"

namespace railcm {

namespace {

// Value at the first (or last) sample of the least-squares line through the first (or last)
// fs / (20 f_hp) samples (at least 2, at most n): short against the high-pass's time scale,
// long enough to average the noise down.
constexpr Eigen::Index kBlendSamples = 32;

Eigen::Index end_samples(Eigen::Index n, double fs, double f_highpass) {
  return std::clamp<Eigen::Index>(static_cast<Eigen::Index>(fs / (20.0 * f_highpass)), 2, n);
}

double end_level(ConstVecRef x, double fs, double f_highpass, bool at_end) {
  const Eigen::Index n = x.size();
  const Eigen::Index k = end_samples(n, fs, f_highpass);
  double st = 0, sx = 0, stt = 0, stx = 0;
  for (Eigen::Index j = 0; j < k; ++j) {  // t = distance from the end sample
    const double t = static_cast<double>(j), v = at_end ? x[n - 1 - j] : x[j];
    st += t, sx += v, stt += t * t, stx += t * v;
  }
  const double kk = static_cast<double>(k);
  const double denom = kk * stt - st * st;
  if (!(denom > 0)) return at_end ? x[n - 1] : x[0];
  const double slope = (kk * stx - st * sx) / denom;
  return (sx - slope * st) / kk;
}

}  // namespace

int integrate_fd_padding(int n, double fs, double f_highpass, int order, double time_constants) {
  const double tau =
      1.0 / (2.0 * std::numbers::pi * f_highpass * std::sin(std::numbers::pi / (2.0 * order)));
  const double wanted = std::max(time_constants * tau * fs, 3.0 * fs / f_highpass);
  const double cap = std::max(4.0 * n, 65536.0);
  return static_cast<int>(std::ceil(std::min(wanted, cap)));
}

namespace {

// tan(pi k / length) for k = 0..length/2, shared by every integration at that length: the
// high-pass gain per bin is then a few multiplications instead of two tan calls. The FFT length
// ladder keeps the number of lengths small; long ones are not cached (their tables are large).
std::shared_ptr<const std::vector<double>> tan_table(int length) {
  auto make = [length] {
    auto table = std::make_shared<std::vector<double>>(length / 2 + 1);
    for (int k = 0; k <= length / 2; ++k) (*table)[k] = std::tan(std::numbers::pi * k / length);
    return table;
  };
  if (length > (1 << 21)) return make();
  static std::mutex mutex;
  static std::unordered_map<int, std::shared_ptr<const std::vector<double>>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto& entry = cache[length];
  if (!entry) entry = make();
  return entry;
}

}  // namespace

Status SpectralIntegrator::prepare(ConstVecRef x, double fs, double f_padding, int order, double time_constants) {
  length_ = 0;
  RAILCM_RETURN_IF_ERROR(check_sampling_rate(fs));
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_highpass", f_padding, fs));
  RAILCM_RETURN_IF_ERROR(check_filter_order(order));
  if (x.size() < 2) {
    return Status::Error("signal of " + std::to_string(x.size()) +
                         " samples is too short to integrate: it needs at least 2");
  }
  if (x.size() > (1 << 27)) {
    return Status::Error("signal of " + std::to_string(x.size()) +
                         " samples is too long to integrate in one transform (limit 2^27)");
  }
  const int n = static_cast<int>(x.size());
  const int padding = integrate_fd_padding(n, fs, f_padding, order, time_constants);
  const int min_bridge = 64;
  const int length = fft_plan_length(n + 2 * padding + min_bridge);
  if (length < 0)
    return Status::Error("integrate_fd: transform length overflows for n = " + std::to_string(n));
  const int extended = n + 2 * padding;
  const int bridge = length - extended;
  const int bins = length / 2 + 1;

  // Layout: left extension [0, padding), data, right extension, bridge [extended, length).
  // Odd reflections are about a centre that moves on by n - 1 samples after each stretch.
  signal_.reset(), spectrum_.reset(), work_.reset();
  signal_.emplace(ScratchSlot::IntegrateSignal, sizeof(double) * length);
  spectrum_.emplace(ScratchSlot::IntegrateSpectrum, sizeof(std::complex<double>) * bins);
  work_.emplace(ScratchSlot::IntegrateWork, sizeof(std::complex<double>) * bins);
  double* ext = signal_->as<double>();
  std::complex<double>* spectrum = spectrum_->as<std::complex<double>>();
  if (!ext || !spectrum || !work_->data())
    return Status::Error("integrate_fd: out of memory for n = " + std::to_string(n));
  Eigen::Map<Vec>(ext + padding, n) = x;
  // The reflections are about robust end levels, not the end samples themselves: with noisy
  // data an end sample is off by the noise, and reflecting about it offsets the whole extension
  // by twice that, a step whose double integral wanders by far more than the noise's own.
  // Each level is the end value of the least-squares line through the last few samples; the
  // centres of repeated reflections continue the line through the two levels.
  const double level_left = end_level(x, fs, f_padding, false);
  const double level_right = end_level(x, fs, f_padding, true);
  // 64-bit indices: 2 * centre can exceed INT_MAX for the longest records.
  const Eigen::Index stretch = n - 1;
  const Eigen::Index first = padding, last = padding + n - 1;
  // Next to the data the centre moves smoothly from the end sample to the robust level over
  // `blend` samples, so that the extension joins the data without a jump (whose content near
  // fs/2 would leave a slowly decaying tail), yet the noisy end sample weighs on few samples.
  const Eigen::Index blend = std::min<Eigen::Index>(stretch, kBlendSamples);
  // Stretch by stretch: within repeat r (k in (r stretch, (r + 1) stretch]) the centre is fixed,
  // except for the blend next to the data.
  for (Eigen::Index r = 0, k0 = 1; k0 <= padding; ++r, k0 += stretch) {
    const Eigen::Index k1 = std::min<Eigen::Index>(padding, k0 + stretch - 1);
    const Eigen::Index right_centre = last + r * stretch, left_centre = first - r * stretch;
    const double centre_right = level_right + static_cast<double>(r) * (level_right - level_left);
    const double centre_left = level_left + static_cast<double>(r) * (level_left - level_right);
    for (Eigen::Index k = k0; k <= k1; ++k) {
      double cr = centre_right, cl = centre_left;
      if (r == 0 && k < blend) {
        const double w = 0.5 * (1.0 - std::cos(std::numbers::pi * static_cast<double>(k) / blend));
        cr = x[n - 1] + w * (level_right - x[n - 1]);
        cl = x[0] + w * (level_left - x[0]);
      }
      const Eigen::Index right = last + k, left = first - k;
      ext[right] = 2.0 * cr - ext[2 * right_centre - right];
      ext[left] = 2.0 * cl - ext[2 * left_centre - left];
    }
  }
  // Bridge from the right extension's last value round to the left extension's first: a
  // raised cosine, its phase advanced by rotation (one cos per bridge, not per sample).
  const double from = ext[extended - 1], to = ext[0];
  const double step = std::numbers::pi / (bridge + 1);
  const double cos_step = std::cos(step), sin_step = std::sin(step);
  double cos_phase = cos_step, sin_phase = sin_step;
  for (int j = 0; j < bridge; ++j) {
    ext[extended + j] = from + (to - from) * 0.5 * (1.0 - cos_phase);
    const double next = cos_phase * cos_step - sin_phase * sin_step;
    sin_phase = sin_phase * cos_step + cos_phase * sin_step;
    cos_phase = next;
  }
  RAILCM_RETURN_IF_ERROR(rfft_direct(ext, length, spectrum));
  tan_table_ = tan_table(length);
  fs_ = fs, f_padding_ = f_padding, order_ = order, n_ = n, padding_ = padding, length_ = length;
  return Status::Ok();
}

Status SpectralIntegrator::integrate(int times, double f_highpass, Vec& y) {
  if (length_ == 0) return Status::Error("integrate_fd: nothing prepared to integrate");
  if (times != 1 && times != 2) {
    return Status::Error("times = " + std::to_string(times) +
                         " must be 1 (acceleration to velocity) or 2 (to displacement)");
  }
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_highpass", f_highpass, fs_));
  if (f_highpass < f_padding_) {
    return Status::Error("f_highpass = " + fmt_num(f_highpass) + " Hz is below the " +
                         fmt_num(f_padding_) + " Hz the padding was made for");
  }
  const int bins = length_ / 2 + 1;
  const std::complex<double>* spectrum = spectrum_->as<std::complex<double>>();
  std::complex<double>* work = work_->as<std::complex<double>>();
  const double* tan_k = tan_table_->data();
  // K(f) = G(f) / (i omega)^times / length (the inverse transform is unscaled), with
  // G = 1 / (1 + (tan(pi fc / fs) / tan(pi f / fs))^(2 order)) as butter_highpass_power_gain.
  const double tan_c = std::tan(std::numbers::pi * f_highpass / fs_);
  const double omega_per_bin = 2.0 * std::numbers::pi * fs_ / length_;
  // Bins from k_unit on have G = 1 to double precision ((tan_c / tan_k)^(2 order) < 2^-60):
  // there the factor is the bare integrator; below, the gain is computed.
  const double unit_tan = tan_c / std::pow(0x1p-60, 0.5 / order_);
  const int k_unit = static_cast<int>(std::lower_bound(tan_k + 1, tan_k + bins, unit_tan) - tan_k);
  work[0] = 0.0;  // G(0) = 0
  const double c = -1.0 / length_;
  if (times == 2) {
    const double c2 = c / (omega_per_bin * omega_per_bin);
    for (int k = 1; k < k_unit; ++k) {
      const double ratio2 = (tan_c / tan_k[k]) * (tan_c / tan_k[k]);
      double power = ratio2;
      for (int i = 1; i < order_; ++i) power *= ratio2;
      const double kk = static_cast<double>(k) * k;
      work[k] = spectrum[k] * (c2 / (kk * (1.0 + power)));  // -G / omega^2 / length
    }
    for (int k = k_unit; k < bins; ++k) {
      const double kk = static_cast<double>(k) * k;
      work[k] = spectrum[k] * (c2 / kk);
    }
  } else {
    // (i omega)^-1 = -i / omega, so the factor is i g with g = -G / (omega length) < 0.
    const double c1 = c / omega_per_bin;
    for (int k = 1; k < bins; ++k) {
      double g = c1 / k;
      if (k < k_unit) {
        const double ratio2 = (tan_c / tan_k[k]) * (tan_c / tan_k[k]);
        double power = ratio2;
        for (int i = 1; i < order_; ++i) power *= ratio2;
        g /= 1.0 + power;
      }
      work[k] = std::complex<double>(-g * spectrum[k].imag(), g * spectrum[k].real());
    }
  }
  if (times == 1 && length_ % 2 == 0) work[length_ / 2] = 0.0;
  double* out = signal_->as<double>();  // the extended record is in the spectrum now
  RAILCM_RETURN_IF_ERROR(irfft_unscaled_direct(work, length_, out));
  y = Eigen::Map<const Vec>(out + padding_, n_);
  return Status::Ok();
}

Status integrate_fd(ConstVecRef x, double fs, int times, double f_highpass, int order, Vec& y) {
  if (times != 1 && times != 2) {
    return Status::Error("times = " + std::to_string(times) +
                         " must be 1 (acceleration to velocity) or 2 (to displacement)");
  }
  SpectralIntegrator integrator;
  RAILCM_RETURN_IF_ERROR(integrator.prepare(x, fs, f_highpass, order));
  return integrator.integrate(times, f_highpass, y);
}

}  // namespace railcm
