// The detectors' decimated copy (make_detection_signal): a zero-delay low-pass whose passband
// keeps the bands the detectors use and whose stop band keeps anything from folding into them,
// checked on sinusoids (closed form), and whose ends do not ring.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/monitor/bogie_detection.hpp"

namespace railcm {
namespace {

Vec sinusoid(double f, double fs, Eigen::Index n, double amplitude = 1.0, double phase = 0.3) {
  Vec x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = amplitude * std::sin(2 * std::numbers::pi * f * static_cast<double>(i) / fs + phase);
  return x;
}

TEST(DetectionSignal, DecimatesBySixWithoutDelayAndKeepsTheBands) {
  const double fs = 2000;
  const Eigen::Index n = 16000;
  // 73 Hz is the top of the quasi-static band at 110 m/s (v / 1.5 m).
  for (double f : {1.0, 30.0, 60.0, 73.0}) {
    DetectionSignal d;
    ASSERT_TRUE(make_detection_signal(sinusoid(f, fs, n), fs, d).ok());
    ASSERT_EQ(d.rate, fs / 6);
    ASSERT_EQ(d.samples.size(), n / 6);
    // Away from the ends the copy is the same sinusoid, sampled at its own times, to 2.5e-4.
    const Vec expected = sinusoid(f, d.rate, d.samples.size());
    const double error = (d.samples - expected).segment(100, d.samples.size() - 200).cwiseAbs().maxCoeff();
    EXPECT_LT(error, 2.5e-4) << f << " Hz";
  }
}

TEST(DetectionSignal, NothingFoldsIntoTheBands) {
  // At 333.3 Hz, 260-407 Hz, 593-740 Hz and 927-1000 Hz would fold into 0-73 Hz.
  const double fs = 2000;
  for (double f : {260.0, 300.0, 333.3, 370.0, 407.0, 593.0, 666.7, 740.0, 940.0, 1000.0 - 1e-3}) {
    DetectionSignal d;
    ASSERT_TRUE(make_detection_signal(sinusoid(f, fs, 16000, 1000.0), fs, d).ok());
    const double peak = d.samples.segment(100, d.samples.size() - 200).cwiseAbs().maxCoeff();
    EXPECT_LT(peak, 1000.0 * 1e-4) << f << " Hz: " << peak << " left of an amplitude of 1000";  // 80 dB down
  }
}

TEST(DetectionSignal, EndsOnAnImpactDoNotRing) {
  // A record that stops on the crest of a violent 600 Hz ringing (smooth onset, so it has no
  // content in the passband): the copy stays at the stop band's level to the last sample. A
  // padding that pivots on the last sample (odd reflection) would leave a step of 500 there.
  const double fs = 2000;
  const Eigen::Index n = 4000, burst = 100;
  Vec x = Vec::Zero(n);
  for (Eigen::Index k = 0; k < burst; ++k) {
    const double onset = k < burst / 2 ? 0.5 * (1 - std::cos(std::numbers::pi * static_cast<double>(k) / (burst / 2))) : 1.0;
    x[n - burst + k] = 500.0 * onset * std::cos(2 * std::numbers::pi * 600.0 * static_cast<double>(k - (burst - 1)) / fs);
  }
  DetectionSignal d;
  ASSERT_TRUE(make_detection_signal(x, fs, d).ok());
  EXPECT_LT(d.samples.cwiseAbs().maxCoeff(), 500.0 * 1e-3);
}

TEST(DetectionSignal, LowRatesAndShortRecordsAreUsedAsTheyAre) {
  DetectionSignal d;
  const Vec x = sinusoid(10.0, 600.0, 4000);  // under twice kDetectionRate
  ASSERT_TRUE(make_detection_signal(x, 600.0, d).ok());
  ASSERT_EQ(d.rate, 600.0);
  EXPECT_EQ((d.samples - x).cwiseAbs().maxCoeff(), 0.0);
  const Vec short_record = sinusoid(10.0, 2000.0, 300);  // 50 samples at 333 Hz: too few to decimate
  ASSERT_TRUE(make_detection_signal(short_record, 2000.0, d).ok());
  EXPECT_EQ(d.rate, 2000.0);
  EXPECT_FALSE(make_detection_signal(x, 0.0, d).ok());
  EXPECT_NE(make_detection_signal(x, -1.0, d).message().find("fs = -1 Hz"), std::string::npos);
}

}  // namespace
}  // namespace railcm
