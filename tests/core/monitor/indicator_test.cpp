// C_{λ1-λ2,γ} on a sum of sinusoids equals the RMS of the in-band components, for u and v
// each amplitude divided by (2πf)² or 2πf (issue 2, "Must show").
#include "core/monitor/indicator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace railcm {
namespace {

struct Tone {
  double frequency, amplitude, phase;
};

TEST(Indicator, SumOfSinusoidsGivesInBandRms) {
  const double fs = 2000, speed = 160 / 3.6, duration = 8.0;  // band 44.4 .. 222 Hz
  const Tone tones[] = {{3.1, 20.0, 0.3}, {17.0, 5.0, 1.1}, {70.3, 4.0, 0.2}, {120.7, 2.5, 2.0},
                        {180.2, 1.5, 0.7}, {400.0, 3.0, 1.4}, {650.0, 6.0, 0.9}};
  const double f_low = speed / kIndicatorLambdaLong, f_high = speed / kIndicatorLambdaShort;
  const auto n = static_cast<Eigen::Index>(duration * fs);
  Vec accel = Vec::Zero(n);
  double power_a = 0, power_v = 0, power_u = 0;
  for (const Tone& tone : tones) {
    const double w = 2 * std::numbers::pi * tone.frequency;
    for (Eigen::Index i = 0; i < n; ++i) accel[i] += tone.amplitude * std::sin(w * static_cast<double>(i) / fs + tone.phase);
    const bool in_band = tone.frequency > 1.5 * f_low && tone.frequency < f_high / 1.2;
    const bool out_of_band = tone.frequency < f_low / 2.5 || tone.frequency > 1.8 * f_high;
    ASSERT_TRUE(in_band || out_of_band) << "tone " << tone.frequency << " Hz is too near a band edge for this test";
    if (in_band) {
      power_a += 0.5 * tone.amplitude * tone.amplitude;
      power_v += 0.5 * std::pow(tone.amplitude / w, 2);
      power_u += 0.5 * std::pow(tone.amplitude / (w * w), 2);
    }
  }
  const std::pair<Response, double> expected[] = {{Response::Acceleration, std::sqrt(power_a)},
                                                  {Response::Velocity, std::sqrt(power_v)},
                                                  {Response::Displacement, std::sqrt(power_u)}};
  for (const auto& [gamma, rms] : expected) {
    double value = 0;
    // Over the whole signal, and over a 2 s window inside it.
    ASSERT_TRUE(indicator(accel, fs, speed, 1.0, 0.2, gamma, -INFINITY, INFINITY, value).ok());
    EXPECT_NEAR(value / rms, 1.0, 0.02) << "gamma " << static_cast<int>(gamma) << ": expected " << rms << ", got " << value;
    ASSERT_TRUE(indicator(accel, fs, speed, 1.0, 0.2, gamma, 3.0, 5.0, value).ok());
    EXPECT_NEAR(value / rms, 1.0, 0.02) << "window, gamma " << static_cast<int>(gamma) << ": expected " << rms << ", got " << value;
  }
  Indicators all;
  ASSERT_TRUE(indicators(accel, fs, speed, 1.0, 0.2, -INFINITY, INFINITY, all).ok());
  EXPECT_NEAR(all.a / std::sqrt(power_a), 1.0, 0.02);
  EXPECT_NEAR(all.v / std::sqrt(power_v), 1.0, 0.02);
  EXPECT_NEAR(all.u / std::sqrt(power_u), 1.0, 0.02);
}

TEST(Indicator, Errors) {
  const Vec x = Vec::Ones(4000);
  double value;
  const auto message = [&](double fs, double speed, double l1, double l2, double t0, double t1) {
    const Status s = indicator(x, fs, speed, l1, l2, Response::Acceleration, t0, t1, value);
    return s.ok() ? std::string("ok") : s.message();
  };
  EXPECT_NE(message(2000, 44, 0.2, 1.0, -INFINITY, INFINITY).find("lambda1 = 0.2 m must be greater"), std::string::npos);
  EXPECT_NE(message(2000, 250, 1.0, 0.2, -INFINITY, INFINITY).find("Nyquist"), std::string::npos);
  EXPECT_NE(message(2000, -1, 1.0, 0.2, -INFINITY, INFINITY).find("speed = -1"), std::string::npos);
  EXPECT_NE(message(2000, 44, 1.0, 0.2, 5.0, 6.0).find("holds no sample"), std::string::npos);
  EXPECT_NE(message(2000, 44, 1.0, 0.2, 1.0, 0.5).find("t1 = 0.5 s must be greater"), std::string::npos);
  Response gamma;
  EXPECT_FALSE(parse_response("x", gamma).ok());
  EXPECT_TRUE(parse_response("v", gamma).ok());
  EXPECT_EQ(gamma, Response::Velocity);
}

}  // namespace
}  // namespace railcm

namespace railcm {
namespace {

// indicators() processes only the window and a margin of kMarginTimeConstants: it must give
// what the whole signal's band-limited responses give over the window, to integrate_fd's own
// precision: its wrap-around is damped by exp(-20) ~ 2e-9, so near a record's end the whole
// signal's result itself depends on the other end at that level.
TEST(Indicator, WindowedProcessingEqualsWholeSignal) {
  const double fs = 2000, speed = 44.4;
  Vec accel(16000);
  uint64_t state = 12345;
  auto uniform = [&state] {  // a fixed LCG: noise-like content across the band and below it
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  };
  for (Eigen::Index i = 0; i < accel.size(); ++i) {
    const double t = static_cast<double>(i) / fs;
    accel[i] = 5 * uniform() + 20 * std::sin(2 * std::numbers::pi * 3.1 * t) + 8 * std::sin(2 * std::numbers::pi * 97 * t);
  }
  for (const auto& [t0, t1] : {std::pair{3.9, 4.13}, std::pair{0.0, 0.3}, std::pair{7.6, 8.0}, std::pair{1.0, 7.0}}) {
    Indicators windowed;
    ASSERT_TRUE(indicators(accel, fs, speed, 1.0, 0.2, t0, t1, windowed).ok());
    for (const auto& [gamma, value] : {std::pair{Response::Displacement, windowed.u},
                                       std::pair{Response::Velocity, windowed.v},
                                       std::pair{Response::Acceleration, windowed.a}}) {
      Vec whole;
      ASSERT_TRUE(indicator_signal(accel, fs, speed, 1.0, 0.2, gamma, kIndicatorOrder, whole).ok());
      double expected = 0;
      ASSERT_TRUE(windowed_rms(whole, fs, t0, t1, expected).ok());
      EXPECT_NEAR(value, expected, 1e-8 * expected) << "window [" << t0 << ", " << t1 << ") s, gamma "
                                                    << static_cast<int>(gamma);
    }
  }
}

}  // namespace
}  // namespace railcm
