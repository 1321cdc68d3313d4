#include "core/monitor/bogie_detection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/clamped_cast.hpp"
#include "core/format.hpp"
#include "core/monitor/peak_position.hpp"
#include "core/signal/antialias_fir.hpp"
#include "core/signal/zero_phase.hpp"

namespace railcm {
namespace {

// A bogie must score at least this share of the strongest one: weaker peaks are side lobes,
// impacts leaking into the band, or noise.
constexpr double kMinRelativeStrength = 0.12;
constexpr double kEnvelopeBandLow = 1.0;      // Hz
constexpr double kEnvelopeBandHigh = 30.0;    // Hz
constexpr double kEnvelopeSmoothing = 0.010;  // s, shorter than the wheelbase time at 110 m/s
constexpr double kEnvelopeRate = 500.0;       // Hz, rate the envelope is decimated to
constexpr double kEnvelopeFade = 0.1;         // s faded in and out before band-passing
// Travel over which the recording is faded in and out before band-passing, m.
constexpr double kEdgeFade = 3.0;
// Travel between the outer axle of a bogie and the recording's end, m.
constexpr double kEdgeClearance = 1.0;

// x minus its mean, faded in over its first `fade` samples and out over its last (raised cosine).
Vec faded_ends(ConstVecRef x, Eigen::Index fade) {
  Vec faded = x.array() - x.mean();
  fade = std::min<Eigen::Index>(faded.size() / 2, fade);
  for (Eigen::Index i = 0; i < fade; ++i) {
    const double w = 0.5 * (1 - std::cos(std::numbers::pi * static_cast<double>(i) / static_cast<double>(fade)));
    faded[i] *= w;
    faded[faded.size() - 1 - i] *= w;
  }
  return faded;
}

// The band of x between f_low and f_high (Butterworth, order 4, zero phase), x first brought to
// rest at both ends (faded_ends over `fade` samples) and extended by two periods of f_low of
// zeros. SciPy's odd padding pivots on the sample padlen in from each end and starts the filter in
// the steady state of the pivot; if that sample lies on an axle's impact (at 500 Hz the padding
// reaches 54 ms in, most of a metre of travel), the filter sees a step of the impact's height
// and rings for a second. Extended by zeros, the pivot is zero, and the forward pass's ringing
// past the record has died down before the backward pass starts.
Status band_at_rest(ConstVecRef x, double fs, Eigen::Index fade, double f_low, double f_high, Vec& band) {
  const Eigen::Index n = x.size();
  // A record too short for the filter itself fails with its own length, as sosfiltfilt would.
  constexpr Eigen::Index kPadlen = 3 * (2 * 4 + 1);  // SciPy's padlen for 4 sections
  if (n <= kPadlen) {
    return Status::Error("signal of " + std::to_string(n) + " samples is too short for this filter: SciPy's padding needs more than " +
                         std::to_string(kPadlen));
  }
  // Capped at twice the record (plus a little): only absurd rates reach the cap.
  const auto pad = static_cast<Eigen::Index>(std::min(std::ceil(2.0 * fs / f_low), 2.0 * static_cast<double>(n) + 64));
  Vec extended = Vec::Zero(n + 2 * pad);
  extended.segment(pad, n) = faded_ends(x, fade);
  Vec out;
  RAILCM_RETURN_IF_ERROR(bandpass_after_rest(extended, fs, f_low, f_high, 4, pad, out));
  band = out.head(n);
  return Status::Ok();
}

// Centred moving average of length n (n odd), with the window shrunk at the ends.
Vec moving_average(const Vec& x, Eigen::Index n) {
  const Eigen::Index half = n / 2;
  Vec prefix(x.size() + 1);
  prefix[0] = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) prefix[i + 1] = prefix[i] + x[i];
  Vec y(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const Eigen::Index a = std::max<Eigen::Index>(0, i - half);
    const Eigen::Index b = std::min<Eigen::Index>(x.size(), i + half + 1);
    y[i] = (prefix[b] - prefix[a]) / static_cast<double>(b - a);
  }
  return y;
}

// y[i] = x at the (fractional) index i + offset, linearly interpolated, 0 outside the record.
// The offset is the same for every i, so is its fractional part: two shifted copies, no branch
// per sample.
Vec shifted(const Vec& x, double offset) {
  const Eigen::Index n = x.size();
  Vec y = Vec::Zero(n);
  const double whole = std::floor(offset), frac = offset - whole;
  if (!(std::fabs(whole) < static_cast<double>(n))) return y;
  const auto k = static_cast<Eigen::Index>(whole);
  // i + offset in [0, n - 1]: i + k >= 0, and i + k <= n - 1 (or <= n - 2 when frac > 0).
  const Eigen::Index first = std::max<Eigen::Index>(0, -k);
  const Eigen::Index last = std::min<Eigen::Index>(n - 1, n - 1 - k - (frac > 0 ? 1 : 0));
  if (last < first) return y;
  const Eigen::Index count = last - first + 1;
  const auto at = x.segment(first + k, count);
  if (frac > 0) {
    y.segment(first, count) = at + (x.segment(first + k + 1, count) - at) * frac;
  } else {
    y.segment(first, count) = at;
  }
  return y;
}

}  // namespace

Status make_detection_signal(ConstVecRef accel, double fs, DetectionSignal& out) {
  if (!(fs > 0) || !std::isfinite(fs)) return Status::Error("fs = " + fmt_num(fs) + " Hz must be > 0");
  const double step_real = std::floor(fs / kDetectionRate);
  const int step = step_real >= 2 && step_real < 1e6 ? static_cast<int>(step_real) : 1;
  return decimate_signal(accel, fs, step, out);
}

Status decimate_signal(ConstVecRef accel, double fs, int step, DetectionSignal& out) {
  out.rate = fs / step;
  const Eigen::Index n = accel.size();
  const int half = kDetectionHalfTaps * step;
  // A copy too short for the detectors' band-passes (their padding takes 27 samples) would
  // fail with the copy's length; the record itself then fails with its own.
  if (step == 1 || n / step < 64) {
    out.samples = accel;
    out.rate = fs;
    return Status::Ok();
  }
  Vec taps;
  RAILCM_RETURN_IF_ERROR(design_lowpass_fir(fs, 0.5 * out.rate, half, kDetectionKaiserBeta, taps));
  // Even reflection about the end samples: unlike an odd one it does not pin the filtered ends
  // to whatever value the last sample of an impact's oscillation happens to have.
  Vec padded(n + 2 * half);
  padded.segment(half, n) = accel;
  for (int k = 1; k <= half; ++k) {
    padded[half - k] = accel[std::min<Eigen::Index>(k, n - 1)];
    padded[half + n - 1 + k] = accel[std::max<Eigen::Index>(n - 1 - k, 0)];
  }
  return filter_decimate(padded, taps, half, step, static_cast<int>(n / step), out.samples);
}

Status quasi_static_band(ConstVecRef accel, double fs, double speed, Vec& band) {
  const double f_low = speed / kQuasiStaticLongWavelength;
  const double f_high = std::min(speed / kQuasiStaticShortWavelength, 0.45 * fs);
  // A recording cut in the middle of a train starts (or ends) on a loaded sleeper; the filter's
  // padding would mirror those pulses into a phantom bogie. Fading the first and last
  // kEdgeFade metres of travel in and out keeps the padding quiet.
  // The mean goes first: fading a sensor offset in and out would itself make a pulse.
  const auto fade = clamped_cast<Eigen::Index>(kEdgeFade / speed * fs, 0, kMaxDerivedSamples);
  return band_at_rest(accel, fs, fade, f_low, f_high, band);
}

Status axle_envelope(ConstVecRef accel, double fs, Vec& envelope, double& rate) {
  // A recording that ends (or starts) inside an axle's impact would have the filter's padding
  // pivot on an instantaneous value of the ringing (band_at_rest).
  Vec band;
  RAILCM_RETURN_IF_ERROR(band_at_rest(accel, fs, clamped_cast<Eigen::Index>(kEnvelopeFade * fs, 0, kMaxDerivedSamples),
                                      kEnvelopeBandLow,
                                      std::min(kEnvelopeBandHigh, 0.45 * fs), band));
  const auto step = clamped_cast<Eigen::Index>(fs / kEnvelopeRate, 1, kMaxDerivedSamples);
  const auto half = clamped_cast<Eigen::Index>(0.5 * kEnvelopeSmoothing * fs, 1, kMaxDerivedSamples);
  Vec prefix(band.size() + 1);
  prefix[0] = 0;
  for (Eigen::Index i = 0; i < band.size(); ++i) prefix[i + 1] = prefix[i] + band[i] * band[i];
  envelope.resize(band.size() / step);
  for (Eigen::Index j = 0; j < envelope.size(); ++j) {
    const Eigen::Index i = j * step;
    const Eigen::Index a = std::max<Eigen::Index>(0, i - half), b = std::min<Eigen::Index>(band.size(), i + half + 1);
    envelope[j] = std::sqrt((prefix[b] - prefix[a]) / static_cast<double>(b - a));
  }
  rate = fs / static_cast<double>(step);
  return Status::Ok();
}

Status check_axle_pulses(const Vec& envelope) {
  if (envelope.size() == 0) return Status::Error("no axle found: the signal is empty");
  std::vector<double> sorted(envelope.data(), envelope.data() + envelope.size());
  const auto k_high = static_cast<std::ptrdiff_t>(sorted.size() * 95 / 100);
  const auto k_median = static_cast<std::ptrdiff_t>(sorted.size() / 2);
  std::nth_element(sorted.begin(), sorted.begin() + k_high, sorted.end());
  const double high = sorted[static_cast<size_t>(k_high)];
  // Everything before the 95th percentile is at most it, so the median is among those.
  std::nth_element(sorted.begin(), sorted.begin() + k_median, sorted.begin() + k_high);
  const double median = sorted[static_cast<size_t>(k_median)];
  if (high > 0 && high >= kMinAxleContrast * median) return Status::Ok();
  return Status::Error("no axle found: the signal shows no axle pulses above its noise (the axle envelope's 95th "
                       "percentile is " + fmt_num(median > 0 ? high / median : 0) + " times its median, below " +
                       fmt_num(kMinAxleContrast) + ")");
}

Status detect_bogies(ConstVecRef accel, double fs, double speed, double axle_spacing,
                     std::vector<BogiePassage>& bogies, bool check_pulses) {
  bogies.clear();
  DetectionSignal signal;
  RAILCM_RETURN_IF_ERROR(make_detection_signal(accel, fs, signal));
  return detect_bogies(signal, speed, axle_spacing, bogies, check_pulses);
}

Status detect_bogies(const DetectionSignal& signal, double speed, double axle_spacing,
                     std::vector<BogiePassage>& bogies, bool check_pulses) {
  bogies.clear();
  const Vec& accel = signal.samples;
  const double fs = signal.rate;
  if (!(fs > 0) || !std::isfinite(fs)) return Status::Error("fs = " + fmt_num(fs) + " Hz must be > 0");
  if (!(speed > 0) || !std::isfinite(speed)) return Status::Error("speed = " + fmt_num(speed) + " m/s must be > 0");
  if (!(axle_spacing > 0) || !(axle_spacing <= kMaxAxleSpacing)) {
    return Status::Error("axle_spacing = " + fmt_num(axle_spacing) + " m must be > 0 and at most " +
                         fmt_num(kMaxAxleSpacing) + " m (a bogie's wheelbase)");
  }
  if (!(speed >= kMinDetectionSpeed) || !(speed <= kMaxDetectionSpeed)) {
    return Status::Error("speed = " + fmt_num(speed) + " m/s must lie in [" + fmt_num(kMinDetectionSpeed) + ", " +
                         fmt_num(kMaxDetectionSpeed) + "] m/s");
  }
  if (check_pulses) {
    Vec envelope;
    double rate;
    RAILCM_RETURN_IF_ERROR(axle_envelope(accel, fs, envelope, rate));
    if (!check_axle_pulses(envelope).ok()) return Status::Ok();
  }
  Vec band;
  RAILCM_RETURN_IF_ERROR(quasi_static_band(accel, fs, speed, band));

  // Pulse amplitude (RMS over 1 m of travel), then the two-axle score. The RMS rather than
  // the power keeps a few violent (or clipped) impacts from drowning the other axles.
  const double samples_per_metre = fs / speed;
  const auto smooth = clamped_cast<Eigen::Index>(samples_per_metre, 0, kMaxDerivedSamples) | 1;
  const Vec energy = moving_average(band.array().square().matrix(), smooth).array().sqrt().matrix();
  // Half a wheelbase in samples, not rounded: at 333-500 Hz a rounded one is a few per cent short,
  // enough to move the centre of a bogie with one violently impacting axle by 0.4 m.
  const double half_pair = 0.5 * axle_spacing * samples_per_metre;
  const Eigen::Index n = energy.size();
  // The geometric mean asks for a pulse on both sides, so one axle alone scores low.
  Vec score = (shifted(energy, -half_pair).array() * shifted(energy, half_pair).array()).sqrt().matrix();
  if (n == 0 || score.maxCoeff() <= 0) return Status::Ok();

  // Local maxima, strongest first, none closer than 2 axle spacings to a stronger one (the
  // score of one bogie has side peaks one axle spacing either side of its centre).
  // A bogie needs both axle pulses inside the recording; near its ends the filters' padding
  // (and a recording cut mid-pulse) make spurious energy.
  const auto edge =
      clamped_cast<Eigen::Index>((0.5 * axle_spacing + kEdgeClearance) * samples_per_metre, 1, kMaxDerivedSamples);
  std::vector<Eigen::Index> candidates;
  for (Eigen::Index i = edge; i + edge < n; ++i) {
    if (score[i] > score[i - 1] && score[i] >= score[i + 1]) candidates.push_back(i);
  }
  std::sort(candidates.begin(), candidates.end(), [&](auto a, auto b) { return score[a] > score[b]; });
  const double top = candidates.empty() ? 0.0 : score[candidates.front()];
  const double min_separation = 2.0 * axle_spacing * samples_per_metre;
  std::vector<Eigen::Index> chosen;
  for (Eigen::Index c : candidates) {
    if (score[c] < kMinRelativeStrength * top) break;
    const bool clear = std::none_of(chosen.begin(), chosen.end(), [&](Eigen::Index k) {
      return std::abs(static_cast<double>(k - c)) < min_separation;
    });
    if (clear) chosen.push_back(c);
  }
  std::sort(chosen.begin(), chosen.end());

  const double half_window = 0.5 * kBogieWindowLength / speed;
  for (Eigen::Index c : chosen) {
    BogiePassage bogie;
    bogie.t_center = (static_cast<double>(c) + peak_offset(score, c)) / fs;
    bogie.t0 = bogie.t_center - half_window;
    bogie.t1 = bogie.t_center + half_window;
    bogie.strength = score[c] / top;
    bogies.push_back(bogie);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t k = 0; k < bogies.size(); ++k) {
    bogies[k].dist_prev = k > 0 ? (bogies[k].t_center - bogies[k - 1].t_center) * speed : nan;
    bogies[k].dist_next = k + 1 < bogies.size() ? (bogies[k + 1].t_center - bogies[k].t_center) * speed : nan;
  }
  return Status::Ok();
}

}  // namespace railcm
