// The synthesized signals: the acceleration truth is the second derivative of the
// displacement truth, the sensor path (anti-alias, noise, drift, clipping) does what it
// says, determinism for a seed, and spec validation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "fixtures/synth/passage_model.hpp"
#include "fixtures/synth/passage_synth.hpp"

namespace railcm::synth {
namespace {

double max_abs(const Vec& v) { return v.cwiseAbs().maxCoeff(); }

class DerivativeTest : public ::testing::TestWithParam<std::tuple<const char*, double, double>> {};

// Central differences at the internal rate 8 fs with stencils h, 2h and 4h, Richardson-
// extrapolated twice (remainder O(h^6): (w h)^6 / 560 ~ 1e-7 for the 500 Hz P1 burst).
// u''' jumps where an axle is over the sensor (the point load's shear), so stencils spanning
// that instant are checked against the kink bound h*|jump|/6 of the plain h stencil instead.
TEST_P(DerivativeTest, AccelerationIsTheSecondDerivativeOfDisplacement) {
  const auto [support, degradation, drift] = GetParam();
  PassageSpec spec;
  spec.support = support;
  spec.degradation = degradation;
  spec.speed_drift = drift;
  spec.speed = 50;
  PassageModel model;
  ASSERT_TRUE(PassageModel::build(spec, model).ok());
  const double h = 1.0 / (8 * spec.fs);
  // A stretch around the first two bogies (impacts included).
  const double t_a = model.axle_times[0] - 0.2, t_b = model.axle_times[3] + 0.2;
  const int n = static_cast<int>((t_b - t_a) / h);
  Vec u, v, a;
  model.evaluate(t_a, h, n, &u, &v, &a);
  const auto d2 = [&](int k, int m) { return (u[k + m] - 2 * u[k] + u[k - m]) / (m * m * h * h); };
  const auto d1 = [&](int k, int m) { return (u[k + m] - u[k - m]) / (2 * m * h); };
  const auto richardson = [](double f1, double f2, double f4) {
    const double r1 = (4 * f1 - f2) / 3, r2 = (4 * f2 - f4) / 3;
    return (16 * r1 - r2) / 15;
  };
  double err2 = 0, err1 = 0, err_kink = 0;
  for (int k = 4; k + 4 < n; ++k) {
    const double t = t_a + k * h;
    bool spans_kink = false;
    for (double ta : model.axle_times) spans_kink |= std::abs(t - ta) < 4 * h;
    if (spans_kink) {
      bool near = false;
      for (double ta : model.axle_times) near |= std::abs(t - ta) < h;
      if (near) err_kink = std::max(err_kink, std::abs(d2(k, 1) - a[k]));
      continue;
    }
    err2 = std::max(err2, std::abs(richardson(d2(k, 1), d2(k, 2), d2(k, 4)) - a[k]));
    err1 = std::max(err1, std::abs(richardson(d1(k, 1), d1(k, 2), d1(k, 4)) - v[k]));
  }
  // Measured: 2e-9 (quasi-static only) and 2.5e-6 / 6.5e-6 (degradation 1, where the P1
  // burst's high derivatives, with their Hermite-polynomial growth, dominate the remainder).
  EXPECT_LT(err2, 1e-5 * max_abs(a)) << "max |a| = " << max_abs(a);
  EXPECT_LT(err1, 3e-5 * max_abs(v)) << "max |v| = " << max_abs(v);
  // Jump of u''' as an axle of load P passes at speed V: P * V^3 * 8 w1 beta^3; the slack
  // covers the plain stencil's h^2/12 truncation of the P2 burst active at that moment.
  const double P = 17.5e3 * 9.80665, V = spec.speed * 1.03;
  const double jump = P * V * V * V * 8 * model.support.w1 * std::pow(model.support.beta, 3);
  EXPECT_GT(err_kink, 0.0);
  EXPECT_LT(err_kink, h * jump / 6 + 1e-3 * max_abs(a)) << "kink bound " << h * jump / 6;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, DerivativeTest,
    ::testing::Values(std::make_tuple("stiff", 0.0, 0.0), std::make_tuple("soft", 0.0, -0.02),
                      std::make_tuple("stiff", 1.0, 0.02), std::make_tuple("soft", 0.3, 0.0)));

TEST(PassageSignal, TruthOnTheOutputGridEqualsTheModel) {
  PassageSpec spec;
  spec.degradation = 0.6;
  Passage p;
  ASSERT_TRUE(synthesize(spec, p).ok());
  PassageModel model;
  ASSERT_TRUE(PassageModel::build(spec, model).ok());
  ASSERT_EQ(p.displacement.size(), model.n_samples);
  // The grid evaluation runs the influence line by a recurrence re-anchored every 64 samples
  // (passage_model.cpp), a single point by exp/cos/sin: they agree to rounding (1e-12 of peak).
  const double pu = max_abs(p.displacement), pv = max_abs(p.velocity), pa = max_abs(p.accel_true);
  for (int i : {0, 3000, 4321, model.n_samples - 1}) {
    Vec u, v, a;
    model.evaluate(i / spec.fs, 1.0, 1, &u, &v, &a);
    EXPECT_NEAR(p.displacement[i], u[0], 1e-12 * pu);
    EXPECT_NEAR(p.velocity[i], v[0], 1e-12 * pv);
    EXPECT_NEAR(p.accel_true[i], a[0], 1e-12 * pa);
  }
}

// The quasi-static part on a whole grid (the recurrence) against the closed-form influence
// line summed axle by axle (winkler_influence.cpp), with a speed drift so that xi is a true
// quadratic in time.
TEST(PassageSignal, GridEvaluationEqualsTheClosedFormInfluenceLine) {
  for (const char* support : {"stiff", "soft"}) {
    PassageSpec spec;
    spec.support = support;
    spec.speed_drift = 0.03;
    spec.speed = 47;
    PassageModel model;
    ASSERT_TRUE(PassageModel::build(spec, model).ok());
    const double dt = 1.0 / (8 * spec.fs);
    const int n = static_cast<int>(model.duration / dt);
    Vec u, v, a;
    model.evaluate(0.0, dt, n, &u, &v, &a, /*include_impacts=*/false);
    double eu = 0, ev = 0, ea = 0;
    for (int k = 0; k < n; k += 7) {
      const double t = k * dt, speed = model.motion.speed(t);
      double ru = 0, rv = 0, ra = 0;
      for (const auto& axle : model.layout.axles) {
        const double xi = model.motion.front_past_sensor(t) - axle.offset;
        if (std::abs(xi) > influence_cutoff_distance(model.support)) continue;
        double e0, e1, e2;
        eta_with_derivatives(model.support, xi, e0, e1, e2);
        ru -= axle.load * e0;
        rv -= axle.load * e1 * speed;
        ra -= axle.load * (e2 * speed * speed + e1 * model.motion.acceleration);
      }
      eu = std::max(eu, std::abs(u[k] - ru));
      ev = std::max(ev, std::abs(v[k] - rv));
      ea = std::max(ea, std::abs(a[k] - ra));
    }
    EXPECT_LT(eu, 1e-12 * max_abs(u)) << support;
    EXPECT_LT(ev, 1e-12 * max_abs(v)) << support;
    EXPECT_LT(ea, 1e-12 * max_abs(a)) << support;
  }
}

TEST(PassageSignal, DisplacementRestsAtZeroBeforeTheTrainAndMidCoach) {
  PassageSpec spec;
  spec.degradation = 0;
  spec.speed = 40;
  Passage p;
  ASSERT_TRUE(synthesize(spec, p).ok());
  const double peak = max_abs(p.displacement);
  EXPECT_LT(std::abs(p.displacement[0]), 1e-12 * peak) << "unloaded track is 0";
  EXPECT_DOUBLE_EQ(p.displacement.minCoeff(), -peak) << "z up: the loaded sleeper goes down";
  // Winkler's uplift lobe ahead of a load is at most e^-pi = 4.3% of its deflection; the two
  // axles of a bogie can add up, never to 10%.
  EXPECT_LT(p.displacement.maxCoeff(), 0.1 * peak);
  // Middle of the first coach: between bogies 2 and 3, 8.85 m from each centre.
  const double t_mid = 0.5 * (p.bogies[2].t_center + p.bogies[3].t_center);
  const int i = static_cast<int>(std::lround(t_mid * spec.fs));
  EXPECT_LT(std::abs(p.displacement[i]), 0.005 * peak)
      << "the unloaded-track level is also the track level mid-coach";
  // The peak of a 15.5 t bogie is of the paper's magnitude.
  const auto& cabin = p.bogies[p.cabin_bogie];
  const int c0 = static_cast<int>(cabin.t0 * spec.fs), c1 = static_cast<int>(cabin.t1 * spec.fs);
  const double cabin_peak = -p.displacement.segment(c0, c1 - c0).minCoeff();
  EXPECT_GT(cabin_peak, 0.5e-3);
  EXPECT_LT(cabin_peak, 1.3e-3);
}

// The sensor path against the truth. The quasi-static acceleration has a kink each time an
// axle is over the sensor (u''' jumps), which the anti-alias filter rounds off within its
// own length (+-M internal samples); elsewhere, content below the cutoff passes unchanged
// and in phase, so the filtered output equals the true acceleration there.
TEST(PassageSignal, AntialiasPathIsAlignedWithTheTruth) {
  for (double degradation : {0.0, 0.5}) {
    PassageSpec spec;
    spec.degradation = degradation;
    spec.speed = 60;
    Passage p;
    ASSERT_TRUE(synthesize(spec, p).ok());
    PassageModel model;
    ASSERT_TRUE(PassageModel::build(spec, model).ok());
    // The P1 bursts reach past the cutoff: compare with the truth without them.
    for (auto& b : model.p1) b.amplitude = 0;
    Vec a_no_p1;
    model.evaluate(0, 1 / spec.fs, model.n_samples, nullptr, nullptr, &a_no_p1);
    const double filter_span = 100.0 / (8 * spec.fs);  // M internal samples
    const double p1_span = filter_span + 6 * model.impact.p1_sigma;
    double worst = 0;
    int compared = 0;
    for (int i = 0; i < p.accel_clean.size(); ++i) {
      ASSERT_EQ(p.accel[i], static_cast<float>(p.accel_clean[i])) << "no noise, drift, clipping";
      const double t = i / spec.fs;
      bool skip = false;
      for (double ta : p.axle_times) skip |= std::abs(t - ta) < filter_span;
      for (double ti : p.impact_times) skip |= std::abs(t - ti) < p1_span;
      if (skip) continue;
      ++compared;
      worst = std::max(worst, std::abs(p.accel_clean[i] - a_no_p1[i]));
    }
    EXPECT_GT(compared, p.accel_clean.size() / 2);
    EXPECT_LT(worst, 1e-3 * max_abs(a_no_p1)) << "degradation " << degradation;
  }
}

TEST(PassageSignal, ImpactBurstsAreLargeInAccelerationAndSmallInDisplacement) {
  PassageSpec spec;
  spec.degradation = 1.0;
  spec.speed = 36.11;
  PassageModel model;
  ASSERT_TRUE(PassageModel::build(spec, model).ok());
  const ImpactParameters& ip = model.impact;
  EXPECT_GE(ip.p2_frequency, 50);
  EXPECT_LE(ip.p2_frequency, 100);
  EXPECT_GE(ip.p1_frequency, 400);
  EXPECT_LE(ip.p1_frequency, 800);
  const ImpactBurst& p1 = model.p1[4];
  const ImpactBurst& p2 = model.p2[4];
  EXPECT_GT(std::abs(p1.acceleration(p1.t_impact)), 5 * std::abs(p2.acceleration(p2.t_impact)));
  EXPECT_LT(p1.amplitude, 0.25 * p2.amplitude);
  EXPECT_LT(p1.amplitude, 0.15e-3);
}

TEST(PassageSignal, NoiseAndDriftHaveTheGivenSize) {
  PassageSpec spec;
  spec.noise_rms = 0.05;
  Passage noisy, clean;
  ASSERT_TRUE(synthesize(spec, noisy).ok());
  spec.noise_rms = 0;
  ASSERT_TRUE(synthesize(spec, clean).ok());
  ASSERT_EQ(noisy.accel.size(), clean.accel.size());
  EXPECT_EQ(noisy.accel_clean, clean.accel_clean) << "noise does not change the impacts";
  double sum2 = 0;
  for (size_t i = 0; i < noisy.accel.size(); ++i) {
    const double e = noisy.accel[i] - noisy.accel_clean[i];
    sum2 += e * e;
  }
  const double rms = std::sqrt(sum2 / noisy.accel.size());
  EXPECT_NEAR(rms, 0.05, 0.05 * 4 / std::sqrt(2.0 * noisy.accel.size())) << "4 standard errors";

  spec.drift_amplitude = 0.1;
  Passage drifting;
  ASSERT_TRUE(synthesize(spec, drifting).ok());
  double worst = 0, step = 0, prev = 0;
  for (size_t i = 0; i < drifting.accel.size(); ++i) {
    const double d = drifting.accel[i] - drifting.accel_clean[i];
    worst = std::max(worst, std::abs(d));
    if (i > 0) step = std::max(step, std::abs(d - prev));
    prev = d;
  }
  EXPECT_LE(worst, 2 * 0.1 + 1e-5) << "constant and sinusoid, each at most the amplitude";
  EXPECT_GT(worst, 0.0);
  // Below 0.1 Hz: a sinusoid of amplitude A changes by at most 2 pi 0.1 A / fs per sample.
  EXPECT_LE(step, 2 * std::numbers::pi * 0.1 * 0.1 / spec.fs + 1e-5);
}

TEST(PassageSignal, ClippingAtTheSensorRange) {
  PassageSpec spec;
  spec.degradation = 1.0;
  spec.noise_rms = 0.03;
  Passage p;
  ASSERT_TRUE(synthesize(spec, p).ok());
  EXPECT_FALSE(p.clipped) << "range_g = 0 never clips";
  double peak = 0;
  for (float a : p.accel) peak = std::max(peak, static_cast<double>(std::abs(a)));
  spec.range_g = 0.5 * peak / 9.80665;
  Passage clipped;
  ASSERT_TRUE(synthesize(spec, clipped).ok());
  EXPECT_TRUE(clipped.clipped);
  const float limit = static_cast<float>(spec.range_g * 9.80665);
  double clipped_peak = 0;
  for (float a : clipped.accel) clipped_peak = std::max(clipped_peak, static_cast<double>(std::abs(a)));
  EXPECT_EQ(static_cast<float>(clipped_peak), limit);
  EXPECT_EQ(clipped.accel_clean, p.accel_clean) << "the truth is unclipped";
  spec.range_g = 1.01 * peak / 9.80665;
  ASSERT_TRUE(synthesize(spec, clipped).ok());
  EXPECT_FALSE(clipped.clipped);
  // Below the range, the recording is the unclipped one in the converter's steps.
  const double step = 2 * spec.range_g * 9.80665 / std::ldexp(1.0, spec.converter_bits);
  ASSERT_EQ(clipped.accel.size(), p.accel.size());
  for (size_t i = 0; i < p.accel.size(); ++i) {
    ASSERT_EQ(clipped.accel[i], static_cast<float>(std::round(static_cast<double>(p.accel[i]) / step) * step)) << i;
  }
  spec.converter_bits = 0;
  ASSERT_TRUE(synthesize(spec, clipped).ok());
  EXPECT_EQ(clipped.accel, p.accel);
}

TEST(PassageSignal, DeterministicForASeed) {
  PassageSpec spec;
  spec.noise_rms = 0.04;
  spec.drift_amplitude = 0.03;
  spec.degradation = 0.4;
  spec.seed = 12345;
  Passage a, b, c;
  ASSERT_TRUE(synthesize(spec, a).ok());
  ASSERT_TRUE(synthesize(spec, b).ok());
  ASSERT_EQ(a.accel.size(), b.accel.size());
  EXPECT_EQ(0, std::memcmp(a.accel.data(), b.accel.data(), a.accel.size() * sizeof(float)));
  EXPECT_EQ(a.impact_times, b.impact_times);
  spec.seed = 12346;
  ASSERT_TRUE(synthesize(spec, c).ok());
  EXPECT_NE(a.accel, c.accel);
  EXPECT_NE(a.impact_times, c.impact_times);
}

TEST(PassageSignal, ValidationNamesTheField) {
  struct Case { const char* field; void (*spoil)(PassageSpec&); };
  const Case cases[] = {
      {"train", [](PassageSpec& s) { s.train = "X3"; }},
      {"n_coaches", [](PassageSpec& s) { s.n_coaches = -1; }},
      {"n_coaches", [](PassageSpec& s) { s.train = "FREIGHT"; s.n_coaches = 0; }},
      {"speed", [](PassageSpec& s) { s.speed = 0; }},
      {"speed", [](PassageSpec& s) { s.speed = NAN; }},
      {"speed_drift", [](PassageSpec& s) { s.speed_drift = 0.3; }},
      {"support", [](PassageSpec& s) { s.support = "slab"; }},
      {"degradation", [](PassageSpec& s) { s.degradation = -0.1; }},
      {"impact_position", [](PassageSpec& s) { s.impact_position = INFINITY; }},
      {"sensor_position", [](PassageSpec& s) { s.sensor_position = 50; }},
      {"noise_rms", [](PassageSpec& s) { s.noise_rms = -1; }},
      {"drift_amplitude", [](PassageSpec& s) { s.drift_amplitude = -1; }},
      {"range_g", [](PassageSpec& s) { s.range_g = -50; }},
      {"fs", [](PassageSpec& s) { s.fs = 0; }},
      {"lead_in", [](PassageSpec& s) { s.lead_in = 100; }},
      {"lead_out", [](PassageSpec& s) { s.lead_out = NAN; }},
      {"lead_in", [](PassageSpec& s) { s.lead_in = -3; s.lead_out = -2; }},  // nothing left
      {"lead_in", [](PassageSpec& s) { s.lead_in = -3.75; }},               // no axle left
  };
  for (const Case& c : cases) {
    PassageSpec spec;
    c.spoil(spec);
    Passage p;
    const Status st = synthesize(spec, p);
    ASSERT_FALSE(st.ok()) << c.field;
    EXPECT_EQ(st.message().rfind(c.field, 0), 0u) << "message: " << st.message();
  }
}

}  // namespace
}  // namespace railcm::synth
