// cm_*: the condition-monitoring chain of one passage. See docs/functions.md.
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "core/format.hpp"
#include "core/io/json_text.hpp"
#include "core/monitor/bogie_detection.hpp"
#include "core/monitor/indicator.hpp"
#include "core/monitor/motion_reconstruction.hpp"
#include "core/monitor/passage_metrics.hpp"
#include "core/monitor/saturation.hpp"
#include "core/monitor/train_layout.hpp"
#include "core/monitor/train_speed.hpp"
#include "core/monitor/train_recognition.hpp"
#include "core/version.hpp"
#include "ext/connection_catalogue.hpp"
#include "ext/functions.hpp"

namespace railcm::ext {
namespace {

double axle_spacing_arg(const Call& call, int i) {
  return call.has(i) ? call.positive(i, "axle_spacing", "m") : kX2AxleSpacing;
}

void cm_saturated(Call& call) {
  const Vec accel = call.signal(0, "accel");
  const double range_g = call.positive(1, "range_g", "g");
  bool saturated = false;
  call.check(is_saturated(accel, range_g, saturated));
  call.result_int(saturated ? 1 : 0);
}


// A recording's train as the connection's catalogue recognises it, and that train's reference
// bogie (none when it is not recognised or the recording does not hold it).
struct RecognisedTrain {
  TrainRecognition recognition;
  std::optional<BogiePassage> reference;
};

RecognisedTrain recognised_train(const Call& call, const Vec& accel, double fs) {
  const std::shared_ptr<const TrainCatalogue> catalogue = connection_catalogue(call, call.db());
  DetectionSignal signal;
  call.check(make_detection_signal(accel, fs, signal));
  RecognisedTrain out;
  call.check(TrainRecogniser(*catalogue).recognise(signal, out.recognition, clipping_marks(accel, fs)));
  out.reference = reference_bogie(out.recognition, *catalogue, static_cast<double>(accel.size()) / fs);
  return out;
}

RecognisedTrain recognised_train(const Call& call) {
  const Vec accel = call.signal(0, "accel");
  return recognised_train(call, accel, call.positive(1, "fs", "Hz"));
}

// With axle_spacing, the caller states the wheelbase (and the X2 layout is used when it is
// 2.9 m); without, the recognised train's speed, NULL when the train is not recognised.
void cm_speed(Call& call) {
  if (call.has(2)) {
    const Vec accel = call.signal(0, "accel");
    const double fs = call.positive(1, "fs", "Hz");
    SpeedEstimate estimate;
    call.check(estimate_train_speed(accel, fs, axle_spacing_arg(call, 2), estimate));
    call.result_double(estimate.speed);
    return;
  }
  const TrainRecognition r = recognised_train(call).recognition;
  if (r.speed) call.result_double(*r.speed);
  else call.result_null();
}

void cm_train_type(Call& call) { call.result_text(recognised_train(call).recognition.train_type); }

// The reference bogie's window of the recognised train, as cm_metrics takes it; NULL when the
// train is not recognised or the recording holds no reference bogie of its type.
void cm_reference_bogie(Call& call) {
  const RecognisedTrain t = recognised_train(call);
  if (!t.reference) return call.result_null();
  const BogiePassage& b = *t.reference;
  call.result_text("{\"train_type\":" + json_quoted(t.recognition.train_type) + ",\"t0\":" + fmt_num(b.t0) +
                   ",\"t1\":" + fmt_num(b.t1) + ",\"t_center\":" + fmt_num(b.t_center) + "}");
}

MotionReconstruction motion_of(const Call& call) {
  const Vec accel = call.signal(0, "accel");
  const double fs = call.positive(1, "fs", "Hz");
  const double speed = call.positive(2, "speed", "m/s");
  MotionReconstruction motion;
  call.check(reconstruct_motion(accel, fs, speed, axle_spacing_arg(call, 3), motion));
  return motion;
}

void cm_displacement(Call& call) { call.result_signal(motion_of(call).displacement); }
void cm_velocity(Call& call) { call.result_signal(motion_of(call).velocity); }

void cm_indicator(Call& call) {
  const Vec accel = call.signal(0, "accel");
  const double fs = call.positive(1, "fs", "Hz");
  const double speed = call.positive(2, "speed", "m/s");
  const double lambda1 = call.positive(3, "lambda1", "m");
  const double lambda2 = call.positive(4, "lambda2", "m");
  if (!(lambda1 > lambda2)) {
    call.fail_arg(3, "lambda1", "= " + fmt_num(lambda1) + " m must be greater than lambda2 = " + fmt_num(lambda2) + " m");
  }
  Response gamma;
  const std::string gamma_text(call.text(5, "gamma"));
  if (!parse_response(gamma_text, gamma).ok()) {
    call.fail_arg(5, "gamma", "must be 'u', 'v' or 'a', found '" + gamma_text + "'");
  }
  double t0 = -INFINITY, t1 = INFINITY;
  if (call.has(6)) {
    if (!call.has(7)) call.fail("t0 needs t1: pass both or neither");
    t0 = call.real(6, "t0");
    t1 = call.real(7, "t1");
  }
  double value;
  call.check(indicator(accel, fs, speed, lambda1, lambda2, gamma, t0, t1, value));
  call.result_double(value);
}

// The X2 cabin car's bogie: the recogniser's X2 reference bogie when the axles read as an X2
// (its window 10 m of travel at the given speed), else the X2 layout of cm_bogies' rows.
void cm_cabin_bogie(Call& call) {
  const Vec accel = call.signal(0, "accel");
  const double fs = call.positive(1, "fs", "Hz");
  const double speed = call.positive(2, "speed", "m/s");
  const double axle_spacing = axle_spacing_arg(call, 3);
  const RecognisedTrain t = recognised_train(call, accel, fs);
  if (t.recognition.train_type == "X2") {
    const std::optional<BogiePassage>& b = t.reference;
    if (!b) return call.result_null();
    const double half = 0.5 * kBogieWindowLength / speed;
    return call.result_text("{\"t0\":" + fmt_num(b->t_center - half) + ",\"t1\":" + fmt_num(b->t_center + half) +
                            ",\"t_center\":" + fmt_num(b->t_center) + "}");
  }
  std::vector<BogiePassage> bogies;
  call.check(detect_bogies(accel, fs, speed, axle_spacing, bogies));
  const TrainLayout layout = recognise_x2(bogies, static_cast<double>(accel.size()) / fs, speed);
  if (layout.cabin_bogie < 0) return call.result_null();
  const BogiePassage& b = bogies[static_cast<size_t>(layout.cabin_bogie)];
  call.result_text("{\"t0\":" + fmt_num(b.t0) + ",\"t1\":" + fmt_num(b.t1) + ",\"t_center\":" + fmt_num(b.t_center) + "}");
}


std::string json_number(const std::optional<double>& value) {
  return value && std::isfinite(*value) ? fmt_num(*value) : "null";
}

// The whole per-passage chain in one call, as JSON (the refresh stores these fields).
void cm_metrics(Call& call) {
  const Vec accel = call.signal(0, "accel");
  PassageInput input;
  input.fs = call.positive(1, "fs", "Hz");
  input.range_g = call.has(2) ? call.positive(2, "range_g", "g") : 0.0;
  const std::shared_ptr<const TrainCatalogue> catalogue = connection_catalogue(call, call.db());
  const TrainRecogniser recogniser(*catalogue);
  input.recogniser = &recogniser;
  PassageMetrics m;
  call.check(compute_passage_metrics(accel, input, m));
  std::string json = "{\"method_version\":" + std::to_string(kMethodVersion);
  json += ",\"train_type\":" + json_quoted(m.train_type);
  json += ",\"vehicles\":" + std::to_string(m.vehicles);
  json += ",\"recognition_confidence\":" + fmt_num(m.recognition_confidence);
  json += ",\"flags\":" + std::to_string(m.flags);
  json += ",\"saturated\":" + std::string(m.saturated ? "1" : "0");
  json += ",\"speed\":" + json_number(m.speed);
  json += ",\"t0\":" + json_number(m.window_t0) + ",\"t1\":" + json_number(m.window_t1);
  json += ",\"t_center\":" + json_number(m.window_center);
  json += ",\"peak_u\":" + json_number(m.peak_u) + ",\"peak_v\":" + json_number(m.peak_v);
  json += ",\"peak_a\":" + json_number(m.peak_a);
  json += ",\"c_u\":" + json_number(m.c_u) + ",\"c_v\":" + json_number(m.c_v) + ",\"c_a\":" + json_number(m.c_a);
  json += ",\"lambda1\":" + fmt_num(input.lambda_long) + ",\"lambda2\":" + fmt_num(input.lambda_short);
  json += ",\"f_highpass\":" + json_number(m.f_highpass);
  json += ",\"note\":" + (m.note.empty() ? std::string("null") : json_quoted(m.note)) + "}";
  call.result_text(json);
}

void cm_bogies_rows(Call& call, TableResult& out) {
  const Vec accel = call.signal(0, "accel");
  const double fs = call.positive(1, "fs", "Hz");
  const double speed = call.positive(2, "speed", "m/s");
  std::vector<BogiePassage> bogies;
  call.check(detect_bogies(accel, fs, speed, axle_spacing_arg(call, 3), bogies));
  auto distance = [](double d) { return std::isfinite(d) ? Cell(d) : Cell(); };
  for (size_t k = 0; k < bogies.size(); ++k) {
    const auto& b = bogies[k];
    out.add_row({static_cast<long long>(k), b.t_center, b.t0, b.t1, distance(b.dist_prev), distance(b.dist_next), b.strength});
  }
}

}  // namespace

const std::vector<ScalarFunction>& cm_scalar_functions() {
  static const std::vector<ScalarFunction> table = {
      {"cm_saturated", guarded<cm_saturated>, 2, 2, kPure},
      {"cm_speed", guarded<cm_speed>, 2, 3, kReadsCatalogue},
      {"cm_train_type", guarded<cm_train_type>, 2, 2, kReadsCatalogue},
      {"cm_reference_bogie", guarded<cm_reference_bogie>, 2, 2, kReadsCatalogue},
      {"cm_displacement", guarded<cm_displacement>, 3, 4, kPure},
      {"cm_velocity", guarded<cm_velocity>, 3, 4, kPure},
      {"cm_indicator", guarded<cm_indicator>, 6, 8, kPure},
      {"cm_cabin_bogie", guarded<cm_cabin_bogie>, 3, 4, kReadsCatalogue},
      {"cm_metrics", guarded<cm_metrics>, 2, 3, kReadsCatalogue},
  };
  return table;
}

const std::vector<TableFunction>& cm_table_functions() {
  static const std::vector<TableFunction> table = {
      {"cm_bogies", "idx INTEGER, t_center REAL, t0 REAL, t1 REAL, dist_prev REAL, dist_next REAL, strength REAL",
       {"accel", "fs", "speed", "axle_spacing"}, 3, cm_bogies_rows, kPure},
  };
  return table;
}

}  // namespace railcm::ext
