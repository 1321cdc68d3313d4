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
#include "core/signal/memory_events.hpp"
#include "core/signal/integrate.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <mutex>
#include <string>
#include <map>
#include <tuple>
#include <vector>

#include "core/clamped_cast.hpp"
#include "core/format.hpp"
#include "core/signal/butterworth.hpp"
#include "core/signal/fft.hpp"
#include "core/signal/filter_checks.hpp"
#include "core/signal/scratch.hpp"

namespace railcm {

// The fit is short against the high-pass's time scale, long enough to average the noise down.
double integrate_end_level(ConstVecRef x, double fs, double f_level, bool at_end) {
  const Eigen::Index n = x.size();
  // fs / f_level may be far beyond any index (ts_integrate with fs = 1e30 Hz); at most n.
  const Eigen::Index k =
      std::min(clamped_cast<Eigen::Index>(fs / (20.0 * f_level), 2, std::max<Eigen::Index>(n, 2)), n);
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

int integrate_fd_padding(int n, double fs, double f_highpass, int order, double time_constants) {
  const double tau =
      1.0 / (2.0 * std::numbers::pi * f_highpass * std::sin(std::numbers::pi / (2.0 * order)));
  const double wanted = std::max(time_constants * tau * fs, 3.0 * fs / f_highpass);
  const double cap = std::max(4.0 * n, 65536.0);
  return static_cast<int>(std::ceil(std::min(wanted, cap)));
}

// The tables for one length and warp step, shared by every integration at them: the gain per
// bin is then a few multiplications instead of two tan calls and three divisions. The FFT
// length ladder keeps the number of lengths small; long ones are not cached (their tables are
// large).
std::shared_ptr<const SpectralIntegrator::BinTables> SpectralIntegrator::bin_tables(int length, int warp_step) {
  auto make = [length, warp_step] {
    auto tables = std::make_shared<BinTables>();
    const int bins = length / 2 + 1;
    tables->tan.resize(bins), tables->inverse_tan.resize(bins);
    tables->inverse_k.resize(bins), tables->inverse_k2.resize(bins);
    const double scale = std::numbers::pi / (static_cast<double>(length) * warp_step);
    for (int k = 0; k < bins; ++k) {
      const double t = std::tan(scale * k), kk = static_cast<double>(k);
      tables->tan[k] = t;
      tables->inverse_tan[k] = k > 0 ? 1.0 / t : 0.0;
      tables->inverse_k[k] = k > 0 ? 1.0 / kk : 0.0;
      tables->inverse_k2[k] = k > 0 ? 1.0 / (kk * kk) : 0.0;
    }
    return std::shared_ptr<const BinTables>(std::move(tables));
  };
  if (length > (1 << 21)) return make();
  static std::mutex mutex;
  static std::map<std::pair<int, int>, std::shared_ptr<const BinTables>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto& entry = cache[{length, warp_step}];
  if (!entry) entry = make();
  return entry;
}

namespace {

// A raised cosine from `from` to `to` over `count` samples (exclusive of both ends), its
// phase advanced by rotation (one cos per bridge, not per sample).
void raised_cosine_bridge(double from, double to, int count, double* out) {
  const double step = std::numbers::pi / (count + 1);
  const double cos_step = std::cos(step), sin_step = std::sin(step);
  double cos_phase = cos_step, sin_phase = sin_step;
  for (int j = 0; j < count; ++j) {
    out[j] = from + (to - from) * 0.5 * (1.0 - cos_phase);
    const double next = cos_phase * cos_step - sin_phase * sin_step;
    sin_phase = sin_phase * cos_step + cos_phase * sin_step;
    cos_phase = next;
  }
}

// The blend's weight at k samples from the data (0 at the end sample, 1 from `blend` on).
double blend_weight(Eigen::Index k, Eigen::Index blend) {
  return k < blend ? 0.5 * (1.0 - std::cos(std::numbers::pi * static_cast<double>(k) / blend)) : 1.0;
}

// The spectra of the extension's change per unit change of the left and of the right level,
// for one layout (record length, padding, transform length) with a single reflected stretch
// per end: the extension and the bridge are linear in the levels. Cached per layout.
struct LevelSpectra {
  std::vector<std::complex<double>> left, right;
};

std::shared_ptr<const LevelSpectra> level_spectra(int n, int padding, int length) {
  auto make = [&]() -> std::shared_ptr<const LevelSpectra> {
    const int extended = n + 2 * padding, bins = length / 2 + 1;
    const Eigen::Index blend = std::min<Eigen::Index>(n - 1, kBlendSamples);
    auto result = std::make_shared<LevelSpectra>();
    std::vector<double> unit(static_cast<size_t>(length));
    for (int side = 0; side < 2; ++side) {
      std::fill(unit.begin(), unit.end(), 0.0);
      for (Eigen::Index k = 1; k <= padding; ++k) {
        const Eigen::Index at = side == 0 ? padding - k : padding + n - 1 + k;
        unit[static_cast<size_t>(at)] = 2.0 * blend_weight(k, blend);
      }
      raised_cosine_bridge(side == 0 ? 0.0 : 2.0, side == 0 ? 2.0 : 0.0, length - extended, unit.data() + extended);
      auto& spectrum = side == 0 ? result->left : result->right;
      spectrum.resize(static_cast<size_t>(bins));
      if (!rfft(unit.data(), length, spectrum.data()).ok()) return nullptr;
    }
    return result;
  };
  static std::mutex mutex;
  static std::map<std::tuple<int, int, int>, std::shared_ptr<const LevelSpectra>> cache;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto found = cache.find({n, padding, length});
    if (found != cache.end()) return found->second;
  }
  auto made = make();
  std::lock_guard<std::mutex> lock(mutex);
  if (made && cache.size() < 32) cache[{n, padding, length}] = made;
  return made;
}

Status check_record_length(Eigen::Index n) {
  if (n < 2) {
    return Status::Error("signal of " + std::to_string(n) + " samples is too short to integrate: it needs at least 2");
  }
  if (n > (1 << 27)) {
    return Status::Error("signal of " + std::to_string(n) +
                         " samples is too long to integrate in one transform (limit 2^27)");
  }
  return Status::Ok();
}

}  // namespace

Status SpectralIntegrator::prepare(ConstVecRef x, double fs, double f_padding, int order, double time_constants) {
  length_ = 0;
  RAILCM_RETURN_IF_ERROR(check_sampling_rate(fs));
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_highpass", f_padding, fs));
  RAILCM_RETURN_IF_ERROR(check_filter_order(order));
  RAILCM_RETURN_IF_ERROR(check_record_length(x.size()));
  const int padding = integrate_fd_padding(static_cast<int>(x.size()), fs, f_padding, order, time_constants);
  RAILCM_RETURN_IF_ERROR(prepare_extended(x, fs, f_padding, order, padding, 1));
  f_padding_ = f_padding;
  return Status::Ok();
}

Status SpectralIntegrator::prepare_padded(ConstVecRef x, double fs, double f_level, int order, int padding,
                                          int warp_step) {
  length_ = 0;
  RAILCM_RETURN_IF_ERROR(check_sampling_rate(fs));
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_level", f_level, fs));
  RAILCM_RETURN_IF_ERROR(check_filter_order(order));
  RAILCM_RETURN_IF_ERROR(check_record_length(x.size()));
  if (padding < 1 || padding > (1 << 27)) {
    return Status::Error("padding = " + std::to_string(padding) + " samples must be between 1 and 2^27");
  }
  if (warp_step < 1 || warp_step > 1024) {
    return Status::Error("warp_step = " + std::to_string(warp_step) + " must be between 1 and 1024");
  }
  return prepare_extended(x, fs, f_level, order, padding, warp_step);
}

Status SpectralIntegrator::prepare_extended(ConstVecRef x, double fs, double f_level, int order, int padding,
                                            int warp_step) {
  const int n = static_cast<int>(x.size());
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
  const bool primary = scratch_ == Scratch::kPrimary;
  signal_.emplace(primary ? ScratchSlot::IntegrateSignal : ScratchSlot::SplitSignal, sizeof(double) * length);
  spectrum_.emplace(primary ? ScratchSlot::IntegrateSpectrum : ScratchSlot::SplitSpectrum,
                    sizeof(std::complex<double>) * bins);
  work_.emplace(primary ? ScratchSlot::IntegrateWork : ScratchSlot::SplitWork, sizeof(std::complex<double>) * bins);
  double* ext = signal_->as<double>();
  std::complex<double>* spectrum = spectrum_->as<std::complex<double>>();
  if (!ext || !spectrum || !work_->data())
    return out_of_memory_status("integrate_fd: out of memory for n = " + std::to_string(n));
  Eigen::Map<Vec>(ext + padding, n) = x;
  // The reflections are about robust end levels, not the end samples themselves: with noisy
  // data an end sample is off by the noise, and reflecting about it offsets the whole extension
  // by twice that, a step whose double integral wanders by far more than the noise's own.
  // Each level is the end value of the least-squares line through the last few samples; the
  // centres of repeated reflections continue the line through the two levels.
  const double level_left = integrate_end_level(x, fs, f_level, false);
  const double level_right = integrate_end_level(x, fs, f_level, true);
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
        const double w = blend_weight(k, blend);
        cr = x[n - 1] + w * (level_right - x[n - 1]);
        cl = x[0] + w * (level_left - x[0]);
      }
      const Eigen::Index right = last + k, left = first - k;
      ext[right] = 2.0 * cr - ext[2 * right_centre - right];
      ext[left] = 2.0 * cl - ext[2 * left_centre - left];
    }
  }
  // Bridge from the right extension's last value round to the left extension's first.
  raised_cosine_bridge(ext[extended - 1], ext[0], bridge, ext + extended);
  RAILCM_RETURN_IF_ERROR(rfft_direct(ext, length, spectrum));
  tables_ = bin_tables(length, warp_step);
  // prepare() raises f_padding_ to its cut-off; prepare_padded() accepts any.
  fs_ = fs, f_padding_ = 0, order_ = order, n_ = n, padding_ = padding, length_ = length;
  level_left_ = level_left, level_right_ = level_right, warp_step_ = warp_step;
  return Status::Ok();
}

Status SpectralIntegrator::integrate(int times, double f_highpass, Vec& y) {
  if (length_ == 0) return Status::Error("integrate_fd: nothing prepared to integrate");
  if (times < 0 || times > 2) {
    return Status::Error("times = " + std::to_string(times) +
                         " must be 0 (high-pass only), 1 (acceleration to velocity) or 2 (to displacement)");
  }
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_highpass", f_highpass, fs_));
  if (f_highpass < f_padding_) {
    return Status::Error("f_highpass = " + fmt_num(f_highpass) + " Hz is below the " +
                         fmt_num(f_padding_) + " Hz the padding was made for");
  }
  return inverse(times, f_highpass, Part::kWhole, 0, 0, 1, 0, n_, y);
}

Status SpectralIntegrator::below(double f_split, int split_order, Eigen::Index first, Eigen::Index count, Vec& y) {
  if (length_ == 0) return Status::Error("integrate_fd: nothing prepared to split");
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_split", f_split, fs_));
  RAILCM_RETURN_IF_ERROR(check_filter_order(split_order));
  if (first < -padding_ || count < 0 || first + count > n_ + padding_) {
    return Status::Error("samples [" + std::to_string(first) + ", " + std::to_string(first + count) +
                         ") must lie within the record and its padding [" + std::to_string(-padding_) + ", " +
                         std::to_string(n_ + padding_) + ")");
  }
  return inverse(0, 0.0, Part::kBelow, f_split, split_order, 1, first, count, y);
}

Status SpectralIntegrator::above(int times, double f_highpass, double f_split, int split_order, Vec& y) {
  if (length_ == 0) return Status::Error("integrate_fd: nothing prepared to split");
  if (times < 0 || times > 2) {
    return Status::Error("times = " + std::to_string(times) + " must be 0, 1 or 2");
  }
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_highpass", f_highpass, fs_));
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_split", f_split, fs_));
  RAILCM_RETURN_IF_ERROR(check_filter_order(split_order));
  return inverse(times, f_highpass, Part::kAbove, f_split, split_order, 1, 0, n_, y);
}

Status SpectralIntegrator::move_end_levels(double level_left, double level_right) {
  if (length_ == 0) return Status::Error("integrate_fd: nothing prepared to move");
  if (!std::isfinite(level_left) || !std::isfinite(level_right)) {
    return Status::Error("end levels " + fmt_num(level_left) + ", " + fmt_num(level_right) + " must be finite");
  }
  if (padding_ > n_ - 1 || padding_ < kBlendSamples) {
    return Status::Error("padding = " + std::to_string(padding_) + " samples: moving the end levels needs one "
                         "reflected stretch per end (padding between " + std::to_string(kBlendSamples) +
                         " and n - 1 = " + std::to_string(n_ - 1) + ")");
  }
  const auto unit = level_spectra(n_, padding_, length_);
  if (!unit) return out_of_memory_status("integrate_fd: out of memory for the level spectra");
  const double dl = level_left - level_left_, dr = level_right - level_right_;
  std::complex<double>* spectrum = spectrum_->as<std::complex<double>>();
  const int bins = length_ / 2 + 1;
  for (int k = 0; k < bins; ++k) spectrum[k] += dl * unit->left[k] + dr * unit->right[k];
  level_left_ = level_left, level_right_ = level_right;
  return Status::Ok();
}

Status SpectralIntegrator::below_every(double f_split, int split_order, int every, Eigen::Index first,
                                       Eigen::Index count, Vec& y) {
  if (length_ == 0) return Status::Error("integrate_fd: nothing prepared to split");
  RAILCM_RETURN_IF_ERROR(check_cutoff("f_split", f_split, fs_));
  RAILCM_RETURN_IF_ERROR(check_filter_order(split_order));
  if (every < 1 || length_ % every != 0 || (first + padding_) % every != 0) {
    return Status::Error("every = " + std::to_string(every) + " must divide the transform length " +
                         std::to_string(length_) + " and first + padding = " + std::to_string(first + padding_));
  }
  const Eigen::Index last = first + (count - 1) * every;
  if (count < 1 || first < -padding_ || last >= n_ + padding_) {
    return Status::Error("samples " + std::to_string(first) + " .. " + std::to_string(last) +
                         " must lie within the record and its padding [" + std::to_string(-padding_) + ", " +
                         std::to_string(n_ + padding_) + ")");
  }
  // The part below has no content at or above the decimated Nyquist frequency (L there is at
  // most kAliasBound), so its samples every `every` are the inverse transform of its first
  // length / (2 every) bins at length / every.
  const double tan_s = std::tan(std::numbers::pi * f_split / (fs_ * warp_step_));
  const double ratio_at_nyquist = tan_s / tables_->tan[length_ / every / 2];
  if (every > 1 && std::pow(ratio_at_nyquist, 2 * split_order) > kAliasBound) {
    return Status::Error("f_split = " + fmt_num(f_split) + " Hz is too close to the Nyquist frequency of every " +
                         std::to_string(every) + "th sample");
  }
  return inverse(0, 0.0, Part::kBelow, f_split, split_order, every, first, count, y);
}

// The general per-bin product: G(f_highpass) (none when f_highpass is 0), (i omega)^-times, the
// split mask L or 1 - L, and the inverse transform's 1 / length; bin 0 keeps the mean only
// when nothing removes it (no high-pass, no integration, the part below the split). every > 1:
// the samples every `every` only, from the first length / (2 every) bins (callers make sure
// nothing lies above them).
Status SpectralIntegrator::inverse(int times, double f_highpass, Part part, double f_split, int split_order,
                                   int every, Eigen::Index first, Eigen::Index count, Vec& y) {
  const int length = length_ / every, bins = length / 2 + 1;
  const std::complex<double>* spectrum = spectrum_->as<std::complex<double>>();
  std::complex<double>* work = work_->as<std::complex<double>>();
  const double* tan_k = tables_->tan.data();
  const double* inverse_tan = tables_->inverse_tan.data();
  const double* inverse_k = tables_->inverse_k.data();
  const double* inverse_k2 = tables_->inverse_k2.data();
  const double warped = fs_ * warp_step_;
  const double tan_c = f_highpass > 0 ? std::tan(std::numbers::pi * f_highpass / warped) : 0.0;
  const double tan_s = part == Part::kWhole ? 0.0 : std::tan(std::numbers::pi * f_split / warped);
  const double omega_per_bin = 2.0 * std::numbers::pi * fs_ / length_;
  // The factor per bin is c_times / k^times * G * mask, with G = 1 / den; the inverse transform
  // is unscaled, so 1 / length is folded in. (i omega)^-1 = -i / omega: for times 1 the factor is
  // i g with g = c1 / k * G * mask < 0 for a positive mask.
  const double c0 = 1.0 / length_, c1 = -1.0 / length_ / omega_per_bin;
  const double c2 = -1.0 / length_ / (omega_per_bin * omega_per_bin);
  const bool keeps_mean = times == 0 && f_highpass == 0 && part != Part::kAbove;
  work[0] = keeps_mean ? spectrum[0] * c0 : 0.0;
  // From k_unit on G = 1, from k_mask on the mask has reached 1 (above) or 0 (below), both to
  // double precision (the neglected ratio^(2 order) < 2^-60): those bins skip the formula.
  auto first_bin_beyond = [&](double tan_cut, int order) {
    const double limit = tan_cut / std::pow(0x1p-60, 0.5 / order);
    return static_cast<int>(std::lower_bound(tan_k + 1, tan_k + bins, limit) - tan_k);
  };
  const int k_unit = f_highpass > 0 ? first_bin_beyond(tan_c, order_) : 1;
  const int k_mask = part == Part::kWhole ? 1 : first_bin_beyond(tan_s, split_order);
  const int last = part == Part::kBelow ? k_mask : bins;
  for (int k = last; k < bins; ++k) work[k] = 0.0;
  // Bins [1, plain) get the gain and the mask; [plain, last) only c_times / k^times.
  const int plain = std::min(last, std::max(k_unit, k_mask));
  for (int k = 1; k < plain; ++k) {
    double den = 1.0;
    if (k < k_unit) {
      const double ratio2 = (tan_c * inverse_tan[k]) * (tan_c * inverse_tan[k]);
      double power = ratio2;
      for (int i = 1; i < order_; ++i) power *= ratio2;
      den = 1.0 + power;
    }
    double mask = 1.0;
    if (k < k_mask) {
      // q = (f_split / f)^(2 split_order) in the warped frequency: L = 1 / (1 + 1 / q).
      const double ratio2 = (tan_s * inverse_tan[k]) * (tan_s * inverse_tan[k]);
      double q = ratio2;
      for (int i = 1; i < split_order; ++i) q *= ratio2;
      mask = part == Part::kAbove ? 1.0 / (1.0 + q) : 1.0 / (1.0 + 1.0 / q);
    }
    if (times == 0) {
      work[k] = spectrum[k] * (c0 * mask / den);
    } else if (times == 1) {
      const double g = c1 * inverse_k[k] * mask / den;
      work[k] = std::complex<double>(-g * spectrum[k].imag(), g * spectrum[k].real());
    } else {
      work[k] = spectrum[k] * (c2 * inverse_k2[k] * mask / den);
    }
  }
  if (times == 0) {
    for (int k = plain; k < last; ++k) work[k] = spectrum[k] * c0;
  } else if (times == 1) {
    for (int k = plain; k < last; ++k) {
      const double g = c1 * inverse_k[k];
      work[k] = std::complex<double>(-g * spectrum[k].imag(), g * spectrum[k].real());
    }
  } else {
    for (int k = plain; k < last; ++k) work[k] = spectrum[k] * (c2 * inverse_k2[k]);
  }
  if (times == 1 && length % 2 == 0) work[length / 2] = 0.0;
  if (every > 1) work[length / 2] = 0.0;  // counted once at length, twice at length_: and it is ~0
  double* out = signal_->as<double>();
  RAILCM_RETURN_IF_ERROR(irfft_unscaled_direct(work, length, out));
  y = Eigen::Map<const Vec>(out + (padding_ + first) / every, count);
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
