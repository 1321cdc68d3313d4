#include "core/monitor/passage_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/clamped_cast.hpp"
#include "core/format.hpp"
#include "core/monitor/bogie_detection.hpp"
#include "core/monitor/indicator.hpp"
#include "core/monitor/motion_reconstruction.hpp"
#include "core/monitor/saturation.hpp"
#include "core/monitor/train_layout.hpp"
#include "core/monitor/train_recognition.hpp"
#include "core/monitor/train_speed.hpp"
#include "core/signal/memory_events.hpp"
#include "core/signal/zero_phase.hpp"

namespace railcm {
namespace {

void missing(PassageMetrics& m, int flag, const std::string& why) {
  m.flags |= flag;
  if (m.note.empty()) m.note = why;
}

// Sample index ceil(t fs), clamped to [0, n].
Eigen::Index sample_at(double t, double fs, Eigen::Index n) {
  return static_cast<Eigen::Index>(std::clamp(std::ceil(t * fs), 0.0, static_cast<double>(n)));
}

// max |x| over the record's samples [i0, i1), x holding the record from sample `first` on.
double peak_in(const Vec& x, Eigen::Index first, Eigen::Index i0, Eigen::Index i1) {
  return i1 > i0 ? x.segment(i0 - first, i1 - i0).cwiseAbs().maxCoeff() : NAN;
}

// The chain; compute_passage_metrics below judges its use of memory.
Status compute(ConstVecRef accel, const PassageInput& in, PassageMetrics& m) {
  m = PassageMetrics();
  if (!(in.fs > 0) || !std::isfinite(in.fs)) return Status::Error("fs = " + fmt_num(in.fs) + " Hz must be > 0");
  if (!(in.lambda_long > in.lambda_short) || !(in.lambda_short > 0)) {
    return Status::Error("lambda1 = " + fmt_num(in.lambda_long) + " m must be greater than lambda2 = " +
                         fmt_num(in.lambda_short) + " m > 0");
  }
  const double fs = in.fs;
  const double duration = static_cast<double>(accel.size()) / fs;
  if (in.range_g != 0) {
    RAILCM_RETURN_IF_ERROR(is_saturated(accel, in.range_g, m.saturated));
    if (m.saturated) m.flags |= kFlagSaturated;
  }
  if (duration < kMinPassageSeconds) {
    missing(m, kFlagTooShort, "recording of " + fmt_num(duration) + " s is shorter than " + fmt_num(kMinPassageSeconds) + " s");
    return Status::Ok();
  }

  // Speed and bogies are found on one decimated copy.
  DetectionSignal detection;
  RAILCM_RETURN_IF_ERROR(make_detection_signal(accel, fs, detection));
  std::vector<BogiePassage> bogies;
  std::optional<BogiePassage> reference;
  if (!in.known_speed && in.recogniser != nullptr) {
    TrainRecognition r;
    if (const Status s = in.recogniser->recognise(detection, r, clipping_marks(accel, fs), in.reported_train_type);
        !s.ok()) {
      missing(m, kFlagNoAxles, s.message());
      return Status::Ok();
    }
    m.train_type = r.train_type;
    if (!r.speed) {
      // A recording without axle pulses holds no train at all: "no axles", not an unknown train.
      Vec envelope;
      double envelope_rate = 0;
      Status pulses = axle_envelope(detection.samples, detection.rate, envelope, envelope_rate);
      if (pulses.ok()) pulses = check_axle_pulses(envelope);
      missing(m, pulses.ok() ? kFlagUnknownTrain : kFlagNoAxles, pulses.ok() ? r.note : pulses.message());
      return Status::Ok();
    }
    if (!in.reported_train_type.empty() && r.train_type != in.reported_train_type) m.flags |= kFlagTypeDisagrees;
    if (r.settled_by_report) m.flags |= kFlagTypeFromReport;
    m.speed = r.speed, m.vehicles = r.vehicles, m.recognition_confidence = r.confidence;
    reference = reference_bogie(r, in.recogniser->catalogue(), duration);
    if (!reference) missing(m, kFlagNoCabinCar, "the recording holds no reference bogie of a " + r.train_type);
  } else if (in.known_speed) {
    m.speed = *in.known_speed;
    m.used_known_speed = true;
  } else {
    SpeedEstimate estimate;
    const Status s = estimate_train_speed(detection, in.axle_spacing, estimate);
    if (!s.ok()) {
      missing(m, kFlagNoAxles, s.message());
      return Status::Ok();
    }
    m.speed = estimate.speed;
  }
  const double v = *m.speed;
  if (v < kMinTrainSpeed || v > kMaxTrainSpeed) {
    missing(m, kFlagSpeedOutOfRange, "speed " + fmt_num(v) + " m/s is outside [" + fmt_num(kMinTrainSpeed) + ", " +
                                         fmt_num(kMaxTrainSpeed) + "] m/s");
    return Status::Ok();
  }

  // A saturated passage gets no displacement, peaks or indicators (the paper discards clipped
  // recordings), so it is not reconstructed: only its train type and window are found.
  // The reconstruction's at-rest points come from one bogie detection at the speed, as
  // cm_displacement finds them (so that cm_metrics is the chain of the functions); without a
  // recogniser it also gives the X2 recognition. The axle pulses were checked on the same
  // signal already, except for a known speed.
  RAILCM_RETURN_IF_ERROR(detect_bogies(detection, v, in.axle_spacing, bogies, m.used_known_speed));
  MotionReconstruction motion;
  const Status reconstructed = m.saturated ? Status::Error("saturated: not reconstructed")
                                           : reconstruct_motion(accel, fs, v, bogies, motion);
  if (in.known_window) {
    m.window_t0 = in.known_window->first;
    m.window_t1 = in.known_window->second;
    m.window_center = 0.5 * (in.known_window->first + in.known_window->second);
    m.used_known_window = true;
    m.train_type = "X2";
  } else if (reference) {
    m.window_t0 = reference->t0, m.window_t1 = reference->t1, m.window_center = reference->t_center;
  } else if (in.recogniser == nullptr || in.known_speed) {
    if (bogies.empty()) {
      missing(m, kFlagNoAxles, "no bogie passage found");
      return Status::Ok();
    }
    const TrainLayout layout = recognise_x2(bogies, duration, v);
    m.train_type = layout.is_x2 ? "X2" : "other";
    if (layout.cabin_bogie < 0) {
      missing(m, kFlagNoCabinCar, layout.note);
    } else {
      const BogiePassage& cabin = bogies[static_cast<size_t>(layout.cabin_bogie)];
      m.window_t0 = cabin.t0, m.window_t1 = cabin.t1, m.window_center = cabin.t_center;
    }
  }
  if (!reconstructed.ok() && !m.saturated) missing(m, kFlagNoReconstruction, reconstructed.message());
  if (reconstructed.ok()) {
    m.f_highpass = motion.f_highpass;
    // Noise on the unloaded track: acceleration RMS over the at-rest intervals.
    double sum = 0;
    Eigen::Index count = 0;
    for (double t : motion.rest_times) {
      const auto i0 = clamped_cast<Eigen::Index>((t - 0.5 / v) * fs, 0, accel.size());
      const auto i1 = clamped_cast<Eigen::Index>((t + 0.5 / v) * fs, 0, accel.size());
      if (i1 > i0) sum += accel.segment(i0, i1 - i0).squaredNorm(), count += i1 - i0;
    }
    if (count > 0 && std::sqrt(sum / static_cast<double>(count)) > kNoisyRestRms) m.flags |= kFlagNoisy;
  }
  if (!m.window_t0) return Status::Ok();
  if (m.saturated) {
    if (m.note.empty()) m.note = "saturated: acceleration reached the sensor's range";
    return Status::Ok();
  }

  const double t0 = *m.window_t0, t1 = *m.window_t1;
  const double fc = std::min(kPeakLowpass, 0.45 * fs);
  // The peaks are taken over the window: the low-passes run over the window and a margin of
  // kMarginTimeConstants of the filter's slowest time constant, which gives the whole
  // signal's result to rounding.
  const double tau = 1.0 / (2.0 * std::numbers::pi * fc * std::sin(std::numbers::pi / 8.0));
  const double margin = kMarginTimeConstants * tau + 1.0 / fs;
  const Eigen::Index n = accel.size();
  const Eigen::Index i0 = sample_at(t0, fs, n), i1 = sample_at(t1, fs, n);
  const Eigen::Index s0 = sample_at(t0 - margin, fs, n), s1 = sample_at(t1 + margin, fs, n);
  Vec low;
  if (s1 - s0 > 30) {
    RAILCM_RETURN_IF_ERROR(lowpass(accel.segment(s0, s1 - s0), fs, fc, 4, low));
    m.peak_a = peak_in(low, s0, i0, i1);
    if (reconstructed.ok()) {
      RAILCM_RETURN_IF_ERROR(lowpass(motion.displacement.segment(s0, s1 - s0), fs, fc, 4, low));
      m.peak_u = peak_in(low, s0, i0, i1);
      RAILCM_RETURN_IF_ERROR(lowpass(motion.velocity.segment(s0, s1 - s0), fs, fc, 4, low));
      m.peak_v = peak_in(low, s0, i0, i1);
    }
  }
  Indicators c;
  const Status s = indicators(accel, fs, v, in.lambda_long, in.lambda_short, t0, t1, c);
  if (s.ok()) {
    m.c_u = c.u, m.c_v = c.v, m.c_a = c.a;
  } else if (m.note.empty()) {
    m.note = s.message();
  }
  return Status::Ok();
}

}  // namespace

// A step that could not have its memory fails the passage, whatever the step made of it.
Status compute_passage_metrics(ConstVecRef accel, const PassageInput& in, PassageMetrics& m) {
  const unsigned long long before = out_of_memory_events();
  const Status s = compute(accel, in, m);
  if (out_of_memory_events() != before || s.kind() == Status::Kind::kOutOfMemory) {
    m = PassageMetrics();
    return Status::OutOfMemory(out_of_memory_computing(accel.size()));
  }
  return s;
}

}  // namespace railcm
